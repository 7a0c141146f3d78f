// `sedem check`: the particles placed as `run` would place them, N and C, t0 and the Stokes speeds, the Hertz
// contact times, the dt estimates, the steps and wall time to expect, the piston, the softening bound (§9) and the
// table of dimensionless groups (§15); and the sanity checks on those numbers that `check` and `run` share.
#include "app/check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "app/outputs.hpp"
#include "app/runner.hpp"
#include "app/stages.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "physics/body/drag.hpp"
#include "physics/contact/effective.hpp"
#include "physics/dimensionless_groups.hpp"
#include "physics/dlvo.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"

namespace sedem::app {

namespace {

constexpr double kMaxReynolds = 0.1;           // Stokes drag (PHYSICS §7) holds for Re << 1
constexpr double kUnitMistakeReynolds = 100;  // far beyond any suspension: a unit mistake

// The characteristic numbers of a scenario with its particles (PHYSICS §9, §10).
struct Estimates {
  std::size_t total = 0;
  std::vector<std::size_t> count;
  std::vector<double> volume;
  double solid_volume = 0, r_ref = 0, r_min = std::numeric_limits<double>::infinity();
  const Material* m = nullptr;  // of the largest particle
  std::size_t ref_species = 0;
  double c_domain = 0, c = 0, mu = 0, drho = 0, v_st = 0, v_t = 0, t0 = 0;
  double e_eff = 0, k_h = 0, k_h_wall = 0, m_ref = 0, tc = 0, tc_wall = 0;
  double dt_coll = 0, dt_stat = 0, dt_drag = 0, dt_estimate = 0;  // the adaptive criteria at the start
  double dt_paper = 0;  // the paper's rule at v_max = v_t ("paper" mode; infinite otherwise)
  double e_min = 0;     // softening bound on E*
};

Estimates estimate(const Scenario& s, const Particles& p) {
  Estimates e;
  e.total = p.size();
  const std::size_t nspecies = std::max<std::size_t>(1, s.species.size());
  e.count.assign(nspecies, 0);
  e.volume.assign(nspecies, 0.0);
  e.m = s.species.empty() ? &s.material : &s.species.front().material;
  for (std::size_t i = 0; i < e.total; ++i) {
    const double r = p.radius[i], v = (4.0 / 3.0) * units::pi * r * r * r;
    const auto k = static_cast<std::size_t>(p.species[i]);
    ++e.count[k];
    e.volume[k] += v;
    e.solid_volume += v;
    if (r > e.r_ref && !s.species.empty()) e.m = &s.species[k].material, e.ref_species = k;
    e.r_ref = std::max(e.r_ref, r);
    e.r_min = std::min(e.r_min, r);
  }
  const Material& m = *e.m;
  e.c_domain = e.solid_volume / (s.width * s.width * s.height);
  e.c = s.fixed_concentration ? *s.fixed_concentration : e.c_domain;
  e.mu = s.viscosity_model == "constant" ? s.viscosity
                                         : physics::krieger_dougherty(s.viscosity, e.c, s.concentration_cap);
  e.drho = s.buoyancy ? m.density - s.fluid_density : m.density;
  e.v_st = physics::stokes_velocity(e.r_ref, e.drho, s.g, s.viscosity);
  e.v_t = physics::stokes_velocity(e.r_ref, e.drho, s.g, e.mu);
  e.t0 = physics::settling_time_scale(s.viscosity, s.height, e.r_ref, e.drho, s.g);

  // Hertz contact time at v_St for a pair of the largest particles, and dt estimates (§9).
  const double mass = m.density * (4.0 / 3.0) * units::pi * std::pow(e.r_min, 3);
  e.e_eff = physics::effective_youngs(m.youngs_modulus, m.poisson_ratio, m.youngs_modulus, m.poisson_ratio);
  e.k_h = physics::hertz_stiffness(e.e_eff, 0.5 * e.r_ref, s.hertz == "paper");
  e.k_h_wall = physics::hertz_stiffness(
      s.rigid_walls ? m.youngs_modulus / (1 - m.poisson_ratio * m.poisson_ratio) : e.e_eff, e.r_ref,
      s.hertz == "paper");
  e.m_ref = m.density * (4.0 / 3.0) * units::pi * std::pow(e.r_ref, 3);
  e.tc = e.v_st > 0 ? physics::hertz_contact_time(0.5 * e.m_ref, e.k_h, e.v_st) : 0.0;
  e.tc_wall = e.v_st > 0 ? physics::hertz_contact_time(e.m_ref, e.k_h_wall, e.v_st) : 0.0;
  const double v_c = 2 * e.v_t;
  const double k_max = std::max(e.k_h, e.k_h_wall);
  e.dt_coll = v_c > 0 ? s.collision_fraction * physics::hertz_contact_time(0.5 * mass, k_max, v_c) : 1e300;
  // A bed contact carries adhesion plus ~10 buoyant weights; about 6 contacts per particle, k_t/k_n ~ 0.89.
  const double w_b = e.drho * (4.0 / 3.0) * units::pi * std::pow(e.r_ref, 3) * s.g;
  const double load = m.adhesion * e.r_ref + 10 * w_b;
  const double k_n = 1.5 * std::pow(e.k_h, 2.0 / 3.0) * std::cbrt(load);
  e.dt_stat = load > 0 ? s.stiffness_fraction * std::sqrt(mass / (6 * 1.89 * k_n)) : 1e300;
  e.dt_drag = e.mu > 0 ? s.drag_fraction * mass / physics::stokes_coefficient(e.mu, e.r_min) : 1e300;
  e.dt_estimate = std::min({e.dt_coll, e.dt_stat, e.dt_drag});
  e.dt_paper = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; s.dt_mode == "paper" && i < e.total; ++i) {  // as the engine: the smallest over particles
    const Material& mi = s.species.empty() ? s.material : s.species[static_cast<std::size_t>(p.species[i])].material;
    e.dt_paper = std::min(e.dt_paper,
                          physics::paper_time_step(s.paper_factor, p.radius[i], mi.density - s.fluid_density,
                                                   physics::paper_modulus(mi.youngs_modulus, mi.poisson_ratio), e.v_t));
  }
  // Softening bound (§9): max overlap <= 1 % r needs E* >= (3/4) F_max / (sqrt(R*) (0.01 r)^1.5), with F_max the
  // adhesion plus the larger of 10 weights and a piston's load on one particle's share of its area, (P - P0) d^2.
  const double weights = 10 * e.drho * (4.0 / 3.0) * units::pi * std::pow(e.r_ref, 3) * s.g;
  const double pressed = s.piston_mode != "none" ? (s.piston_pressure - s.outlet_pressure) * 4 * e.r_ref * e.r_ref : 0;
  const double f_max = m.adhesion * e.r_ref + std::max(weights, pressed);
  e.e_min = 0.75 * f_max / (std::sqrt(0.5 * e.r_ref) * std::pow(0.01 * e.r_ref, 1.5));
  return e;
}

// The key that gave a species' material value: its own override, else [material].
std::string material_key(const Scenario& s, std::size_t k, const std::string& key) {
  const std::string own = fmt::format("species.{}.material.{}", k, key);
  return s.where.count(own) ? own : "material." + key;
}

}  // namespace

