// The fluid as the paper models it (PHYSICS.md §7): the concentration C used in the Krieger–Dougherty viscosity
// mu(C) (the domain average below the piston, or fixed), the liquid's vertical velocity v_l, and the shortest drag
// relaxation time tau_min = min m / (6 pi mu r), which bounds the time step.
#pragma once
#include <limits>

#include "physics/body/drag.hpp"
#include "physics/body/dense_drag.hpp"

namespace sedem::physics {

// How the fluid acts on the particles: the paper's Stokes drag with mu(C) against a uniform v_l (§7), or the column
// coupling of integrate/fluid_column.hpp (MODEL.md §17).
enum class FluidCoupling { kPaper, kColumn };

struct FluidConfig {
  double viscosity = 0;              // mu0 [Pa s]
  double concentration_cap = 0.55;   // C is capped here in mu(C) [1]
  bool krieger = true;               // mu(C) = Krieger–Dougherty; false: mu = mu0
  bool domain_concentration = true;  // C follows the solids below the piston; false: fixed
  double velocity_z = 0;             // v_l without a piston [m/s]; column: the net superficial flux J
  FluidCoupling coupling = FluidCoupling::kPaper;
  ColumnConfig column;  // the slabs and the drag correlation (coupling = kColumn)
};

class Fluid {
 public:
  Fluid() = default;
  // concentration: C at the start; tau_factor_min: min over particles of m / (6 pi r) [kg/m].
  Fluid(const FluidConfig& config, double concentration, double solid_volume, double tau_factor_min)
      : config_(config), solid_volume_(solid_volume), tau_factor_min_(tau_factor_min) {
    concentration_ = concentration;
    viscosity_ = config.krieger ? krieger_dougherty(config.viscosity, concentration_, config.concentration_cap)
                                : config.viscosity;
    velocity_z_ = config.velocity_z;
    update_tau();
  }

  // The same solids under another configuration (a stage of a protocol), at concentration C.
  Fluid with_config(const FluidConfig& config, double concentration) const {
    return Fluid(config, concentration, solid_volume_, tau_factor_min_);
  }
  double solid_volume() const { return solid_volume_; }         // of every particle [m^3]
  double concentration() const { return concentration_; }      // C used in mu(C) [1]
  double viscosity() const { return viscosity_; }              // mu(C) [Pa s]
  double base_viscosity() const { return config_.viscosity; }  // mu0 [Pa s]
  double velocity_z() const { return velocity_z_; }            // v_l [m/s]; column: J [m/s]
  bool column_coupling() const { return config_.coupling == FluidCoupling::kColumn; }
  const ColumnConfig& column_config() const { return config_.column; }
  double tau_min() const { return tau_min_; }                  // [s]; infinite without viscosity

  // Under a piston at z_p moving at v_p over the section S: C from the solids below it, mu(C), tau_min; v_l = v_p
  // (the liquid leaves through the filter at the piston's speed).
  void follow_piston(double position, double velocity, double area) {
    if (config_.domain_concentration && position > 0) {
      concentration_ = solid_volume_ / (area * position);
      viscosity_ = config_.krieger ? krieger_dougherty(config_.viscosity, concentration_, config_.concentration_cap)
                                   : config_.viscosity;
      update_tau();
    }
    velocity_z_ = velocity;
  }

 private:
  void update_tau() {
    tau_min_ = viscosity_ > 0 ? tau_factor_min_ / viscosity_ : std::numeric_limits<double>::infinity();
  }
  FluidConfig config_;
  double solid_volume_ = 0, tau_factor_min_ = 0;
  double concentration_ = 0, viscosity_ = 0, velocity_z_ = 0, tau_min_ = 0;
};

}  // namespace sedem::physics
