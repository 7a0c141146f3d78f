// The piston (PHYSICS.md §8): a plane pressed down onto the suspension, massless under Darcy's law or massive, with
// the cake it squeezes (height, porosity and the total resistance R_tot from Kozeny–Carman).
#pragma once
#include <algorithm>
#include <cstdint>

#include "core/box.hpp"
#include "core/particles.hpp"
#include "physics/contact/contact_law.hpp"

namespace sedem::walls {

enum class PistonMode { kNone, kDarcy, kMassive };

struct PistonConfig {
  PistonMode mode = PistonMode::kNone;
  double pressure = 0;              // P_press [Pa]
  double outlet_pressure = 0;       // P0 [Pa]
  double filter_resistance = 0;     // R_m [1/m]
  double mass = 0;                  // M of a massive piston [kg]
  double start = 0;                 // z_p(0) [m]
  std::int64_t cake_interval = 50;  // steps between cake updates
  bool switch_band = true;          // false with the paper's literal L/U switch (no dead band)
  double ramp = 0;                  // P_press moves linearly from ramp_from to pressure over this time [s]
  double ramp_from = 0;             // the pressure at the ramp's start [Pa]
  double ramp_start = 0;            // when the ramp starts [s]
};

// The piston and the cake it squeezes. Forces are those of the last force evaluation.
struct PistonState {
  double position = 0;          // z_p [m]
  double velocity = 0;          // v_p [m/s] of the last step (the liquid velocity v_l in the drag)
  double particle_force = 0;    // F_part = sum over piston contacts of (f_el - F_ad) [N], pushing the piston up
  double stiffness = 0;         // k_p = sum dF/d delta over piston contacts [N/m]
  std::int64_t contacts = 0;    // particles touching the piston
  double cake_height = 0;       // h_L: the sediment height (§10) [m]
  double cake_porosity = 0;     // phi_L = 1 - V_s,cake / (S h_L) [1]; 0 without a cake
  double resistance = 0;        // R_tot = h_L / k_D(phi_L) + R_m [1/m] (cake term omitted while h_L < 2 r_max)
  std::int64_t cake_step = -1;  // step of the last cake update
  // The column coupling (MODEL.md §17), from the last force evaluation: R_col, the column's share of R_tot, and the
  // part A of the column's pressure difference that does not scale with v_p; both 0 under the paper's model.
  double column_resistance = 0;  // [1/m]
  double column_pressure = 0;    // [Pa]
};

// What one particle at overlap delta adds to the piston's load: f_el - F_ad and dF/d delta of Hertz on its branch.
struct PistonLoad {
  double force = 0, stiffness = 0;
};
inline PistonLoad piston_contact_load(const physics::PairParams& pp, double delta, std::uint8_t unloading) {
  const double f_el = physics::elastic_force(pp, delta, unloading);
  return {f_el - pp.adhesion_force, 1.5 * f_el / delta};
}

class Piston {
 public:
  Piston() = default;
  // box: the lateral section S = W^2; sauter_radius: r_s of Kozeny–Carman (r, or r32 for several sizes);
  // min_restitution: the smallest B of the species (the dead band of the piston contacts).
  Piston(const PistonConfig& config, const Box& box, double sauter_radius, double min_restitution);

  bool present() const { return config_.mode != PistonMode::kNone; }
  PistonMode mode() const { return config_.mode; }
  double mass() const { return config_.mass; }
  // P_press at `time` (the ramp's line while it lasts) [Pa].
  double pressure(double time) const {
    if (!(config_.ramp > 0) || time >= config_.ramp_start + config_.ramp) return config_.pressure;
    const double f = std::max(0.0, time - config_.ramp_start) / config_.ramp;
    return config_.ramp_from + f * (config_.pressure - config_.ramp_from);
  }
  double sauter_radius() const { return sauter_radius_; }
  double start() const { return config_.start; }  // z_p(0) [m]
  double filter_resistance() const { return config_.filter_resistance; }  // R_m [1/m]
  double area() const { return area_; }  // S = W^2 [m^2]
  bool cake_due(const PistonState& ps, std::int64_t step) const { return step - ps.cake_step >= config_.cake_interval; }
  double band() const { return band_; }  // the piston contacts' L/U dead band [m/s], set by each move
  // At rest at z_p(0) (at infinity without a piston).
  PistonState initial_state() const;

  // Permeability k_D(phi) of the cake at porosity phi (Kozeny–Carman on r_s) [m^2].
  double cake_permeability(double porosity) const;
  // h_L, phi_L and R_tot from all particles of the run (in the serial order), at step `step`.
  void update_cake(PistonState& ps, const Particles& all, double max_radius, int species, std::int64_t step) const;
  // One step: the semi-implicit Darcy update with the load at the drifted positions (which becomes F_part and k_p),
  // or the massive piston with the load of the last force evaluation. mu0: the fluid's viscosity; time for messages.
  void move(PistonState& ps, double dt, double time, double mu0, const PistonLoad& drifted_load);

 private:
  PistonConfig config_;
  double width_ = 0, area_ = 0, sauter_radius_ = 0, band_ = 0, min_restitution_ = 1;
};

}  // namespace sedem::walls