std::vector<physics::GroupEntry> scenario_groups(const Scenario& s, const Particles& p) {
  const Estimates e = estimate(s, p);
  const Material& m = *e.m;
  physics::GroupInputs in;
  in.radius = e.r_ref;
  in.density = m.density;
  in.density_difference = e.drho;
  in.youngs_modulus = m.youngs_modulus;
  in.poisson_ratio = m.poisson_ratio;
  in.paper_hertz = s.hertz == "paper";
  in.rigid_walls = s.rigid_walls;
  in.restitution = m.restitution_energy;
  in.friction = m.friction;
  in.adhesion = m.adhesion;
  in.g = s.g;
  in.viscosity = s.viscosity;
  in.suspension_viscosity = e.mu;
  in.has_piston = s.piston_mode != "none";
  in.piston_load = s.piston_pressure - s.outlet_pressure;
  in.dt = s.dt_mode == "fixed" ? s.dt_value : s.dt_mode == "paper" ? std::min(e.dt_paper, e.dt_drag) : e.dt_estimate;
  in.switch_band = s.switch_band;
  in.chatter_guard = s.chatter_guard;
  return physics::dimensionless_groups(in);
}

void print_groups(const std::vector<physics::GroupEntry>& groups, const std::vector<physics::GroupEntry>* softened) {
  const auto number = [](double v) { return std::isnan(v) ? std::string("n/a") : fmt::format("{:.4g}", v); };
  fmt::print("  {:<11} {:<64} {:<5} {:>11}", "symbol", "quantity (pair of the largest particles)", "unit",
             softened ? "original" : "value");
  if (softened) fmt::print(" {:>11} {:>10}  {}", "softened", "ratio", "(groups: > 10 % is changed)");
  fmt::print("\n");
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const physics::GroupEntry& g = groups[k];
    fmt::print("  {:<11} {:<64} {:<5} {:>11}", g.symbol, g.meaning, g.unit, number(g.value));
    if (softened) {
      const double after = (*softened)[k].value;
      fmt::print(" {:>11} {:>10}", number(after), number(after / g.value));
      if (g.is_group && !(std::isnan(g.value) && std::isnan(after)))  // a row that applies to neither: no verdict
        fmt::print("  {}", physics::group_changed(g.value, after) ? "CHANGED" : "kept");
    }
    fmt::print("\n");
  }
}

