// Dynamic validation against analytic references (PHYSICS.md §14): V3 column arrivals, V6 conservation,
// V7 stick/slide and terminal sliding speed, V10 adhesive collision.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "core/random.hpp"
#include "core/units.hpp"
#include "integrate/system.hpp"
#include "physics/contact/effective.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"

namespace sedem::validation {
namespace {

constexpr double kPi = units::pi;
constexpr double kR = 5e-5;  // seed radius [m]

double mass(const Scenario& s, double r) { return s.material.density * volume(r); }
// Stokes terminal speed 2 r^2 (rho_p - rho_f) g / (9 mu) and relaxation time m / (6 pi mu r), from the inputs.
double stokes_speed(const Scenario& s, double r, double mu) {
  return 2 * r * r * (s.material.density - s.fluid_density) * s.g / (9 * mu);
}

Scenario scenario(double restitution, double friction, double adhesion, double youngs_modulus) {
  Scenario s = base_scenario(kR);
  s.material.restitution_energy = restitution;
  s.material.friction = friction;
  s.material.adhesion = adhesion;
  s.material.youngs_modulus = youngs_modulus;
  sync_material(s);
  return s;
}

// ---------------------------------------------------------------------------------------------------------------
// V3: S1 column. Without hydrodynamic interaction every particle falls at v_t; particle k meets the (resting)
// particle k-1 after falling (k+1) g0, so arrivals are t_k = (k+1) T + tau (the lag of v = v_t (1 - e^{-t/tau}))
// with T = g0 / v_t = 0.1223 s. Tolerance 0.5 % of T (§14).

TEST(Dynamics, V3ColumnArrivalsArePeriodic) {
  Scenario s = scenario(1.0, 0.0, 0.0, 1e7);  // S1: B = 1, k_fr = 0, K_ad = 0, C_KD = 0 (base); E softened (§14)
  const int n = 10;
  const double g0 = 1e-3, w = s.width;
  std::vector<std::array<double, 3>> pos;
  for (int k = 0; k < n; ++k) pos.push_back({0.5 * w, 0.5 * w, kR + g0 + k * (2 * kR + g0)});
  System sys = build_system(s, make_particles(pos, kR));
  const double v_t = stokes_speed(s, kR, s.viscosity), tau = relaxation_time(s, kR, s.viscosity);
  const double period = g0 / v_t;
  EXPECT_NEAR(period, 0.1223, 0.0001) << "T = g0 / v_t of §12";
  // Contact time at v_t against the floor; 40 steps per contact keep the e = 1 bounces clean.
  const double m = mass(s, kR);
  const double t_c = 2.9432 * std::pow(5 * m * v_t * v_t / (4 * wall_k_hertz(s, kR)), 0.4) / v_t;
  sys.set_fixed_dt(std::min(tau / 100, t_c / 40));
  auto gap = [&](int k) {
    const auto& q = sys.particles();
    return k == 0 ? q.z[0] - kR : q.z[k] - q.z[k - 1] - 2 * kR;
  };
  std::vector<double> arrival(n, -1);
  std::vector<double> before(n);
  int arrived = 0;
  while (arrived < n && sys.time() < (n + 1.5) * period) {
    for (int k = arrived; k < n; ++k) before[k] = gap(k);
    const double t0 = sys.time();
    sys.step();
    // Arrivals happen in order; the first touch is interpolated within the step.
    while (arrived < n && gap(arrived) < 0) {
      const double g1 = gap(arrived), g_prev = before[arrived];
      arrival[arrived] = t0 + (sys.time() - t0) * g_prev / (g_prev - g1);
      ++arrived;
    }
  }
  ASSERT_EQ(arrived, n) << "not every particle reached the column";
  double worst_period = 0, worst_time = 0;
  for (int k = 0; k < n; ++k) {
    const double expected = (k + 1) * period + tau;
    worst_time = std::max(worst_time, std::abs(arrival[k] - expected) / period);
    EXPECT_NEAR(arrival[k], expected, 5e-3 * period) << "arrival of particle " << k;
    if (k > 0) {
      const double dk = arrival[k] - arrival[k - 1];
      worst_period = std::max(worst_period, std::abs(dk - period) / period);
      EXPECT_NEAR(dk, period, 5e-3 * period) << "interval between arrivals " << k - 1 << " and " << k;
    }
  }
  std::printf("V3: T = %.6f s, last arrival %.6f s; worst |dt_k - T|/T = %.2e, worst |t_k - (k+1)T - tau|/T = %.2e\n",
              period, arrival[n - 1], worst_period, worst_time);
}

// ---------------------------------------------------------------------------------------------------------------
// V6: conservation with mu = 0, B = 1, K_ad = k_fr = 0.

// Apex gaps h_k = z - r + v_z^2 / (2 g') of a ball dropped from rest at a 1 mm gap, one per bounce, with fixed
// dt = t_c / steps_per_contact. In flight the force is constant, so velocity Verlet conserves z + v_z^2/(2g')
// exactly: the whole error comes from the contacts.
std::vector<double> bounce_apexes(int bounces, double steps_per_contact) {
  Scenario s = scenario(1.0, 0.0, 0.0, 1e7);
  s.viscosity = 0;
  const double h0 = 1e-3, w = s.width;
  System sys = build_system(s, make_particles({{{0.5 * w, 0.5 * w, kR + h0}}}, kR));
  const double g_b = s.g * (s.material.density - s.fluid_density) / s.material.density;  // buoyant g'
  const double v_impact = std::sqrt(2 * g_b * h0), m = mass(s, kR);
  const double t_c = 2.9432 * std::pow(5 * m * v_impact * v_impact / (4 * wall_k_hertz(s, kR)), 0.4) / v_impact;
  sys.set_fixed_dt(t_c / steps_per_contact);
  std::vector<double> apex;
  double vz_prev = 0;
  bool touched = false;
  while (static_cast<int>(apex.size()) < bounces && sys.time() < (bounces + 1) * 2 * std::sqrt(2 * h0 / g_b)) {
    sys.step();
    const auto& q = sys.particles();
    if (q.z[0] < kR) touched = true;
    if (touched && q.z[0] > kR && vz_prev > 0 && q.vz[0] <= 0) {
      apex.push_back(q.z[0] - kR + q.vz[0] * q.vz[0] / (2 * g_b));
      touched = false;
    }
    vz_prev = q.vz[0];
  }
  return apex;
}

TEST(Dynamics, V6DroppedBallKeepsApexHeightAndConverges) {
  const double h0 = 1e-3;
  double worst[2] = {0, 0};
  const double steps[2] = {50, 100};
  for (int run = 0; run < 2; ++run) {
    const auto apex = bounce_apexes(20, steps[run]);
    ASSERT_EQ(apex.size(), 20u);
    for (double h : apex) worst[run] = std::max(worst[run], std::abs(h - h0) / h0);
    EXPECT_LT(worst[run], 1e-3) << "apex height drift over 20 bounces at t_c/dt = " << steps[run];
  }
  // O(dt^2) would give a factor 4; require a clear fall (2x) so the check is robust to the phase of the contact.
  EXPECT_LT(worst[1], 0.5 * worst[0]) << "apex error must fall when dt is halved";
  std::printf("V6 ball: worst apex error over 20 bounces %.3e (t_c/dt = 50), %.3e (t_c/dt = 100), ratio %.2f\n",
              worst[0], worst[1], worst[0] / worst[1]);
}

// Contacts touching now, as keys i*n + j (i < j) for pairs and n*n + 5 i + wall for planes, from the positions.
std::vector<std::int64_t> touching(const System& sys) {
  std::vector<std::int64_t> out;
  const auto& q = sys.particles();
  const auto& list = sys.pairs();
  const auto n = static_cast<std::int64_t>(q.size());
  const double w = sys.box().width;
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
      const std::int64_t j = list.neighbors[k];
      if (j < i) continue;
      const double dx = q.x[i] - q.x[j], dy = q.y[i] - q.y[j], dz = q.z[i] - q.z[j], t = q.radius[i] + q.radius[j];
      if (dx * dx + dy * dy + dz * dz < t * t) out.push_back(i * n + j);
    }
    const double r = q.radius[i];
    const double dist[5] = {q.z[i], q.x[i], w - q.x[i], q.y[i], w - q.y[i]};
    for (int wall = 0; wall < 5; ++wall)
      if (dist[wall] < r) out.push_back(n * n + 5 * i + wall);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// 100 particles moving in the horizontal plane z = 3r of a 2 mm box with side walls, g = 0. The layer keeps the
// gas confined without a lid (the top is open): all normals are horizontal, so v_z stays exactly 0 and the gas
// is a 2D hard-sphere gas of 3D Hertz spheres, with pair and side-wall contacts. Energy = kinetic + elastic.
TEST(Dynamics, V6ElasticGasConservesEnergy) {
  Scenario s = scenario(1.0, 0.0, 0.0, 1e7);
  s.viscosity = 0;
  s.g = 0;
  s.width = 2e-3;
  const int n = 100;
  Rng rng(7);
  std::vector<std::array<double, 3>> pos;
  while (static_cast<int>(pos.size()) < n) {
    const std::array<double, 3> c{rng.uniform(kR, s.width - kR), rng.uniform(kR, s.width - kR), 3 * kR};
    bool fits = true;
    for (const auto& o : pos) fits = fits && std::hypot(c[0] - o[0], c[1] - o[1]) > 2.02 * kR;
    if (fits) pos.push_back(c);
  }
  Particles p = make_particles(pos, kR);
  const double sigma_v = 0.1;  // [m/s] per component
  for (int i = 0; i < n; ++i) {
    p.vx[i] = sigma_v * rng.normal();
    p.vy[i] = sigma_v * rng.normal();
  }
  System sys = build_system(s, std::move(p));
  // Contact time of a pair at a fast relative speed (4 sigma); 100 steps per contact there (at 50 the energy
  // error sampled during contacts reaches 8e-5, a random walk of the per-contact Verlet errors).
  const double v_fast = 4 * sigma_v, m_eff = 0.5 * mass(s, kR);
  const double t_c = 2.9432 * std::pow(5 * m_eff * v_fast * v_fast / (4 * pair_k_hertz(s, kR)), 0.4) / v_fast;
  sys.set_fixed_dt(t_c / 100);
  auto total = [&] {
    const auto e = sys.energy();
    return e.kinetic + e.elastic;
  };
  const double e0 = total();
  const std::int64_t target = 10000;
  std::int64_t starts = 0;
  auto now = touching(sys);
  double drift = 0;
  while (starts < target) {
    sys.step();
    auto next = touching(sys);
    for (auto key : next) starts += !std::binary_search(now.begin(), now.end(), key);
    now = std::move(next);
    if (sys.steps() % 16 == 0) drift = std::max(drift, std::abs(total() - e0) / e0);
  }
  drift = std::max(drift, std::abs(total() - e0) / e0);
  double max_vz = 0;
  for (double v : sys.particles().vz) max_vz = std::max(max_vz, std::abs(v));
  EXPECT_EQ(max_vz, 0.0) << "the layer must stay planar";
  EXPECT_LT(drift, 1e-4) << "relative energy drift over " << starts << " collisions";
  std::printf("V6 gas: %lld contact starts in %lld steps (t = %.4f s), max relative energy drift %.3e\n",
              static_cast<long long>(starts), static_cast<long long>(sys.steps()), sys.time(), drift);
}

// An isolated cluster (far from every plane, g = 0, mu = 0) with friction 0.1 and adhesion 100 N/m at the
// seed E: colliding particles stick, slide and oscillate. Newton's third law holds bitwise in the law, so the
// momentum changes only by round-off in the kicks: tolerance 1e-12 of sum m |v| (§14).
TEST(Dynamics, V6IsolatedClusterConservesMomentum) {
  Scenario s = scenario(0.9, 0.1, 100.0, 1e11);
  s.viscosity = 0;
  s.g = 0;
  s.skin = 0.02 * kR;  // small skin: several list rebuilds during the run
  // A jittered 3x3x3 lattice with surface gaps of about 2e-7 m, far from every plane.
  Rng rng(11);
  const double c = 0.5 * s.width, spacing = 2 * kR + 2e-7;
  std::vector<std::array<double, 3>> pos;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int d = -1; d <= 1; ++d)
        pos.push_back({c + a * spacing + rng.uniform(-5e-8, 5e-8), c + b * spacing + rng.uniform(-5e-8, 5e-8),
                       c + d * spacing + rng.uniform(-5e-8, 5e-8)});
  const int n = static_cast<int>(pos.size());
  Particles p = make_particles(pos, kR);
  for (int i = 0; i < n; ++i) {
    p.vx[i] = 0.02 * rng.normal() + 0.01;  // a net drift, so the total momentum is not zero
    p.vy[i] = 0.02 * rng.normal();
    p.vz[i] = 0.02 * rng.normal();
  }
  System sys = build_system(s, std::move(p));
  sys.set_fixed_dt(4e-9);
  auto momentum = [&] {
    const auto& q = sys.particles();
    std::array<double, 4> out{0, 0, 0, 0};  // P and sum m |v|
    for (int i = 0; i < n; ++i) {
      out[0] += q.mass[i] * q.vx[i];
      out[1] += q.mass[i] * q.vy[i];
      out[2] += q.mass[i] * q.vz[i];
      out[3] += q.mass[i] * std::sqrt(q.vx[i] * q.vx[i] + q.vy[i] * q.vy[i] + q.vz[i] * q.vz[i]);
    }
    return out;
  };
  const auto p0 = momentum();
  double worst = 0;
  std::int64_t max_pairs = 0;
  bool had_sliding = false;
  for (int k = 0; k < 40000; ++k) {
    sys.step();
    if (k % 100 == 0) {
      const auto pk = momentum();
      const double d = std::sqrt((pk[0] - p0[0]) * (pk[0] - p0[0]) + (pk[1] - p0[1]) * (pk[1] - p0[1]) +
                                 (pk[2] - p0[2]) * (pk[2] - p0[2]));
      worst = std::max(worst, d / p0[3]);
      const auto summary = sys.contact_summary();
      max_pairs = std::max(max_pairs, summary.pair_contacts);
      sys.for_each_contact([&](const ContactRecord& r) {
        const double ft = std::hypot(r.fx - r.normal * r.nx, r.fy - r.normal * r.ny, r.fz - r.normal * r.nz);
        if (ft > 0.999 * 0.1 * r.elastic) had_sliding = true;
      });
    }
  }
  for (int wall = 0; wall < kWallCount; ++wall)
    for (auto u : sys.wall_history(static_cast<Wall>(wall)).unloading) ASSERT_EQ(u, 0) << "a plane was touched";
  EXPECT_GE(max_pairs, n / 2) << "the cluster must be in contact for the check to mean anything";
  EXPECT_GT(sys.neighbor_builds(), 2);
  EXPECT_TRUE(had_sliding) << "some contact must reach the Coulomb cap";
  EXPECT_LT(worst, 1e-12) << "momentum change relative to sum m|v|";
  std::printf("V6 momentum: %lld pair contacts at most, %lld list builds, max |dP| / sum m|v| = %.3e\n",
              static_cast<long long>(max_pairs), static_cast<long long>(sys.neighbor_builds()), worst);
}

// ---------------------------------------------------------------------------------------------------------------
// V10: adhesive collision with g = mu = 0, B = 0.9 (§5). Loading to delta_m with (2/5) k_H delta_m^2.5 =
// KE0 + F_ad delta_m, unloading on B k_H delta^1.5 against F_ad: KE_f = B KE0 - (1 - B) F_ad delta_m; capture iff
// KE_f <= 0. Tolerance 1 % of KE0 (§14), with F_ad v0 dt < 1e-3 KE0 so the force jump at delta = 0 is negligible.

double loading_overlap(double k_h, double ke0, double f_ad) {  // root of (2/5) k delta^2.5 - F delta - KE0
  double lo = 0, hi = 1e-12;
  auto f = [&](double d) { return 0.4 * k_h * d * d * std::sqrt(d) - f_ad * d - ke0; };
  while (f(hi) < 0) hi *= 2;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// F_ad at the capture threshold: B KE0 = (1 - B) F delta_m, so (2/5) k delta_m^2.5 = KE0 / (1 - B).
double critical_adhesion_force(double k_h, double ke0, double b) {
  const double delta = std::pow(2.5 * ke0 / ((1 - b) * k_h), 0.4);
  return b * ke0 / ((1 - b) * delta);
}

struct AdhesiveCollision {
  double ke0, ke_final, ke_reference;  // [J]; ke_final only if the particle escaped
  bool escaped;
  double jump_ratio;  // F_ad v0 dt / KE0
};

// A sphere hitting the floor (wall) or a pair approaching head-on at relative speed v0, with F_ad set to
// `factor` x the critical force. The relative kinetic energy is measured after separation, where no force acts.
AdhesiveCollision adhesive_collision(bool wall, double factor) {
  const double b = 0.9, v0 = 1e-2;
  Scenario s = scenario(b, 0.0, 0.0, 1e7);
  s.g = 0;
  s.viscosity = 0;
  const double m = mass(s, kR), m_eff = wall ? m : 0.5 * m;
  const double k_h = wall ? wall_k_hertz(s, kR) : pair_k_hertz(s, kR);
  const double ke0 = 0.5 * m_eff * v0 * v0;
  const double f_ad = factor * critical_adhesion_force(k_h, ke0, b);
  const double r_ad = wall ? 2 * kR : kR;  // R_ad = 2 R*
  if (wall)
    s.bottom_adhesion = f_ad / r_ad;
  else
    s.material.adhesion = s.species[0].material.adhesion = f_ad / r_ad;
  const double gap = 1e-3 * kR, w = s.width, zc = 0.5 * s.height;
  Particles p =
      wall ? make_particles({{{0.5 * w, 0.5 * w, kR + gap}}}, kR)
           : make_particles({{{0.5 * w - kR - gap / 2, 0.5 * w, zc}}, {{0.5 * w + kR + gap / 2, 0.5 * w, zc}}}, kR);
  if (wall) {
    p.vz[0] = -v0;
  } else {
    p.vx[0] = 0.5 * v0;
    p.vx[1] = -0.5 * v0;
  }
  System sys = build_system(s, std::move(p));
  const double dt = 5e-4 * ke0 / (f_ad * v0);
  sys.set_fixed_dt(dt);
  const double delta_m = loading_overlap(k_h, ke0, f_ad);
  const double t_c = 2.9432 * std::pow(5 * m_eff * v0 * v0 / (4 * k_h), 0.4) / v0;  // Hertz time without adhesion
  auto gap_now = [&] {
    const auto& q = sys.particles();
    return wall ? q.z[0] - kR : q.x[1] - q.x[0] - 2 * kR;
  };
  bool touched = false, escaped = false;
  while (sys.time() < gap / v0 + 20 * t_c) {
    sys.step();
    const double g1 = gap_now();
    if (g1 < 0) touched = true;
    if (touched && g1 > 0) {
      escaped = true;
      break;
    }
  }
  EXPECT_TRUE(touched);
  const auto& q = sys.particles();
  const double v_rel = wall ? q.vz[0] : q.vx[1] - q.vx[0];
  return {ke0, escaped ? 0.5 * m_eff * v_rel * v_rel : 0.0, b * ke0 - (1 - b) * f_ad * delta_m, escaped,
          f_ad * v0 * dt / ke0};
}

TEST(Dynamics, V10AdhesiveReboundEnergyAndCapture) {
  for (bool wall : {true, false}) {
    const char* what = wall ? "wall" : "pair";
    for (double factor : {0.25, 0.5}) {  // below the threshold: escapes with the predicted energy
      const auto c = adhesive_collision(wall, factor);
      EXPECT_LT(c.jump_ratio, 1e-3);
      ASSERT_GT(c.ke_reference, 0);
      EXPECT_TRUE(c.escaped) << what << " at " << factor << " x F_ad,crit must escape";
      EXPECT_NEAR(c.ke_final, c.ke_reference, 1e-2 * c.ke0) << what << " at " << factor << " x F_ad,crit";
      std::printf("V10 %s F_ad = %.2f F_crit: KE_f/KE0 = %.6f, reference %.6f, error %.2e KE0\n", what, factor,
                  c.ke_final / c.ke0, c.ke_reference / c.ke0, std::abs(c.ke_final - c.ke_reference) / c.ke0);
    }
    const auto bound = adhesive_collision(wall, 2.0);  // above: KE_f < 0, captured
    EXPECT_LT(bound.jump_ratio, 1e-3);
    EXPECT_LT(bound.ke_reference, 0);
    EXPECT_FALSE(bound.escaped) << what << " at 2 x F_ad,crit must stay bound";
    std::printf("V10 %s F_ad = 2 F_crit: reference KE_f/KE0 = %.3f, %s\n", what, bound.ke_reference / bound.ke0,
                bound.escaped ? "escaped" : "captured");
  }
}

// ---------------------------------------------------------------------------------------------------------------
// V7: friction with gravity tilted by theta about y (g' = g Delta rho / rho_p along the incline x), mu = 0.

struct Incline {
  double displacement;  // |x(t_end) - x(0)| [m]
  double creep;         // |x(t_end) - x(t_end / 2)| [m]
  double acceleration;  // dv_x/dt measured late in the run [m/s^2]
};

// One sphere resting on the floor at its static overlap (load w_b cos(theta) + F_ad), run for t_end; with Stokes
// drag (mu0, C_KD = 0) or without (mu = 0).
// Stick runs keep the drag: with mu = 0 the engine has no settling speed, so v_h = switch_band * v_t = 0 is the
// literal switch, whose chatter between beta = 1 and B at rest lowers F_max = k_fr f_el every other step and makes
// the sphere creep (3e-8 m in 0.1 s at 5.5 deg).
Incline incline(double tilt_deg, double floor_adhesion, double youngs_modulus, double t_end, bool drag) {
  Scenario s = scenario(0.9, 0.1, 0.0, youngs_modulus);
  if (!drag) s.viscosity = 0;
  s.tilt = tilt_deg * kPi / 180;
  s.bottom_adhesion = floor_adhesion;
  const double f_ad = floor_adhesion * 2 * kR;
  const double load = buoyant_weight(s, kR) * std::cos(s.tilt) + f_ad;
  const double k_h = wall_k_hertz(s, kR);
  const double delta = std::pow(load / k_h, 2.0 / 3.0);
  const double x0 = 0.5 * s.width;
  System sys = build_system(s, make_particles({{{x0, 0.5 * s.width, kR - delta}}}, kR));
  // 1/20 of the tangential period 2 pi sqrt(m / k_t) (k_t = 8 G* sqrt(r delta) ~ 0.9 k_n).
  const double k_n = 1.5 * k_h * std::sqrt(delta);
  sys.set_fixed_dt(2 * kPi * std::sqrt(mass(s, kR) / k_n) / 20);
  double t1 = -1, v1 = 0, x1 = 0;
  while (sys.time() < t_end) {
    sys.step();
    if (t1 < 0 && sys.time() >= 0.5 * t_end) {
      t1 = sys.time();
      v1 = sys.particles().vx[0];
      x1 = sys.particles().x[0];
    }
  }
  const auto& q = sys.particles();
  return {std::abs(q.x[0] - x0), std::abs(q.x[0] - x1), (q.vx[0] - v1) / (sys.time() - t1)};
}

// Below the friction angle atan(0.1) = 5.711 deg the spring holds: the motion is the elastic tangential
// deflection w_b sin(theta) / k_t = 1e-11 m at E = 1e9 plus a little slip while the suddenly applied load
// overshoots the cap (the spring starts at zero), all scaling as E^-2/3: 4e-10 m at E = 1e8, so E = 1e9 is the
// softest E with a margin on 1e-9 m. After the start-up nothing moves: a creeping law (the regularised friction,
// or the literal switch's chatter) would fail the creep bound.
TEST(Dynamics, V7SticksBelowFrictionAngleAndSlidesAbove) {
  const auto stick = incline(5.5, 0.0, 1e9, 0.1, true);
  EXPECT_LT(stick.displacement, 1e-9) << "5.5 deg must stick";
  EXPECT_LT(stick.creep, 1e-12) << "5.5 deg: no creep after the start-up";
  const auto slide = incline(6.0, 0.0, 1e8, 0.02, false);
  Scenario s = base_scenario(kR);
  const double g_b = s.g * (s.material.density - s.fluid_density) / s.material.density;
  const double th = 6.0 * kPi / 180;
  const double a_ref = g_b * (std::sin(th) - 0.1 * std::cos(th));
  EXPECT_NEAR(slide.acceleration, a_ref, 5e-3 * a_ref) << "6 deg slides with a = g'(sin - k_fr cos)";
  std::printf(
      "V7: 5.5 deg displacement after 0.1 s %.3e m (creep %.1e m); 6 deg a = %.6e m/s^2 (reference %.6e, error %.2e)\n",
      stick.displacement, stick.creep, slide.acceleration, a_ref, std::abs(slide.acceleration - a_ref) / a_ref);
}

// With floor adhesion the cap is k_fr f_el = k_fr (w_b cos + F_ad): with F_ad,wall = w_b it sticks iff
// tan(theta/2) <= k_fr, i.e. theta <= 2 atan(0.1) = 11.42 deg; without adhesion both angles below would slide.
TEST(Dynamics, V7AdhesionRaisesTheFrictionAngle) {
  Scenario s = base_scenario(kR);
  const double w_b = buoyant_weight(s, kR), k_ad = w_b / (2 * kR);  // F_ad,wall = K_ad 2r = w_b
  const double threshold = 2 * std::atan(0.1) * 180 / kPi;
  const auto stick = incline(threshold - 0.5, k_ad, 1e9, 0.1, true);
  EXPECT_LT(stick.displacement, 1e-9) << threshold - 0.5 << " deg with adhesion must stick";
  EXPECT_LT(stick.creep, 1e-12) << threshold - 0.5 << " deg with adhesion: no creep after the start-up";
  const double th = (threshold + 0.5) * kPi / 180;
  const auto slide = incline(threshold + 0.5, k_ad, 1e8, 0.02, false);
  const double a_ref = (w_b * std::sin(th) - 0.1 * (w_b * std::cos(th) + w_b)) / mass(s, kR);
  EXPECT_NEAR(slide.acceleration, a_ref, 5e-3 * a_ref) << threshold + 0.5 << " deg with adhesion must slide";
  std::printf(
      "V7 adhesion: threshold %.3f deg; -0.5 deg displacement %.3e m (creep %.1e m); +0.5 deg a = %.6e (reference "
      "%.6e, "
      "error %.2e)\n",
      threshold, stick.displacement, stick.creep, slide.acceleration, a_ref,
      std::abs(slide.acceleration - a_ref) / a_ref);
}

// Side walls are frictionless (side_wall_friction = 0) although particles and floor have k_fr = 0.1: a sphere
// pressed against the x = 0 wall by gravity tilted by -45 deg, clear of the floor, falls with exactly
// a_z = -g' cos(theta) (velocity Verlet is exact for a constant force). With wall friction 0.1 it would be
// g'(cos - 0.1 sin): checked too, so the test sees a tangential wall force when there is one.
TEST(Dynamics, V7SideWallsExertNoTangentialForce) {
  for (double wall_friction : {0.0, 0.1}) {
    Scenario s = scenario(0.9, 0.1, 0.0, 1e8);
    s.viscosity = 0;
    s.tilt = -45 * kPi / 180;
    s.side_wall_friction = wall_friction;
    const double w_b = buoyant_weight(s, kR), load = w_b * std::sin(-s.tilt);
    const double delta = std::pow(load / wall_k_hertz(s, kR), 2.0 / 3.0);
    System sys = build_system(s, make_particles({{{kR - delta, 0.5 * s.width, 0.5 * s.height}}}, kR));
    sys.set_fixed_dt(1e-7);
    bool in_contact = true;
    while (sys.time() < 0.01) {
      sys.step();
      in_contact = in_contact && sys.particles().x[0] < kR;
    }
    EXPECT_TRUE(in_contact) << "the sphere must stay on the wall";
    const double g_b = w_b / mass(s, kR);
    const double a_ref = -g_b * (std::cos(s.tilt) - wall_friction * std::sin(-s.tilt));
    const double a = sys.particles().vz[0] / sys.time();
    // The start-up of the wall spring (with friction) takes a few tangential periods (~1e-5 s) out of 1e-2 s.
    const double tol = wall_friction == 0 ? 1e-9 : 5e-3;
    EXPECT_NEAR(a, a_ref, tol * std::abs(a_ref)) << "side-wall friction " << wall_friction;
    std::printf("V7 side wall friction %.1f: a_z = %.9e m/s^2, reference %.9e (error %.2e)\n", wall_friction, a, a_ref,
                std::abs(a - a_ref) / std::abs(a_ref));
  }
}

// Terminal sliding at 10 deg with Stokes drag (C_KD = 0): w_b (sin - k_fr cos) / (6 pi mu0 r) = 6.145e-4 m/s,
// within 0.5 % (§14). After 20 tau the transient has decayed to e^-20.
TEST(Dynamics, V7TerminalSlidingSpeed) {
  Scenario s = scenario(0.9, 0.1, 0.0, 1e9);
  s.tilt = 10 * kPi / 180;
  const double w_b = buoyant_weight(s, kR);
  const double delta = std::pow(w_b * std::cos(s.tilt) / wall_k_hertz(s, kR), 2.0 / 3.0);
  System sys = build_system(s, make_particles({{{0.3 * s.width, 0.5 * s.width, kR - delta}}}, kR));
  const double tau = relaxation_time(s, kR, s.viscosity);
  sys.set_fixed_dt(1e-7);
  while (sys.time() < 20 * tau) sys.step();
  const double v_ref = w_b * (std::sin(s.tilt) - 0.1 * std::cos(s.tilt)) / (6 * kPi * s.viscosity * kR);
  EXPECT_NEAR(v_ref, 6.145e-4, 1e-7) << "§12 value";
  EXPECT_NEAR(sys.particles().vx[0], v_ref, 5e-3 * v_ref);
  std::printf("V7 terminal: v = %.6e m/s, reference %.6e (error %.2e)\n", sys.particles().vx[0], v_ref,
              std::abs(sys.particles().vx[0] - v_ref) / v_ref);
}

}  // namespace
}  // namespace sedem::validation
