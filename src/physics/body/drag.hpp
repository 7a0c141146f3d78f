// Stokes drag (translational, and rotational for rotating runs) with Krieger–Dougherty viscosity (PHYSICS.md §7).
#pragma once
#include <algorithm>
#include <cmath>

#include "core/units.hpp"

namespace sedem::physics {

// mu(C) = mu0 (1 - C/0.6)^-1.5 (Krieger–Dougherty, [eta] = 2.5, C_max = 0.6); C is capped at `cap`.  [Pa s]
inline double krieger_dougherty(double mu0, double concentration, double cap = 0.55) {
  const double c = std::clamp(concentration, 0.0, cap);
  return mu0 * std::pow(1.0 - c / 0.6, -1.5);
}
// Stokes drag coefficient 6 pi mu r: F_d = -coef (v - v_l).  [kg/s]
inline double stokes_coefficient(double mu, double radius) { return 6 * units::pi * mu * radius; }
// Rotational Stokes drag coefficient 8 pi mu r^3 of a sphere in a fluid at rest: T_d = -coef omega.  [kg m^2/s]
inline double rotational_stokes_coefficient(double mu, double radius) {
  return 8 * units::pi * mu * radius * radius * radius;
}
// Terminal settling speed 2 r^2 (rho_p - rho_f) g / (9 mu).  [m/s]
inline double stokes_velocity(double radius, double density_difference, double g, double mu) {
  return 2 * radius * radius * density_difference * g / (9 * mu);
}
// The paper's time scale t0 = 9 mu0 L0 / (2 r^2 drho g): the time to settle through the height L0 at the Stokes speed
// of radius r (§10).  [s]
inline double settling_time_scale(double mu0, double height, double radius, double density_difference, double g) {
  return 9 * mu0 * height / (2 * radius * radius * density_difference * g);
}
// Kozeny–Carman (Blake–Kozeny) permeability k_D = r^2 phi^3 / (37.5 (1-phi)^2), phi the porosity.  [m^2]
inline double kozeny_carman(double radius, double porosity) {
  return radius * radius * porosity * porosity * porosity / (37.5 * (1 - porosity) * (1 - porosity));
}

}  // namespace sedem::physics