namespace {

// The realised size distribution of each polydisperse species beside its target (size_distribution.csv of a run).
void print_size_distribution(const Scenario& s, const Particles& p) {
  for (std::size_t k = 0; k < s.species.size(); ++k) {
    const SizeDistribution& d = s.species[k].distribution;
    if (d.kind == "mono") continue;
    fmt::print("  species {} size distribution ({}, basis {}): diameter [m], count, number and volume fractions "
               "realised (target)\n",
               k, d.kind, basis_of(d));
    for (const SizeBin& b : size_bins(s, k, p))
      fmt::print("    {:>10.4g} {:>10.4g} {:>9} {:>8.4f} ({:.4f}) {:>8.4f} ({:.4f})\n", 2 * b.lo, 2 * b.hi, b.count,
                 b.number, b.target_number, b.volume, b.target_volume);
  }
}

}  // namespace

void print_check(const Scenario& s) {
  // Place the particles exactly as `run` would, so that check and run agree on validity (a random placement that
  // cannot fit fails here too).
  std::string dense_report;
  const Particles p = build_particles(s, &dense_report);
  tracked_slots(s, p);
  report_sanity(s, p, stderr);
  build_system(s, Particles(p));  // as `run` builds it (the engine refuses e.g. a piston without resistance)
  fmt::print("scenario: {}\n", s.source_file);
  const Estimates e = estimate(s, p);
  for (std::size_t k = 0; k < s.species.size(); ++k)
    fmt::print("  species {} '{}': N = {} ({}), volume fraction {:.4g}\n", k, s.species[k].name, e.count[k],
               s.species[k].distribution.kind, e.volume[k] / (s.width * s.width * s.height));
  if (s.insertion_mode == "random" || s.insertion_mode == "dense") print_size_distribution(s, p);
  if (!dense_report.empty()) fmt::print("  {}\n", dense_report);
  if (s.insertion_mode != "random") fmt::print("  {} insertion: N = {}\n", s.insertion_mode, e.total);
  const Material& m = *e.m;
  fmt::print("  N = {} particles, domain concentration C = {:.5g}, C used in mu(C) = {:.5g}, mu/mu0 = {:.6g}\n",
             e.total, e.c_domain, e.c, e.mu / s.viscosity);
  fmt::print("  t0 = 9 mu0 L0/(2 r^2 drho g) = {:.5g} s   v_St = {:.5g} m/s   v_t with mu(C) = {:.5g} m/s\n", e.t0,
             e.v_st, e.v_t);
  fmt::print("  Hertz contact time at v_St: pair {:.4g} s, sphere-wall {:.4g} s\n", e.tc, e.tc_wall);
  double dt = s.dt_value;
  if (s.dt_mode == "paper") {
    dt = std::min(e.dt_paper, e.dt_drag);
    fmt::print(
        "  dt (the paper's rule, k_t = {:g}): {:.3g} s at v_max = v_t, rising as v_max^(-1/5) as the bed comes to rest; "
        "the adaptive estimate is {:.3g} s (collision {:.3g} s, stiffness (settled bed) {:.3g} s, drag {:.3g} s)\n",
        s.paper_factor, e.dt_paper, e.dt_estimate, e.dt_coll, e.dt_stat, e.dt_drag);
  } else if (s.dt_mode != "fixed") {
    dt = e.dt_estimate;
    fmt::print("  dt estimate: collision {:.3g} s, stiffness (settled bed) {:.3g} s, drag {:.3g} s -> {:.3g} s\n",
               e.dt_coll, e.dt_stat, e.dt_drag, dt);
  } else {
    fmt::print("  fixed dt = {:.4g} s ({:.1f} steps per pair contact time)\n", dt, e.tc > 0 ? e.tc / dt : 0.0);
  }
  const double steps = s.duration / dt;
  // Throughput of one thread measured on the project's 2-core machine (README, Performance) with the engine of the
  // sixth speed round: a settling suspension (examples/demo.toml, first 0.1 s: 7.4e7 against 5.6e7 the commit
  // before, in the same minutes; 3.6e7 was this constant's value two rounds ago, from a slow hour) and the settled
  // bed of bench/scenarios/settled_bed.toml (2.1e7, 1.14x the commit before; 1.35e7 in an hour when the whole machine
  // ran slow). Both are kept a little below the measurements: the machine's hours differ by 20-40 %.
  constexpr double kBedRate = 1.9e7, kSuspensionRate = 4.5e7;
  const double ps = steps * static_cast<double>(e.total);
  fmt::print("  duration {:.4g} s -> about {:.3g} steps, {:.3g} particle-steps\n", s.duration, steps, ps);
  fmt::print(
      "  estimated wall time on 1 thread: {} (suspension, {:.2g} particle-steps/s) to {} (settled bed, {:.2g} "
      "particle-steps/s)\n",
      format_duration(ps / kSuspensionRate), kSuspensionRate, format_duration(ps / kBedRate), kBedRate);
  // On 2 threads as `sedem run --threads 2` steps (app/runner.hpp: ranks_for), over one thread, on the same machine in
  // the same minutes (make bench, 2026-12-18): as 2 ranks the bed 1.57x, the 2000-sphere suspension 1.43x and S2's
  // start 1.45x; as a team the 2e4 suspension 1.5x and the 2e5 one 1.77x; below 512 particles the team's tuner keeps
  // one thread where two are slower.
  const bool feed = s.feed_rate > 0 || s.feed_filtration;
  const bool as_ranks = ranks_for(e.total, 2, feed) == 2;
  const double bed2 = as_ranks ? 1.55 : e.total >= 2 * kRanksBelow ? 1.5 : 1.0;
  const double suspension2 = as_ranks ? 1.4 : e.total >= 2 * kRanksBelow ? 1.5 : 1.0;
  fmt::print("  estimated wall time on 2 threads ({}): {} (suspension) to {} (settled bed)\n",
             as_ranks ? "as 2 ranks" : "as a team", format_duration(ps / (suspension2 * kSuspensionRate)),
             format_duration(ps / (bed2 * kBedRate)));
  if (m.dlvo) fmt::print("{}\n", physics::dlvo_report(*m.dlvo));
  if (s.piston_mode != "none") {
    // Before the piston meets the cake only R_m resists: v_p = -(P_press - P0) / (mu0 R_m) (§8).
    const double v_free = s.filter_resistance > 0
                              ? (s.piston_pressure - s.outlet_pressure) / (s.viscosity * s.filter_resistance)
                              : std::numeric_limits<double>::infinity();
    // The defaults of pressure and filter resistance are the seed paper's case values: say so where they were not
    // given.
    auto origin = [&](const char* key) {
      return s.where.count(key) ? std::string() : std::string(" (default: the seed paper's case value)");
    };
    const bool own_filter = s.where.count("piston.filter_resistance") || s.where.count("piston.filter_permeability");
    fmt::print(
        "  piston ({}): P_press = {:.4g} Pa{}, R_m = {:.4g} 1/m{}, free speed {:.4g} m/s: from z = {:.4g} mm to the "
        "sediment's final height takes about {:.3g} s\n",
        s.piston_mode, s.piston_pressure, origin("piston.pressure"), s.filter_resistance,
        own_filter ? std::string() : origin("piston.filter_resistance"), v_free, 1e3 * s.piston_start,
        (s.piston_start - e.solid_volume / (s.width * s.width * 0.6)) / v_free);
  }
  fmt::print(
      "  softening bound: E* >= {:.3g} Pa for overlaps <= 1 % r under adhesion + {} (E* here {:.3g} Pa){}\n",
      e.e_min, s.piston_mode != "none" ? "the piston's load" : "10 weights", e.e_eff,
      e.e_eff < e.e_min ? "  WARNING: too soft" : "");
  fmt::print("{}", stage_plan_text(s));
  fmt::print("dimensionless groups (PHYSICS §15; `sedem soften` shows how a softer E changes them):\n");
  print_groups(scenario_groups(s, p), nullptr);
}

