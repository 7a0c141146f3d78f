// Built-in physics checks against analytic references (PHYSICS.md §14), shared by `sedem validate` and the tests.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "scenario/scenario.hpp"

namespace sedem::validation {

struct CheckResult {
  std::string name;      // e.g. "V5 restitution pair B=0.9 v0=1e-2"
  std::string quantity;  // what was measured, with unit
  double reference = 0;
  double measured = 0;
  double tolerance = 0;  // on |measured - reference| / |reference| (relative) unless absolute is set
  bool absolute = false;
  bool pass() const;
  double error() const;
};

// Reference quantities of a sphere of radius r in scenario s (its global material), for checks and tests.
double volume(double r);                                         // [m^3]
double buoyant_weight(const Scenario& s, double r);              // (rho_p - rho_f) V g [N]
double relaxation_time(const Scenario& s, double r, double mu);  // tau = m / (6 pi mu r) [s]
double same_material_e_eff(const Scenario& s);                   // E* of two bodies of the material [Pa]
double pair_k_hertz(const Scenario& s, double r);                // k_H of two equal spheres [N/m^1.5]
double wall_k_hertz(const Scenario& s, double r);                // k_H sphere-plane [N/m^1.5]
// Copies s.material to every species and to the floor's friction and adhesion (after a check changed it).
void sync_material(Scenario& s);

// Seed-paper parameter set (PHYSICS §1) with every automatic field resolved, one species of radius r.
Scenario base_scenario(double radius = 5e-5);
// Particles at the given positions with the scenario's species 0 radius.
Particles make_particles(const std::vector<std::array<double, 3>>& positions, double radius);

CheckResult check_kernels();  // V1: k_H pair and wall
std::vector<CheckResult> check_settling(double fixed_concentration, bool buoyancy = true,
                                        bool exact_drag = false);                                   // V2
std::vector<CheckResult> check_static_column(double youngs_modulus);                                // V4
CheckResult check_restitution(bool wall, double restitution, double speed, double youngs_modulus);  // V5
std::vector<CheckResult> check_contact_time(bool wall, double speed, double youngs_modulus);        // V5 t_c
CheckResult check_friction_slide(double tilt_deg);                                 // V7 acceleration at 10 deg
CheckResult check_pull_off(bool wall, double restitution, double youngs_modulus);  // V8
CheckResult check_adhesive_equilibrium();                                          // V9 (B = 1)
CheckResult check_chatter(double switch_band);                                     // V11: std/mean of f_el

// Rotating spheres (MODEL.md §16, rotation_checks.cpp), one sphere on the floor, no fluid drag:
// V24 on an incline of tilt_deg with floor friction k_fr: a = (5/7) g' sin(theta) and v = omega r when it rolls
// (k_fr >= (2/7) tan(theta)), a = g'(sin(theta) - k_fr cos(theta)) and d omega/dt = (5/2) k_fr g' cos(theta)/r when it
// slides. With rotation off it slides as in V7.
std::vector<CheckResult> check_incline_rolling(double tilt_deg, double friction, bool rotation = true);
// V25 launched sliding at v0 with omega0 = 0 on a level floor: pure rolling at v = (5/7) v0 whatever k_fr.
CheckResult check_sliding_to_rolling(double friction);
// V26 rolling resistance: "cdt" decelerates a rolling sphere at (5/7) mu_r g'; "epsd" holds it at rest on an incline
// with tan(theta) = mu_r / 2 with the static rolling torque w_b sin(theta) (r - delta), below the cap mu_r r N.
CheckResult check_rolling_deceleration(double rolling_friction);
std::vector<CheckResult> check_rolling_static(double rolling_friction);
// V27 twisting resistance: a sphere spinning about the floor's normal at full mobilisation slows at
// d omega_z/dt = mu_tw r N / I = 2.5 mu_tw g' / r.
CheckResult check_twisting_deceleration(double twisting_friction);
// V28 rotational Stokes drag: a free sphere's spin decays as omega0 exp(-t/tau_r), tau_r = I/(8 pi mu r^3), at
// t = 2 tau_r (dt = tau_r/200), with the drag torque in the force pass (first order: 1.5 dt/tau_r) or the exact
// split decay (1e-4).
CheckResult check_spin_drag(bool exact_drag);

// The fast subset run by `sedem validate`.
std::vector<CheckResult> fast_checks();

}  // namespace sedem::validation
