// Static validation against analytic references (PHYSICS.md §14): V4 overlaps inside the hysteresis band,
// V14 force balance of a sediment (floor force and the slab stress sigma_zz), V16 settling front.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "analysis/stress.hpp"
#include "core/units.hpp"
#include "integrate/system.hpp"
#include "physics/contact/effective.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "validation/checks.hpp"

namespace sedem::validation {
namespace {

constexpr double kPi = units::pi;
constexpr double kR = 5e-5;  // seed radius [m]

// ---------------------------------------------------------------------------------------------------------------
// V4 with B = 0.9: the S1 column (as check_static_column) relaxed under drag. Contact k (k = 1 the floor) carries
// F = (N - k + 1) w_b, and with hysteresis a resting overlap may sit anywhere in [(F/k_H)^2/3, (F/(B k_H))^2/3]
// (§4): the state in which the contact came to rest decides. The band is 7.3 % wide and the residual
// oscillation is ~e^-t/(2 tau), so the band edges get a slack of 1e-6 only; the floor force is 10 w_b within 1e-6.

struct Column {
  std::vector<double> overlap, lo, hi;  // delta_k and its band [m], k = 1 .. N
  double floor_force, weight;           // [N]
};

Column relaxed_column(double youngs_modulus, double switch_band, double t_over_tau, double chatter_guard) {
  Scenario s = base_scenario(kR);
  const double b = 0.9;
  s.material.restitution_energy = b;
  s.material.friction = 0;
  s.material.adhesion = 0;
  s.material.youngs_modulus = youngs_modulus;
  s.switch_band = switch_band;
  s.chatter_guard = chatter_guard;
  sync_material(s);
  const int n = 10;
  std::vector<std::array<double, 3>> pos;
  for (int k = 0; k < n; ++k) pos.push_back({0.5 * s.width, 0.5 * s.width, kR + 2 * kR * k});
  System sys = build_system(s, make_particles(pos, kR));
  const double tau = relaxation_time(s, kR, sys.viscosity());
  while (sys.time() < t_over_tau * tau) sys.step();
  const auto& q = sys.particles();
  const double w_b = buoyant_weight(s, kR);
  Column c;
  for (int k = 1; k <= n; ++k) {
    const double load = (n - k + 1) * w_b;
    const double k_h = k == 1 ? wall_k_hertz(s, kR) : pair_k_hertz(s, kR);
    c.lo.push_back(std::pow(load / k_h, 2.0 / 3.0));
    c.hi.push_back(std::pow(load / (b * k_h), 2.0 / 3.0));
    c.overlap.push_back(k == 1 ? kR - q.z[0] : 2 * kR - (q.z[k - 1] - q.z[k - 2]));
  }
  c.floor_force = sys.contact_summary().floor_force;
  c.weight = n * w_b;
  return c;
}

void expect_in_band_and_at_rest(const Column& c) {
  for (std::size_t k = 0; k < c.overlap.size(); ++k) {
    EXPECT_GE(c.overlap[k], c.lo[k] * (1 - 1e-6)) << "contact " << k + 1 << " below its band";
    EXPECT_LE(c.overlap[k], c.hi[k] * (1 + 1e-6)) << "contact " << k + 1 << " above its band";
    std::printf("V4 band: contact %2zu delta = %.6e m, band [%.6e, %.6e], position in band %.3f\n", k + 1, c.overlap[k],
                c.lo[k], c.hi[k], (c.overlap[k] - c.lo[k]) / (c.hi[k] - c.lo[k]));
  }
  EXPECT_NEAR(c.floor_force, c.weight, 1e-6 * c.weight) << "floor force = 10 w_b (column at rest)";
  std::printf("V4 band: floor force / 10 w_b - 1 = %.2e\n", c.floor_force / c.weight - 1);
}

// B = 0.9 column at rest inside its band. At E = 1e11 the default dead band (v_h = 1e-4 v_t) suffices. Softened
// (E = 1e8, where dt is 10x larger) it does not: one switch changes f_el by (1 - B) f_el and kicks the contact by
// (1 - B) f_el dt/m* ~ 4e-6 m/s > v_h, which triggers the next switch, and the floor force chatters by +-5 %
// indefinitely (measured: 0.36 switches per step, 200 tau). The chatter guard (band >= 5 kicks) removes it.
TEST(Static, V4ColumnInsideHysteresisBandStiffDefaults) {
  expect_in_band_and_at_rest(relaxed_column(1e11, 1e-4, 60, 0.0));
}

TEST(Static, V4ColumnInsideHysteresisBandSoftenedWithChatterGuard) {
  expect_in_band_and_at_rest(relaxed_column(1e8, 1e-4, 50, 5.0));
}

TEST(Static, V4SoftenedColumnChattersWithoutGuard) {
  const Column c = relaxed_column(1e8, 1e-4, 50, 0.0);
  EXPECT_GT(std::abs(c.floor_force / c.weight - 1), 1e-2) << "the known chatter is gone: revisit the guard's default";
}

// ---------------------------------------------------------------------------------------------------------------
// V14: force balance of a small sediment at rest (frictionless side walls, so they carry no weight).
// Static equilibrium of the particles whose centres lie above a plane z: the contacts whose branch vectors cross
// the plane carry exactly their buoyant weight W(z). The slab stress sigma_zz = V_slab^-1 sum F_z l_z (branch
// shares inside the slab) is therefore the slab mean of W(z) / W^2, which is the reference here (it differs from
// W at the slab centre by the particles whose centres lie inside the slab). Tolerances of §14: the floor force
// equals sum w_b within 0.1 %, sigma_zz within 5 % per slab.
//
// B = 1 here; V14AtBNineComesToRest below checks the same balance with hysteresis (B = 0.9).

struct Sediment {
  Scenario scenario;
  System system;
};

// 150 particles inserted at C = 0.3 in a 0.5 mm box, k_fr = 0.1, E = 1e6 Pa (above the 2.5e5 Pa of §9), settled
// until every speed is below 1e-6 v_t (checked by the caller).
Sediment settled_bed() {
  Scenario s = base_scenario(kR);
  s.material.restitution_energy = 1;
  s.material.friction = 0.1;
  s.material.adhesion = 0;
  s.material.youngs_modulus = 1e6;
  sync_material(s);
  s.width = 5e-4;
  s.species[0].count = 150;
  s.height = 150 * volume(kR) / (0.3 * s.width * s.width);
  s.seed = 3;
  System sys = build_system(s, build_particles(s));
  const double v_rest = 1e-6 * sys.reference_settling_velocity();
  while (sys.time() < 0.6) {
    const double t_next = sys.time() + 0.005;
    while (sys.time() < t_next) sys.step();
    if (sys.time() > 0.05 && sys.max_speed() < v_rest) break;
  }
  return {s, std::move(sys)};
}

TEST(Static, V14SedimentForceBalanceAndSlabStress) {
  auto [s, sys] = settled_bed();
  const auto& q = sys.particles();
  const std::size_t n = q.size();
  ASSERT_LT(sys.max_speed(), 1e-6 * sys.reference_settling_velocity())
      << "the bed did not come to rest by t = " << sys.time();
  double total_weight = 0, top = 0;
  for (std::size_t i = 0; i < n; ++i) {
    total_weight += buoyant_weight(s, q.radius[i]);
    top = std::max(top, q.z[i] + q.radius[i]);
  }
  const auto summary = sys.contact_summary();
  EXPECT_NEAR(summary.floor_force, total_weight, 1e-3 * total_weight) << "floor force = sum w_b";
  EXPECT_LT(summary.max_overlap_ratio, 0.01) << "softened E must keep overlaps below 1 % r (§9)";

  // Slabs of thickness d; those entirely below the top slab of the bed are compared.
  const double h = 2 * kR, area = s.width * s.width;
  analysis::SlabStressZz slab_stress(sys.particles(), sys.box().width, h, top);
  sys.for_each_contact([&](const ContactRecord& c) { slab_stress.add(c); });
  const auto sigma = slab_stress.result();
  const std::size_t inside = static_cast<std::size_t>(std::floor(top / h)) - 1;
  ASSERT_GE(inside, 4u) << "the bed must span several slabs";
  double worst = 0;
  for (std::size_t k = 0; k < inside; ++k) {
    const double z0 = static_cast<double>(k) * h;
    double mean_weight_above = 0, centre_weight_above = 0;  // (1/h) integral over the slab of W(z); W(z0 + h/2)
    for (std::size_t i = 0; i < n; ++i) {
      mean_weight_above += buoyant_weight(s, q.radius[i]) * std::clamp(q.z[i] - z0, 0.0, h) / h;
      if (q.z[i] > z0 + 0.5 * h) centre_weight_above += buoyant_weight(s, q.radius[i]);
    }
    const double ref = mean_weight_above / area;
    worst = std::max(worst, std::abs(sigma[k] - ref) / ref);
    EXPECT_NEAR(sigma[k], ref, 0.05 * ref) << "slab " << k << " [" << z0 << ", " << z0 + h << ") m";
    std::printf("V14 slab %zu: sigma_zz = %.6e Pa, slab mean of W(z) / area = %.6e Pa, W(centre) / area = %.6e Pa\n", k,
                sigma[k], ref, centre_weight_above / area);
  }
  std::printf(
      "V14: %zu particles at rest at t = %.3f s (%lld steps), bed top %.3e m; floor force / sum w_b - 1 = "
      "%.2e; worst slab error %.2e over %zu slabs\n",
      n, sys.time(), static_cast<long long>(sys.steps()), top, summary.floor_force / total_weight - 1, worst, inside);
}

// ---------------------------------------------------------------------------------------------------------------
// V16: settling front of an S2-like suspension (C_KD = 0.1, B = 0.9, k_fr = 0.1, random insertion) in a
// 0.5 mm x 0.5 mm x 3 mm box at E = 1e7. Without hydrodynamic interactions every suspended particle falls at
// v_t(C = 0.1) = 6.2189e-3 m/s, so the interface does too, within 0.5 % (§14), measured between t1 = 25 tau
// (transient e^-25) and t2 = 0.1 s (the front is then at 2.3 mm, the bed below 0.2 mm).
//
// The interface is the 99th percentile of z over all particles: while the top 1 % are suspended it is a
// suspended particle's height at a fixed rank from the top. The 99th percentile among the non-sediment
// (contact-free) particles, the §10 wording, is biased: that population shrinks from below as particles land,
// so its 1 % rank from the top moves up through the population, and the front appears 0.7-1.3 % slow here
// (printed below for the report).

double percentile(std::vector<double> v, double q) {  // linear interpolation between order statistics
  std::sort(v.begin(), v.end());
  const double idx = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(idx);
  if (lo + 1 >= v.size()) return v.back();
  return v[lo] + (idx - static_cast<double>(lo)) * (v[lo + 1] - v[lo]);
}

TEST(Static, V16SettlingFrontSpeed) {
  Scenario s = base_scenario(kR);
  s.material.youngs_modulus = 1e7;  // B = 0.9, k_fr = 0.1 of the seed set
  sync_material(s);
  s.width = 5e-4;
  s.height = 3e-3;
  s.fixed_concentration = 0.1;
  s.species[0].count = 0;
  s.species[0].volume_fraction = 0.1;
  s.seed = 1;
  System sys = build_system(s, build_particles(s));
  const std::size_t n = sys.particles().size();
  ASSERT_GT(n, 100u);
  const double v_ref = 6.2189e-3;  // §12
  EXPECT_NEAR(sys.reference_settling_velocity(), v_ref, 1e-4 * v_ref);
  const double tau = relaxation_time(s, kR, sys.viscosity());
  struct Front {
    double t, all, free;
  };
  auto measure = [&] {
    const auto summary = sys.contact_summary();
    const auto& q = sys.particles();
    std::vector<double> all(q.z.begin(), q.z.end()), free;
    for (std::size_t i = 0; i < n; ++i)
      if (summary.contacts[i] == 0) free.push_back(q.z[i]);
    const Front f{sys.time(), percentile(all, 0.99), percentile(free, 0.99)};
    for (std::size_t i = 0; i < n; ++i) {
      if (q.z[i] >= f.all) {
        EXPECT_EQ(summary.contacts[i], 0) << "the top 1 % must be suspended at t = " << f.t;
      }
    }
    return f;
  };
  while (sys.time() < 25 * tau) sys.step();
  const Front a = measure();
  while (sys.time() < 0.1) sys.step();
  const Front b = measure();
  const double v_front = (a.all - b.all) / (b.t - a.t), v_free = (a.free - b.free) / (b.t - a.t);
  EXPECT_NEAR(v_front, v_ref, 5e-3 * v_ref);
  std::printf(
      "V16: front speed %.6e m/s (error %.2e); 99th percentile of contact-free particles: %.6e m/s (%.2e); "
      "%zu particles, front at %.3e m at t = %.3f s\n",
      v_front, v_front / v_ref - 1, v_free, v_free / v_ref - 1, n, b.all, b.t);
}

}  // namespace
}  // namespace sedem::validation
