// The fluid as a phase along the column (fluid.coupling = "column", MODEL.md §17): a one-dimensional unresolved
// two-phase model on horizontal slabs. Per slab the solid fraction phi and the solids' superficial flux j_s from the
// exact sphere–slab volumes, the fluid's superficial flux j_f = J - j_s by continuity (J the net volume flux: 0 in a
// closed column, the piston's speed under a piston, the imposed flow through a permeable floor), the drag of a dense
// correlation on each particle, and the pressure gradient that balances the drag on the slab's fluid, whose force
// -V dp'/dz on each particle is the buoyancy of the suspension and the seepage force of a bed. Its slab walk is the
// diagnostics' (analysis::for_each_slab_part), the correlations physics/body/dense_drag.hpp.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/particles.hpp"
#include "parallel/fixed_sum.hpp"
#include "physics/body/dense_drag.hpp"

namespace sedem {

class Domain;

// The column at the last update. p' is the pressure in excess of the hydrostatic one (the buoyancy -rho_f V g is in
// the particles' weight); z = 0 is the floor (or the filter), slab k is [k h, (k+1) h).
class FluidColumn {
 public:
  // The solid fraction is capped here in the fluid's velocity and the drag (a slab of overlapping spheres). [1]
  static constexpr double kMaxSolidFraction = 0.9;

  FluidColumn() = default;
  explicit FluidColumn(const physics::ColumnConfig& config) : config_(config) {}

  // The column of the particles at their current positions and velocities, under the net superficial flux J [m/s]
  // (up > 0), over the section `area` [m^2]: the slabs up to the highest particle top, then each owned particle's
  // fluid force (force_x/y/z; 0 for ghosts). `ghost` marks the ghost slots (empty: all owned). In a distributed run
  // (`domain`) the slab sums run over every process's owned particles. Every sum over particles is in fixed point
  // (parallel/fixed_sum.hpp) at a scale from a bound that all processes agree on (an exact maximum): the result does
  // not depend on the order of the particles, the thread count or the rank count, bit for bit.
  void update(const Particles& p, const std::vector<std::uint8_t>& ghost, double area, double net_flux,
              Domain* domain);
  // The slab data of `other` (the same on every process), without its per-particle forces: rank 0's copy of a
  // distributed run for the outputs.
  void take_slabs(const FluidColumn& other);

  // The fluid's force on each particle by slot: drag plus -V dp'/dz [N].
  const std::vector<double>& force_x() const { return fx_; }
  const std::vector<double>& force_y() const { return fy_; }
  const std::vector<double>& force_z() const { return fz_; }

  double slab_height() const { return config_.slab_height; }                      // h [m]
  std::size_t slabs() const { return solid_fraction_.size(); }                   // K
  const std::vector<double>& solid_fraction() const { return solid_fraction_; }  // phi per slab [1]
  const std::vector<double>& solid_flux() const { return solid_flux_; }          // j_s per slab [m/s]
  const std::vector<double>& fluid_flux() const { return fluid_flux_; }          // j_f = J - j_s per slab [m/s]
  const std::vector<double>& pressure_gradient() const { return gradient_; }     // dp'/dz per slab [Pa/m]
  // p'(z_k) - p'(0) at the K + 1 slab boundaries z_k = k h [Pa].
  const std::vector<double>& pressure() const { return pressure_; }
  double net_flux() const { return net_flux_; }  // J [m/s]
  // p'(z) - p'(0): linear within a slab (its gradient is uniform), constant above the slabs (no particles) [Pa].
  double pressure_at(double z) const;
  // j_f at height z: J above the slabs [m/s].
  double fluid_flux_at(double z) const;
  // p'(top) - p'(0) over the whole column [Pa].
  double pressure_difference() const { return pressure_.empty() ? 0.0 : pressure_.back(); }
  // The column's flow resistance R_col = -(d/dJ)(p'(top) - p'(0)) / mu0 at the particles' velocities and drag
  // coefficients: sum_i c_i g_i^2 / (mu0 S), g_i the particle's share-weighted 1/(1 - phi) [1/m]. With the piston,
  // R_tot = R_m + R_col.
  double resistance() const { return resistance_; }
  // The part of p'(top) - p'(0) that does not scale with J: the pressure difference at J = 0 (the suspended solids'
  // weight on the fluid and the drag of their motion) at the same coefficients [Pa].
  double pressure_offset() const { return offset_; }
  double total_force_z() const { return total_fz_; }  // sum of force_z over the particles [N]
  // The shortest drag relaxation time min m_i / c_i, c_i = 3 pi mu0 d_i (1 - phi_i) F_i; infinite without
  // particles [s].
  double tau_min() const { return tau_min_; }

 private:
  physics::ColumnConfig config_;
  std::vector<double> fx_, fy_, fz_;
  std::vector<double> solid_fraction_, solid_flux_, fluid_flux_, interstitial_, drag_, gradient_, pressure_;
  // Each particle's parts: slabs part_slab_[part_first_[i] .. part_first_[i+1]) with volumes part_volume_ [m^3].
  std::vector<std::uint32_t> part_first_, part_slab_;
  std::vector<double> part_volume_;
  std::vector<double> part_drag_, coefficient_;  // each part's share of its particle's drag [N]; c_i g_i^2 [kg/s]
  std::vector<parallel::Fixed> sums_;             // the slab sums in fixed point, reduced over the processes
  double net_flux_ = 0, resistance_ = 0, offset_ = 0, total_fz_ = 0, tau_min_ = 0;
};

}  // namespace sedem
