// Mixing rules for unlike materials and sizes (PHYSICS.md §3), the Hertz stiffness prefactor (§4), the Hertz contact
// time and the seed paper's time-step rule (§9).
#pragma once
#include <cmath>
#include <limits>

#include "core/units.hpp"

namespace sedem::physics {

// 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j  [Pa]
inline double effective_youngs(double e_i, double nu_i, double e_j, double nu_j) {
  return 1.0 / ((1 - nu_i * nu_i) / e_i + (1 - nu_j * nu_j) / e_j);
}
// G = E/(2(1+nu));  1/G* = (2-nu_i)/G_i + (2-nu_j)/G_j  [Pa]
inline double shear_modulus(double e, double nu) { return e / (2 * (1 + nu)); }
inline double effective_shear(double e_i, double nu_i, double e_j, double nu_j) {
  return 1.0 / ((2 - nu_i) / shear_modulus(e_i, nu_i) + (2 - nu_j) / shear_modulus(e_j, nu_j));
}
// R* = r_i r_j/(r_i + r_j); a plane has r_j = inf, so R* = r_i.  [m]
inline double effective_radius(double r_i, double r_j) { return r_i * r_j / (r_i + r_j); }
inline double effective_mass(double m_i, double m_j) { return m_i * m_j / (m_i + m_j); }
// Moment of inertia of a solid sphere, I = (2/5) m r^2 [kg m^2], and the rolling inertia of Ai et al. (2011),
// I_r = [1/(I_i + m_i r_i^2) + 1/(I_j + m_j r_j^2)]^-1 (a plane: I_i + m_i r_i^2) [kg m^2].
inline double sphere_inertia(double m, double r) { return 0.4 * m * r * r; }
inline double rolling_inertia(double m_i, double r_i) { return sphere_inertia(m_i, r_i) + m_i * r_i * r_i; }
inline double rolling_inertia(double m_i, double r_i, double m_j, double r_j) {
  return 1.0 / (1.0 / rolling_inertia(m_i, r_i) + 1.0 / rolling_inertia(m_j, r_j));
}
// k_H = (4/3) E* sqrt(R*)  [N/m^1.5]; the paper's R = 2R* makes it sqrt(2) larger (E1).
inline double hertz_stiffness(double e_eff, double r_eff, bool paper) {
  return (4.0 / 3.0) * e_eff * std::sqrt(r_eff) * (paper ? std::sqrt(2.0) : 1.0);
}
// Head-on Hertz collision of effective mass m* at approach speed v: the largest overlap delta_max, from
// (2/5) k_H delta^2.5 = m* v^2 / 2 [m], and the contact time t_c = 2.9432 delta_max / v [s] (§9).
inline constexpr double kContactTimeFactor = 2.9432;
inline double hertz_max_overlap(double m_eff, double k_hertz, double v) {
  return std::pow(5 * m_eff * v * v / (4 * k_hertz), 0.4);
}
inline double hertz_contact_time(double m_eff, double k_hertz, double v) {
  return kContactTimeFactor * hertz_max_overlap(m_eff, k_hertz, v) / v;
}
// The seed paper's adaptive time step (§9): dt = k_t r (25 pi^2 drho^2 / (9 K^2 v_max))^(1/5) with the paper's modulus
// K = (2/3) E/(1 - nu^2) [Pa] (paper_modulus), r the radius [m], drho = rho_p - rho_f [kg/m^3] and v_max the largest
// particle speed [m/s]; infinite at v_max = 0. It is k_t delta_max/v_max for R = r and ignores load stiffening. [s]
inline double paper_modulus(double e, double nu) { return (2.0 / 3.0) * e / (1 - nu * nu); }
inline double paper_time_step(double k_t, double radius, double drho, double modulus, double v_max) {
  if (!(v_max > 0)) return std::numeric_limits<double>::infinity();
  return k_t * radius * std::pow(25 * units::pi * units::pi * drho * drho / (9 * modulus * modulus * v_max), 0.2);
}
// Adhesion radius R_ad = 2R* (sphere pair: r for equal spheres; sphere-plane: 2r), §5.
inline double adhesion_radius(double r_eff) { return 2 * r_eff; }

}  // namespace sedem::physics
