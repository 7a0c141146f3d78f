// Analytic physics checks (PHYSICS.md §12, §14). Each builds a tiny system, runs it with a stated dt and
// compares one measured quantity with its closed-form reference. Tolerances are the ones of §14.
#include "validation/checks.hpp"
#include "scenario/build_system.hpp"

#include <array>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "core/units.hpp"
#include "integrate/system.hpp"
#include "physics/body/drag.hpp"
#include "physics/contact/effective.hpp"

namespace sedem::validation {
namespace {

constexpr double kPi = units::pi;

}  // namespace

double volume(double r) { return (4.0 / 3.0) * kPi * r * r * r; }
double buoyant_weight(const Scenario& s, double r) { return (s.material.density - s.fluid_density) * volume(r) * s.g; }
double relaxation_time(const Scenario& s, double r, double mu) {
  return s.material.density * volume(r) / physics::stokes_coefficient(mu, r);
}
double same_material_e_eff(const Scenario& s) {
  const Material& m = s.material;
  return physics::effective_youngs(m.youngs_modulus, m.poisson_ratio, m.youngs_modulus, m.poisson_ratio);
}
double pair_k_hertz(const Scenario& s, double r) {
  return physics::hertz_stiffness(same_material_e_eff(s), physics::effective_radius(r, r), false);
}
double wall_k_hertz(const Scenario& s, double r) { return physics::hertz_stiffness(same_material_e_eff(s), r, false); }
void sync_material(Scenario& s) {
  for (auto& sp : s.species) sp.material = s.material;
  s.bottom_friction = s.material.friction;
  s.bottom_adhesion = s.material.adhesion;
}

namespace {

// Frictionless, non-adhesive, no gravity and no fluid: the setting of the contact checks.
Scenario contact_scenario(double restitution, double youngs_modulus) {
  Scenario s = base_scenario();
  s.g = 0;
  s.viscosity = 0;
  s.material.restitution_energy = restitution;
  s.material.youngs_modulus = youngs_modulus;
  s.material.friction = 0;
  s.material.adhesion = 0;
  sync_material(s);
  return s;
}

double contact_time(double m_eff, double k_hertz, double v) { return physics::hertz_contact_time(m_eff, k_hertz, v); }

struct Collision {
  double restitution;   // |v_rel after| / |v_rel before|
  double contact_time;  // time with overlap > 0 [s]
};

// Head-on collision at speed `speed`: a pair approaching along x, or a sphere falling onto the floor.
Collision collide(bool wall, double restitution, double speed, double youngs_modulus, double steps_per_contact) {
  Scenario s = contact_scenario(restitution, youngs_modulus);
  const double r = s.species[0].distribution.radius;
  const double w = s.width, zc = 0.5 * s.height;
  const double gap = 1e-3 * r;
  Particles p =
      wall ? make_particles({{{0.5 * w, 0.5 * w, r + gap}}}, r)
           : make_particles({{{0.5 * w - r - gap / 2, 0.5 * w, zc}}, {{0.5 * w + r + gap / 2, 0.5 * w, zc}}}, r);
  if (wall) {
    p.vz[0] = -speed;
  } else {
    p.vx[0] = 0.5 * speed;
    p.vx[1] = -0.5 * speed;
  }
  const double m = s.material.density * volume(r);
  const double tc =
      wall ? contact_time(m, wall_k_hertz(s, r), speed) : contact_time(0.5 * m, pair_k_hertz(s, r), speed);
  System sys = build_system(s, std::move(p));
  sys.set_fixed_dt(tc / steps_per_contact);
  // Surface gap (negative while overlapping); contact start and end are interpolated within the step.
  auto gap_now = [&] {
    const auto& q = sys.particles();
    return wall ? q.z[0] - r : (q.x[1] - q.x[0]) - 2 * r;
  };
  const double t_limit = 10 * tc + gap / speed;
  double t_in = -1, t_out = -1;
  while (sys.time() < t_limit) {
    const double g0 = gap_now(), t0 = sys.time();
    sys.step();
    const double g1 = gap_now();
    const double crossing = t0 + (sys.time() - t0) * g0 / (g0 - g1);
    if (g0 >= 0 && g1 < 0 && t_in < 0) t_in = crossing;
    if (g0 < 0 && g1 >= 0 && t_in >= 0) {
      t_out = crossing;
      break;
    }
  }
  const auto& q = sys.particles();
  const double v_after = wall ? q.vz[0] : q.vx[1] - q.vx[0];
  return {std::abs(v_after) / speed, t_out - t_in};
}

}  // namespace

bool CheckResult::pass() const { return std::isfinite(measured) && error() <= tolerance; }
double CheckResult::error() const {
  const double d = std::abs(measured - reference);
  return absolute ? d : d / std::abs(reference);
}

Scenario base_scenario(double radius) {
  Scenario s;
  s.source_file = "<validation>";
  Species sp;
  sp.name = "particles";
  sp.distribution.radius = radius;
  sp.count = 1;
  s.species.push_back(sp);
  s.fixed_concentration = 0.0;
  s.gap = 1e-3 * radius;
  s.skin = 0.4 * radius;
  sync_material(s);
  return s;
}

Particles make_particles(const std::vector<std::array<double, 3>>& positions, double radius) {
  Particles p;
  p.resize(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    p.x[i] = positions[i][0];
    p.y[i] = positions[i][1];
    p.z[i] = positions[i][2];
    p.radius[i] = radius;
    p.id[i] = static_cast<std::int64_t>(i);
  }
  return p;
}

CheckResult check_kernels() {
  // §12: k_H pair = 3.4722e8 N m^-1.5 at the seed parameters (5 significant digits given).
  const Scenario s = base_scenario();
  return {"V1 Hertz k_H pair (seed)", "k_H [N/m^1.5]", 3.4722e8, pair_k_hertz(s, 5e-5), 2e-5};
}

std::vector<CheckResult> check_settling(double fixed_concentration, bool buoyancy, bool exact_drag) {
  Scenario s = base_scenario();
  s.fixed_concentration = fixed_concentration;
  s.buoyancy = buoyancy;
  s.exact_drag = exact_drag;
  const double r = 5e-5;
  System sys = build_system(s, make_particles({{{0.5 * s.width, 0.5 * s.width, 0.5 * s.height}}}, r));
  const double mu = sys.viscosity();
  const double tau = relaxation_time(s, r, mu);
  const double drho = buoyancy ? s.material.density - s.fluid_density : s.material.density;
  const double v_t = physics::stokes_velocity(r, drho, s.g, mu);
  sys.set_fixed_dt(tau / 200);
  std::vector<CheckResult> out;
  const std::string label = fmt::format("V2 settling C_KD={}{}{}", fixed_concentration, buoyancy ? "" : " rho g",
                                        exact_drag ? " exact drag" : "");
  // §12: 8.1750e-3 m/s, 6.2189e-3 m/s with KD at C = 0.1, 1.3625e-2 m/s without buoyancy (literal eq. 2).
  const double reference_v_t = !buoyancy ? 1.3625e-2 : (fixed_concentration > 0 ? 6.2189e-3 : 8.1750e-3);
  if (buoyancy || fixed_concentration == 0)
    out.push_back({label + " terminal speed", "v_t [m/s]", reference_v_t, v_t, 1e-4});
  for (double t_over_tau : {10.0, 20.0}) {
    while (sys.time() < t_over_tau * tau - 1e-12 * tau) sys.step();
    const double expected = -v_t * (1 - std::exp(-sys.time() / tau));
    out.push_back(
        {fmt::format("{} v(t={}tau)", label, t_over_tau), "v_z [m/s]", expected, sys.particles().vz[0], 1e-4});
  }
  return out;
}

std::vector<CheckResult> check_static_column(double youngs_modulus) {
  Scenario s = base_scenario();
  s.material.restitution_energy = 1;
  s.material.friction = 0;
  s.material.adhesion = 0;
  s.material.youngs_modulus = youngs_modulus;
  sync_material(s);
  const double r = 5e-5;
  const int n = 10;
  std::vector<std::array<double, 3>> pos;
  for (int k = 0; k < n; ++k) pos.push_back({0.5 * s.width, 0.5 * s.width, r + 2 * r * k});
  System sys = build_system(s, make_particles(pos, r));
  const double m = s.material.density * volume(r);
  const double tau = m / physics::stokes_coefficient(sys.viscosity(), r);
  while (sys.time() < 40 * tau) sys.step();  // oscillations decay as exp(-t/(2 tau)): 2e-9 left
  const auto& q = sys.particles();
  const double w_b = buoyant_weight(s, r);
  std::vector<CheckResult> out;
  const double floor_ref = std::pow(n * w_b / wall_k_hertz(s, r), 2.0 / 3.0);
  out.push_back({"V4 static column floor overlap", "delta_1 [m]", floor_ref, r - q.z[0], 5e-3});
  const double pair_ref = std::pow((n - 1) * w_b / pair_k_hertz(s, r), 2.0 / 3.0);
  out.push_back({"V4 static column contact 1-2 overlap", "delta_2 [m]", pair_ref, 2 * r - (q.z[1] - q.z[0]), 5e-3});
  double worst = 0;  // every contact k carries N-k+1 weights
  for (int k = 2; k < n; ++k) {
    const double ref = std::pow((n - k) * w_b / pair_k_hertz(s, r), 2.0 / 3.0);
    worst = std::max(worst, std::abs(2 * r - (q.z[k] - q.z[k - 1]) - ref) / ref);
  }
  out.push_back({"V4 static column worst contact k>=3", "rel. error", 0, worst, 5e-3, true});
  out.push_back({"V4 static column floor force", "F [N]", n * w_b, sys.contact_summary().floor_force, 1e-6});
  return out;
}

CheckResult check_restitution(bool wall, double restitution, double speed, double youngs_modulus) {
  // t_c/dt = 400: the L -> U switch lags the turning point by up to one step, an O(dt^2) energy error
  // that reaches 1e-4 in e at t_c/dt = 200 for B = 0.5.
  const Collision c = collide(wall, restitution, speed, youngs_modulus, 400);
  return {fmt::format("V5 restitution {} B={} v0={:g}", wall ? "wall" : "pair", restitution, speed), "e",
          std::sqrt(restitution), c.restitution, 1e-4};
}

std::vector<CheckResult> check_contact_time(bool wall, double speed, double youngs_modulus) {
  Scenario s = contact_scenario(1.0, youngs_modulus);
  const double r = 5e-5, m = s.material.density * volume(r);
  const double tc =
      wall ? contact_time(m, wall_k_hertz(s, r), speed) : contact_time(0.5 * m, pair_k_hertz(s, r), speed);
  std::vector<CheckResult> out;
  for (double steps : {100.0, 200.0}) {
    const Collision c = collide(wall, 1.0, speed, youngs_modulus, steps);
    out.push_back({fmt::format("V5 contact time {} v0={:g} tc/dt={}", wall ? "wall" : "pair", speed, steps), "t_c [s]",
                   tc, c.contact_time, 1e-2});
  }
  return out;
}

CheckResult check_friction_slide(double tilt_deg) {
  Scenario s = base_scenario();
  s.viscosity = 0;  // acceleration test: mu = 0
  s.tilt = tilt_deg * kPi / 180;
  s.material.adhesion = 0;
  sync_material(s);
  const double r = 5e-5, w_b = buoyant_weight(s, r);
  const double delta = std::pow(w_b * std::cos(s.tilt) / wall_k_hertz(s, r), 2.0 / 3.0);
  System sys = build_system(s, make_particles({{{0.5 * s.width, 0.5 * s.width, r - delta}}}, r));
  sys.set_fixed_dt(2e-8);
  const double g_eff = s.g * (s.material.density - s.fluid_density) / s.material.density;
  const double a_ref = g_eff * (std::sin(s.tilt) - s.material.friction * std::cos(s.tilt));
  while (sys.time() < 1e-3) sys.step();  // the spring loads up and sliding starts
  const double t1 = sys.time(), v1 = sys.particles().vx[0];
  while (sys.time() < 3e-3) sys.step();
  const double a = (sys.particles().vx[0] - v1) / (sys.time() - t1);
  return {fmt::format("V7 sliding at {} deg", tilt_deg), "a [m/s^2]", a_ref, a, 5e-3};
}

CheckResult check_pull_off(bool wall, double restitution, double youngs_modulus) {
  Scenario s = contact_scenario(restitution, youngs_modulus);
  s.material.adhesion = 100;
  sync_material(s);
  const double r = 5e-5;
  const double f_ad = s.material.adhesion * (wall ? 2 * r : r);  // K_ad R_ad, R_ad = 2R*
  const double k_h = wall ? wall_k_hertz(s, r) : pair_k_hertz(s, r);
  const double delta = std::pow(f_ad / k_h, 2.0 / 3.0);
  const double w = s.width, zc = 0.5 * s.height;
  // In the pair case each sphere is pulled outward with F, so the contact carries F.
  Particles p =
      wall ? make_particles({{{0.5 * w, 0.5 * w, r - delta}}}, r)
           : make_particles({{{0.5 * w, 0.5 * w, zc - r + delta / 2}}, {{0.5 * w, 0.5 * w, zc + r - delta / 2}}}, r);
  System sys = build_system(s, std::move(p));
  const double m = s.material.density * volume(r);
  const double k_n = 1.5 * k_h * std::sqrt(delta);
  const double period = 2 * kPi * std::sqrt((wall ? m : 0.5 * m) / k_n);
  sys.set_fixed_dt(period / 100);
  const double ramp_time = 400 * period;
  const double rate = 2 * f_ad / ramp_time;  // reaches 2 F_ad at the end of the ramp
  const std::size_t np = sys.particles().size();
  sys.external_loads().fx.assign(np, 0.0);
  sys.external_loads().fy.assign(np, 0.0);
  sys.external_loads().fz.assign(np, 0.0);
  auto in_contact = [&] {
    const auto& q = sys.particles();
    return wall ? q.z[0] < r : (q.z[1] - q.z[0]) < 2 * r;
  };
  double detach = -1;
  while (sys.time() < ramp_time) {
    const double f = rate * (sys.time() + sys.dt());  // the force acting at the end of this step
    if (wall) {
      sys.external_loads().fz[0] = f;
    } else {
      sys.external_loads().fz[0] = -f;
      sys.external_loads().fz[1] = f;
    }
    sys.step();
    if (!in_contact()) {
      detach = rate * sys.time();
      break;
    }
  }
  return {fmt::format("V8 pull-off {} B={} E={:g}", wall ? "wall" : "pair", restitution, youngs_modulus), "F [N]", f_ad,
          detach, 1e-2};
}

CheckResult check_adhesive_equilibrium() {
  Scenario s = base_scenario();
  s.g = 0;
  s.material.restitution_energy = 1;
  s.material.friction = 0;
  s.material.adhesion = 100;
  sync_material(s);
  const double r = 5e-5, f_ad = s.material.adhesion * 2 * r;
  const double ref = std::pow(f_ad / wall_k_hertz(s, r), 2.0 / 3.0);
  System sys = build_system(s, make_particles({{{0.5 * s.width, 0.5 * s.width, r - 0.5 * ref}}}, r));
  const double tau = s.material.density * volume(r) / physics::stokes_coefficient(sys.viscosity(), r);
  while (sys.time() < 30 * tau) sys.step();
  return {"V9 adhesive equilibrium floor B=1", "delta_eq [m]", ref, r - sys.particles().z[0], 1e-3};
}

CheckResult check_chatter(double switch_band) {
  Scenario s = base_scenario();
  s.switch_band = switch_band;
  s.fixed_concentration = 0.1;
  s.material.adhesion = 0;
  sync_material(s);
  const double r = 5e-5;
  const double delta = std::pow(buoyant_weight(s, r) / wall_k_hertz(s, r), 2.0 / 3.0);
  System sys = build_system(s, make_particles({{{0.5 * s.width, 0.5 * s.width, r - delta}}}, r));
  const double tau = s.material.density * volume(r) / physics::stokes_coefficient(sys.viscosity(), r);
  while (sys.time() < 20 * tau) sys.step();
  std::vector<double> f;
  for (int k = 0; k < 1000; ++k) {
    sys.step();
    f.push_back(sys.contact_summary().elastic_sum[0]);
  }
  const double mean = std::accumulate(f.begin(), f.end(), 0.0) / static_cast<double>(f.size());
  double var = 0;
  for (double v : f) var += (v - mean) * (v - mean);
  const double ratio = std::sqrt(var / static_cast<double>(f.size())) / mean;
  return {fmt::format("V11 chatter switch_band={:g}", switch_band), "std/mean f_el", 0, ratio, 1e-3, true};
}

std::vector<CheckResult> fast_checks() {
  std::vector<CheckResult> out{check_kernels()};
  for (double c : {0.0, 0.1})
    for (auto& r : check_settling(c)) out.push_back(r);
  for (auto& r : check_static_column(1e11)) out.push_back(r);
  for (bool wall : {false, true}) out.push_back(check_restitution(wall, 0.9, 1e-2, 1e11));
  for (auto& r : check_contact_time(false, 1e-2, 1e7)) out.push_back(r);
  out.push_back(check_friction_slide(10));
  out.push_back(check_pull_off(true, 0.9, 1e11));
  out.push_back(check_pull_off(false, 0.9, 1e11));
  out.push_back(check_adhesive_equilibrium());
  out.push_back(check_chatter(1e-4));
  for (const auto& [tilt, friction] : {std::pair{10.0, 0.1}, std::pair{10.0, 0.02}})
    for (auto& r : check_incline_rolling(tilt, friction)) out.push_back(r);
  out.push_back(check_sliding_to_rolling(0.1));
  out.push_back(check_rolling_deceleration(0.05));
  for (auto& r : check_rolling_static(0.1)) out.push_back(r);
  out.push_back(check_twisting_deceleration(0.05));
  for (bool exact : {false, true}) out.push_back(check_spin_drag(exact));
  return out;
}

}  // namespace sedem::validation