std::vector<std::string> sanity_warnings(const Scenario& s, const Particles& p) {
  std::vector<std::string> warnings, errors;
  if (p.size() == 0) return warnings;
  const Estimates e = estimate(s, p);
  const bool settling = s.g > 0 && s.buoyancy && s.piston_mode == "none";
  // Every species against the fluid: a lighter one rises for ever in a box open at the top.
  for (std::size_t k = 0; k < std::max<std::size_t>(1, s.species.size()); ++k) {
    const Material& m = s.species.empty() ? s.material : s.species[k].material;
    if (!s.buoyancy || m.density > s.fluid_density || (k < e.count.size() && e.count[k] == 0)) continue;
    const std::string key = s.species.empty() ? "material.density" : material_key(s, k, "density");
    const std::string at = location(s, s.where.count(key) ? key : "fluid.density");
    const std::string what =
        fmt::format("{}: [{}] density = {:g} kg/m^3 is {} [fluid] density = {:g} kg/m^3", at,
                    key.substr(0, key.rfind('.')), m.density, m.density < s.fluid_density ? "below" : "equal to",
                    s.fluid_density);
    if (settling && m.density < s.fluid_density)
      errors.push_back(what + fmt::format(": the particles rise instead of settling (t0 = {:.3g} s < 0); expected a "
                                          "particle density above the fluid's (in kg/m^3, not g/cm^3)",
                                          physics::settling_time_scale(s.viscosity, s.height, e.r_ref,
                                                                       m.density - s.fluid_density, s.g)));
    else
      warnings.push_back(what + ": the particles do not settle");
  }
  if (s.viscosity == 0 && s.g > 0 && e.drho != 0)
    errors.push_back(fmt::format("{}: [fluid] viscosity = 0: the Stokes velocity is infinite and the dt estimate "
                                 "undefined; expected a viscosity > 0 (Pa s; water: 1e-3)",
                                 location(s, "fluid.viscosity")));
  else if (!std::isfinite(e.v_st) || !std::isfinite(e.dt_estimate) || !(e.dt_estimate > 0) || std::isnan(e.t0))
    errors.push_back(fmt::format("{}: the characteristic numbers are not finite (v_St = {:g} m/s, t0 = {:g} s, dt "
                                 "estimate = {:g} s); expected finite material and fluid values",
                                 s.source_file, e.v_st, e.t0, e.dt_estimate));
  if (!errors.empty()) throw InputError(errors);

  const double reynolds = s.viscosity > 0 ? 2 * e.r_ref * s.fluid_density * std::abs(e.v_st) / s.viscosity : 0.0;
  if (reynolds > kMaxReynolds)
    warnings.push_back(fmt::format("{}: particle Reynolds number Re = 2 r rho_f v_St / mu0 = {:.3g} > {:g} (r = {:g} "
                                   "m, v_St = {:.4g} m/s): Stokes drag (Re << 1) underestimates the drag there{}",
                                   location(s, "fluid.viscosity"), reynolds, kMaxReynolds, e.r_ref, e.v_st,
                                   reynolds > kUnitMistakeReynolds ? " (lengths in mm instead of m?)" : ""));
  if (s.dt_mode == "fixed" && s.dt_value > e.dt_estimate)
    warnings.push_back(fmt::format("{}: [time_step] value = {:g} s is {:.3g} x the adaptive estimate {:.3g} s "
                                   "(collision {:.3g} s, stiffness {:.3g} s, drag {:.3g} s): contacts may blow up",
                                   location(s, "time_step.value"), s.dt_value, s.dt_value / e.dt_estimate,
                                   e.dt_estimate, e.dt_coll, e.dt_stat, e.dt_drag));
  if (e.e_eff < e.e_min) {
    const std::string key =
        s.species.empty() ? "material.youngs_modulus" : material_key(s, e.ref_species, "youngs_modulus");
    warnings.push_back(fmt::format("{}: [{}] youngs_modulus = {:g} Pa: E* = {:.3g} Pa is below the softening bound "
                                   "{:.3g} Pa (PHYSICS §9): overlaps may exceed 1 % of r under adhesion + {}",
                                   location(s, key), key.substr(0, key.rfind('.')), e.m->youngs_modulus, e.e_eff,
                                   e.e_min, s.piston_mode != "none" ? "the piston's load" : "10 weights"));
  }
  return warnings;
}

void report_sanity(const Scenario& s, const Particles& p, std::FILE* out) {
  const std::vector<std::string> warnings = sanity_warnings(s, p);
  if (out)
    for (const auto& w : warnings) fmt::print(out, "sedem: warning: {}\n", w);
}

}  // namespace sedem::app
