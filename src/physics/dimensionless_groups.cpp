// The dimensionless groups of a scenario (dimensionless_groups.hpp) from the §3-§9 formulas of effective.hpp and
// drag.hpp: the Hertz stiffness, the contact time, the Stokes speed and relaxation time.
#include "physics/dimensionless_groups.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/units.hpp"
#include "physics/body/drag.hpp"
#include "physics/contact/effective.hpp"

namespace sedem::physics {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

double adhesive_max_overlap(double k_hertz, double ke, double f_ad) {
  // f(delta) = (2/5) k_H delta^2.5 - f_ad delta - ke is convex with f(0) = -ke <= 0: bracket its root, then bisect.
  auto f = [&](double d) { return 0.4 * k_hertz * d * d * std::sqrt(d) - f_ad * d - ke; };
  if (!(k_hertz > 0) || !(ke > 0)) return kNaN;
  double lo = 0, hi = std::pow(2.5 * ke / k_hertz, 0.4) + std::pow(2.5 * f_ad / k_hertz, 2.0 / 3.0);
  while (f(hi) < 0) hi *= 2;
  for (int k = 0; k < 200 && hi - lo > 1e-15 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

bool group_changed(double before, double after, double tolerance) {
  if (std::isnan(before) || std::isnan(after)) return std::isnan(before) != std::isnan(after);
  if (before == after) return false;  // also 0 = 0 and inf = inf
  if (before == 0 || !std::isfinite(before) || !std::isfinite(after)) return true;
  return std::abs(after / before - 1) > tolerance;
}

std::vector<GroupEntry> dimensionless_groups(const GroupInputs& in) {
  const double r = in.radius, d = 2 * r;
  const double mass = in.density * (4.0 / 3.0) * units::pi * r * r * r;
  const double m_eff = effective_mass(mass, mass);
  const double e_eff = effective_youngs(in.youngs_modulus, in.poisson_ratio, in.youngs_modulus, in.poisson_ratio);
  const double e_wall = in.rigid_walls ? in.youngs_modulus / (1 - in.poisson_ratio * in.poisson_ratio) : e_eff;
  const double k_h = hertz_stiffness(e_eff, effective_radius(r, r), in.paper_hertz);
  const double k_wall = hertz_stiffness(e_wall, r, in.paper_hertz);
  const double f_ad = in.adhesion * adhesion_radius(effective_radius(r, r));  // K_ad R_ad, R_ad = r
  const double w_b = in.density_difference * (4.0 / 3.0) * units::pi * r * r * r * in.g;
  const double v_st = stokes_velocity(r, in.density_difference, in.g, in.viscosity);
  const double v_t = stokes_velocity(r, in.density_difference, in.g, in.suspension_viscosity);
  const double ke = 0.5 * m_eff * v_t * v_t;
  const double delta_m = adhesive_max_overlap(k_h, ke, f_ad);
  const double capture = ke > 0 ? (1 - in.restitution) * f_ad * delta_m / (in.restitution * ke) : kNaN;
  const double t_c = v_t > 0 ? hertz_contact_time(m_eff, k_h, v_t) : kNaN;
  const double tau = mass / stokes_coefficient(in.suspension_viscosity, r);
  const double sigma_y = in.friction * f_ad / (d * d);
  const double piston = in.has_piston ? in.piston_load : kNaN;
  const double delta_eq = std::pow((f_ad + w_b) / k_h, 2.0 / 3.0);
  const double delta_p = in.has_piston ? std::pow(std::max(0.0, in.piston_load) * d * d / k_wall, 2.0 / 3.0) : kNaN;
  const double kick = (1 - in.restitution) * (f_ad + w_b) * in.dt / m_eff;
  const double v_h = in.switch_band * v_t;
  const double band = in.switch_band > 0 ? std::max(v_h, in.chatter_guard * kick) : 0.0;
  return {
      {"E", "Young's modulus", "Pa", in.youngs_modulus, false},
      {"K_ad", "adhesion coefficient", "N/m", in.adhesion, false},
      {"F_ad", "pair adhesion K_ad R_ad, R_ad = r", "N", f_ad, false},
      {"w_b", "buoyant weight (rho_p - rho_f) V g", "N", w_b, false},
      {"v_t", "settling speed 2 r^2 drho g/(9 mu(C))", "m/s", v_t, false},
      {"delta_m", "largest overlap of a pair meeting at v_t", "m", delta_m, false},
      {"t_c", "Hertz contact time at v_t", "s", t_c, false},
      {"tau_p", "relaxation time m/(6 pi mu(C) r)", "s", tau, false},
      {"P", "piston load P_press - P0", "Pa", piston, false},
      {"sigma_y", "adhesive yield stress k_fr F_ad/d^2", "Pa", sigma_y, false},
      {"dt", "time step (estimate at the start)", "s", in.dt, false},
      {"kick", "velocity kick of one L/U switch (1-B)(F_ad + w_b) dt/m*", "m/s", kick, false},
      {"band", "dead band max(v_h, g kick)", "m/s", band, false},
      {"Ca", "capture number (1-B) F_ad delta_m/(B m* v_t^2/2); captured >= 1", "1", capture, true},
      {"Bo", "Bond number F_ad/w_b", "1", w_b > 0 || f_ad > 0 ? f_ad / w_b : kNaN, true},
      {"P/sigma_y", "piston load over the adhesive yield stress", "1", piston / sigma_y, true},
      {"delta_eq/r", "pair overlap under F_ad + w_b, over r", "1", delta_eq / r, true},
      {"delta_P/r", "piston-contact overlap under P d^2, over r", "1", delta_p / r, true},
      {"t_c/tau_p", "contact time over relaxation time", "1", t_c / tau, true},
      {"St", "Stokes number rho_p v_St d/(9 mu0)", "1", in.density * v_st * d / (9 * in.viscosity), true},
      {"kick/band", "switch kick over the dead band: > 1 chatters", "1", kick / band, true},
  };
}

}  // namespace sedem::physics
