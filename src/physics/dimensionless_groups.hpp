// The dimensionless groups that decide the physics of a scenario (PHYSICS.md §4, §5, §9, §15), for one reference
// particle meeting its like: what softening E keeps (capture) and what it breaks (Bond number, P/sigma_y, overlaps).
#pragma once
#include <string_view>
#include <vector>

namespace sedem::physics {

// The reference particle, its material and the run's settings (SI units).
struct GroupInputs {
  double radius = 0;                // r [m]
  double density = 0;               // rho_p [kg/m^3]
  double density_difference = 0;    // rho_p - rho_f with buoyancy, else rho_p: the weight's density [kg/m^3]
  double youngs_modulus = 0;        // E [Pa]
  double poisson_ratio = 0;         // nu [1]
  bool paper_hertz = false;         // k_H x sqrt 2 (E1)
  bool rigid_walls = false;         // E*_wall = E/(1 - nu^2)
  double restitution = 1;           // B [1]
  double friction = 0;              // k_fr [1]
  double adhesion = 0;              // K_ad [N/m]
  double g = 0;                     // [m/s^2]
  double viscosity = 0;             // mu0 [Pa s]
  double suspension_viscosity = 0;  // mu(C) [Pa s]
  bool has_piston = false;
  double piston_load = 0;    // P_press - P0 [Pa]
  double dt = 0;             // the time step: fixed, or the estimate at the start [s]
  double switch_band = 0;    // v_h / v_t [1]; 0: the literal switch (no guard either)
  double chatter_guard = 0;  // g: the dead band is at least g x the switch kick [1]
};

// One row of the table: a symbol, what it is (with its formula), its unit and value; `is_group` for the
// dimensionless groups (the rows above them are their ingredients). NaN where it does not apply (no piston).
struct GroupEntry {
  std::string_view symbol, meaning, unit;
  double value;
  bool is_group;
};

// The ingredients and the groups, in table order:
//   Ca = (1-B) F_ad delta_m / (B KE0): capture of a pair meeting at v_t, KE0 = m* v_t^2/2 and delta_m from
//        (2/5) k_H delta_m^2.5 = KE0 + F_ad delta_m (§5); captured iff Ca >= 1;
//   Bo = F_ad / w_b (adhesion against the buoyant weight); P/sigma_y with sigma_y = k_fr F_ad / d^2;
//   delta_eq/r under F_ad + w_b on a pair; delta_P/r under P d^2 on a piston contact; t_c/tau_p (Hertz contact time
//   at v_t over m/(6 pi mu(C) r)); St = rho_p v_St d/(9 mu0) (§4); kick/band = (1-B)(F_ad + w_b) dt/m* over the dead
//   band max(v_h, g kick) (§15: above 1 one switch may trigger the next).
std::vector<GroupEntry> dimensionless_groups(const GroupInputs& in);

// The largest overlap of an adhesive head-on collision: (2/5) k_H delta^2.5 = ke + f_ad delta (§5) [m].
double adhesive_max_overlap(double k_hertz, double ke, double f_ad);

// Whether a group differs between two values by more than `tolerance` relative (NaN = NaN and inf = inf are equal).
bool group_changed(double before, double after, double tolerance = 0.1);

}  // namespace sedem::physics
