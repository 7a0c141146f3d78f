// `sedem check`: the particles placed as `run` would place them, N and C, t0 and the Stokes speeds, the Hertz
// contact times, the dt estimates, the steps and wall time to expect, the piston and the softening bound (§9).
#include "app/check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "app/outputs.hpp"
#include "core/units.hpp"
#include "physics/body/drag.hpp"
#include "physics/contact/effective.hpp"
#include "physics/dlvo.hpp"
#include "scenario/insertion.hpp"

namespace sedem::app {

void print_check(const Scenario& s) {
  // Place the particles exactly as `run` would, so that check and run agree on validity (a random placement that
  // cannot fit fails here too).
  const Particles p = build_particles(s);
  tracked_slots(s, p);
  fmt::print("scenario: {}\n", s.source_file);
  const std::size_t total = p.size();
  const std::size_t nspecies = std::max<std::size_t>(1, s.species.size());
  std::vector<std::size_t> count(nspecies, 0);
  std::vector<double> volume(nspecies, 0.0);
  double solid_volume = 0, r_ref = 0, r_min = std::numeric_limits<double>::infinity();
  const Material* ref_material = s.species.empty() ? &s.material : &s.species.front().material;
  for (std::size_t i = 0; i < total; ++i) {
    const double r = p.radius[i], v = (4.0 / 3.0) * units::pi * r * r * r;
    const auto k = static_cast<std::size_t>(p.species[i]);
    ++count[k];
    volume[k] += v;
    solid_volume += v;
    if (r > r_ref && !s.species.empty()) ref_material = &s.species[k].material;
    r_ref = std::max(r_ref, r);
    r_min = std::min(r_min, r);
  }
  for (std::size_t k = 0; k < s.species.size(); ++k)
    fmt::print("  species {} '{}': N = {} ({}), volume fraction {:.4g}\n", k, s.species[k].name, count[k],
               s.species[k].distribution.kind, volume[k] / (s.width * s.width * s.height));
  if (s.insertion_mode != "random") fmt::print("  {} insertion: N = {}\n", s.insertion_mode, total);
  const Material& m = *ref_material;
  const double c_domain = solid_volume / (s.width * s.width * s.height);
  const double c = s.fixed_concentration ? *s.fixed_concentration : c_domain;
  const double mu =
      s.viscosity_model == "constant" ? s.viscosity : physics::krieger_dougherty(s.viscosity, c, s.concentration_cap);
  const double drho = s.buoyancy ? m.density - s.fluid_density : m.density;
  const double v_st = physics::stokes_velocity(r_ref, drho, s.g, s.viscosity);
  const double v_t = physics::stokes_velocity(r_ref, drho, s.g, mu);
  const double t0 = physics::settling_time_scale(s.viscosity, s.height, r_ref, drho, s.g);
  fmt::print("  N = {} particles, domain concentration C = {:.5g}, C used in mu(C) = {:.5g}, mu/mu0 = {:.6g}\n", total,
             c_domain, c, mu / s.viscosity);
  fmt::print("  t0 = 9 mu0 L0/(2 r^2 drho g) = {:.5g} s   v_St = {:.5g} m/s   v_t with mu(C) = {:.5g} m/s\n", t0, v_st,
             v_t);

  // Hertz contact time at v_St for a pair of the largest particles, and dt estimates (§9).
  const double mass = m.density * (4.0 / 3.0) * units::pi * std::pow(r_min, 3);
  const double e_eff = physics::effective_youngs(m.youngs_modulus, m.poisson_ratio, m.youngs_modulus, m.poisson_ratio);
  const double k_h = physics::hertz_stiffness(e_eff, 0.5 * r_ref, s.hertz == "paper");
  const double k_h_wall = physics::hertz_stiffness(
      s.rigid_walls ? m.youngs_modulus / (1 - m.poisson_ratio * m.poisson_ratio) : e_eff, r_ref, s.hertz == "paper");
  const double m_ref = m.density * (4.0 / 3.0) * units::pi * std::pow(r_ref, 3);
  const double tc = v_st > 0 ? physics::hertz_contact_time(0.5 * m_ref, k_h, v_st) : 0.0;
  fmt::print("  Hertz contact time at v_St: pair {:.4g} s, sphere-wall {:.4g} s\n", tc,
             v_st > 0 ? physics::hertz_contact_time(m_ref, k_h_wall, v_st) : 0.0);
  double dt = s.dt_value;
  if (s.dt_mode != "fixed") {
    const double v_c = 2 * v_t;
    const double k_max = std::max(k_h, k_h_wall);
    const double dt_coll = v_c > 0 ? s.collision_fraction * physics::hertz_contact_time(0.5 * mass, k_max, v_c) : 1e300;
    // A bed contact carries adhesion plus ~10 buoyant weights; about 6 contacts per particle, k_t/k_n ~ 0.89.
    const double w_b = drho * (4.0 / 3.0) * units::pi * std::pow(r_ref, 3) * s.g;
    const double load = m.adhesion * r_ref + 10 * w_b;
    const double k_n = 1.5 * std::pow(k_h, 2.0 / 3.0) * std::cbrt(load);
    const double dt_stat = load > 0 ? s.stiffness_fraction * std::sqrt(mass / (6 * 1.89 * k_n)) : 1e300;
    const double dt_drag = mu > 0 ? s.drag_fraction * mass / physics::stokes_coefficient(mu, r_min) : 1e300;
    dt = std::min({dt_coll, dt_stat, dt_drag});
    fmt::print("  dt estimate: collision {:.3g} s, stiffness (settled bed) {:.3g} s, drag {:.3g} s -> {:.3g} s\n",
               dt_coll, dt_stat, dt_drag, dt);
  } else {
    fmt::print("  fixed dt = {:.4g} s ({:.1f} steps per pair contact time)\n", dt, tc > 0 ? tc / dt : 0.0);
  }
  const double steps = s.duration / dt;
  // Throughput of one thread measured on the project's 2-core machine (README, Performance): a settling
  // suspension (examples/demo.toml, first 0.1 s) and the settled bed of bench/scenarios/settled_bed.toml.
  constexpr double kBedRate = 6.5e6, kSuspensionRate = 2.4e7;
  const double ps = steps * static_cast<double>(total);
  fmt::print("  duration {:.4g} s -> about {:.3g} steps, {:.3g} particle-steps\n", s.duration, steps, ps);
  fmt::print(
      "  estimated wall time on 1 thread: {} (suspension, {:.2g} particle-steps/s) to {} (settled bed, {:.2g} "
      "particle-steps/s)\n",
      format_duration(ps / kSuspensionRate), kSuspensionRate, format_duration(ps / kBedRate), kBedRate);
  if (m.dlvo) fmt::print("{}\n", physics::dlvo_report(*m.dlvo));
  if (s.piston_mode != "none") {
    // Before the piston meets the cake only R_m resists: v_p = -(P_press - P0) / (mu0 R_m) (§8).
    const double v_free = s.filter_resistance > 0
                              ? (s.piston_pressure - s.outlet_pressure) / (s.viscosity * s.filter_resistance)
                              : std::numeric_limits<double>::infinity();
    fmt::print(
        "  piston ({}): P_press = {:.4g} Pa, R_m = {:.4g} 1/m, free speed {:.4g} m/s: from z = {:.4g} mm to the "
        "sediment's final height takes about {:.3g} s\n",
        s.piston_mode, s.piston_pressure, s.filter_resistance, v_free, 1e3 * s.piston_start,
        (s.piston_start - solid_volume / (s.width * s.width * 0.6)) / v_free);
  }
  // Softening bound (§9): max overlap <= 1 % r needs E* >= (3/4) F_max / (sqrt(R*) (0.01 r)^1.5).
  const double f_max = m.adhesion * r_ref + 10 * drho * (4.0 / 3.0) * units::pi * std::pow(r_ref, 3) * s.g;
  const double e_min = 0.75 * f_max / (std::sqrt(0.5 * r_ref) * std::pow(0.01 * r_ref, 1.5));
  fmt::print(
      "  softening bound: E* >= {:.3g} Pa for overlaps <= 1 % r under adhesion + 10 weights (E* here {:.3g} Pa){}\n",
      e_min, e_eff, e_eff < e_min ? "  WARNING: too soft" : "");
}

}  // namespace sedem::app
