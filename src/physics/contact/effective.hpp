// Mixing rules for unlike materials and sizes (PHYSICS.md §3) and the Hertz stiffness prefactor (§4).
#pragma once
#include <cmath>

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
// Adhesion radius R_ad = 2R* (sphere pair: r for equal spheres; sphere-plane: 2r), §5.
inline double adhesion_radius(double r_eff) { return 2 * r_eff; }

}  // namespace sedem::physics
