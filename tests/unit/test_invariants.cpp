// Invariants of the engine: Newton's third law (in the contact law, bitwise, and in the assembled forces), zero
// force when apart, results independent of the thread count, reproducible insertion for a seed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "core/random.hpp"
#include "integrate/system.hpp"
#include "parallel/team.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "validation/checks.hpp"

namespace sedem {
namespace {

constexpr double kR = 5e-5;  // seed radius [m]

void sync_material(Scenario& s) {
  for (auto& sp : s.species) sp.material = s.material;
  s.bottom_friction = s.material.friction;
  s.bottom_adhesion = s.material.adhesion;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

// Two spheres alone (g = 0, mu = 0, far from the planes) in glancing, sticking and sliding contact with
// adhesion: each row of the full list computes its own force, and they are bitwise opposite at every step
// (the law is odd in n, v and xi).
TEST(Invariants, PairForcesAreBitwiseOpposite) {
  Rng rng(1);
  int steps_in_contact = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Scenario s = validation::base_scenario(kR);
    s.material.friction = 0.1;
    s.material.adhesion = trial % 2 ? 1.0 : 0.0;
    s.material.youngs_modulus = 1e9;
    sync_material(s);
    s.g = 0;
    s.viscosity = 0;
    const double c = 0.5 * s.width, r1 = kR * rng.uniform(0.8, 1.2);
    // Centres just beyond touching, along a random direction with a positive x component; approach along x.
    double dx = rng.uniform(0.3, 1.0), dy = rng.normal(), dz = rng.normal();
    const double scale = (kR + r1 + 1e-7) / std::sqrt(dx * dx + dy * dy + dz * dz);
    dx *= scale;
    dy *= scale;
    dz *= scale;
    Particles p = validation::make_particles(
        {{{c - dx / 2, c - dy / 2, c - dz / 2}}, {{c + dx / 2, c + dy / 2, c + dz / 2}}}, kR);
    p.radius[1] = r1;
    for (int i = 0; i < 2; ++i) {
      p.vx[i] = (i ? -1 : 1) * 1e-2 + 1e-3 * rng.normal();
      p.vy[i] = 3e-3 * rng.normal();
      p.vz[i] = 3e-3 * rng.normal();
    }
    System sys = build_system(s, std::move(p));
    sys.set_fixed_dt(5e-9);
    for (int k = 0; k < 4000; ++k) {
      sys.step();
      const auto& q = sys.particles();
      ASSERT_EQ(q.fx[1], -q.fx[0]) << "trial " << trial << " step " << k;
      ASSERT_EQ(q.fy[1], -q.fy[0]);
      ASSERT_EQ(q.fz[1], -q.fz[0]);
      steps_in_contact += q.fx[0] != 0;
    }
  }
  EXPECT_GT(steps_in_contact, 10000) << "the pairs must be in contact for much of the run";
}

// A dense periodic lattice of slightly overlapping, slightly polydisperse spheres (g = 0, mu = 0, away from the
// floor, no side walls), with friction, adhesion and random velocities: after some steps the contact forces
// sum to zero to round-off, and for_each_contact reproduces every particle's force (tangential damping off, so
// the visitor's full-step velocities do not matter).
TEST(Invariants, ContactForcesSumToZeroAndVisitorReproducesThem) {
  Scenario s = validation::base_scenario(kR);
  s.material.friction = 0.1;
  s.material.adhesion = 100;
  sync_material(s);
  s.g = 0;
  s.viscosity = 0;
  s.tangential_damping = 0;
  s.lateral = "periodic";
  const int m = 8, layers = 6;
  s.width = m * 2 * kR;
  Rng rng(2);
  Particles p;
  p.resize(static_cast<std::size_t>(m * m * layers));
  std::size_t i = 0;
  for (int c = 0; c < layers; ++c)
    for (int b = 0; b < m; ++b)
      for (int a = 0; a < m; ++a, ++i) {
        p.x[i] = kR + 2 * kR * a + rng.uniform(-1e-8, 1e-8);
        p.y[i] = kR + 2 * kR * b + rng.uniform(-1e-8, 1e-8);
        p.z[i] = 3 * kR + 2 * kR * c + rng.uniform(-1e-8, 1e-8);
        p.radius[i] = kR * (1 + rng.uniform(0, 4e-4));
        p.vx[i] = 1e-2 * rng.normal();
        p.vy[i] = 1e-2 * rng.normal();
        p.vz[i] = 1e-2 * rng.normal();
        p.id[i] = static_cast<std::int64_t>(i);
      }
  System sys = build_system(s, std::move(p));
  sys.set_fixed_dt(2e-9);
  for (int k = 0; k < 200; ++k) sys.step();
  const auto& q = sys.particles();
  const std::size_t n = q.size();
  double sum[3] = {0, 0, 0}, largest = 0;
  for (std::size_t k = 0; k < n; ++k) {
    sum[0] += q.fx[k];
    sum[1] += q.fy[k];
    sum[2] += q.fz[k];
    largest = std::max(largest, std::sqrt(q.fx[k] * q.fx[k] + q.fy[k] * q.fy[k] + q.fz[k] * q.fz[k]));
  }
  EXPECT_GT(largest, 1e-4) << "contacts must carry force";
  for (double c : sum) EXPECT_LT(std::abs(c), 1e-12 * largest) << "sum of all contact forces";

  std::vector<double> fx(n, 0.0), fy(n, 0.0), fz(n, 0.0);
  std::size_t pairs = 0, walls = 0, sliding = 0;
  sys.for_each_contact([&](const ContactRecord& r) {
    fx[r.i] += r.fx;
    fy[r.i] += r.fy;
    fz[r.i] += r.fz;
    if (r.j >= 0) {
      ++pairs;
      fx[r.j] -= r.fx;
      fy[r.j] -= r.fy;
      fz[r.j] -= r.fz;
    } else {
      ++walls;
    }
    const double ft = std::hypot(r.fx - r.normal * r.nx, r.fy - r.normal * r.ny, r.fz - r.normal * r.nz);
    sliding += ft > 0.999 * 0.1 * r.elastic;
  });
  EXPECT_EQ(walls, 0u);
  EXPECT_GT(pairs, 2 * n) << "a dense lattice";
  EXPECT_GT(sliding, 0u);
  double worst = 0;
  for (std::size_t k = 0; k < n; ++k)
    worst = std::max({worst, std::abs(fx[k] - q.fx[k]), std::abs(fy[k] - q.fy[k]), std::abs(fz[k] - q.fz[k])});
  EXPECT_LT(worst, 1e-12 * largest) << "for_each_contact must give the forces of the step";
}

// Particles close enough to be in each other's list but apart feel no contact force at all, and a contact that
// has opened keeps no history.
TEST(Invariants, ZeroForceAndNoHistoryWhenApart) {
  Scenario s = validation::base_scenario(kR);
  s.material.friction = 0.1;
  sync_material(s);
  s.g = 0;
  s.viscosity = 0;
  const double w = s.width, z = 0.5 * s.height;
  // A glancing collision along x with a lateral offset: they touch, separate and end up apart within the skin.
  const double dx = std::sqrt(3.0) * kR + 1e-7;  // offset r in z: contact after 1e-7 m of approach
  Particles p = validation::make_particles({{{0.5 * w - dx, 0.5 * w, z}}, {{0.5 * w, 0.5 * w, z + kR}}}, kR);
  p.vx[0] = 1e-2;
  System sys = build_system(s, std::move(p));
  sys.set_fixed_dt(1e-9);
  bool touched = false;
  for (int k = 0; k < 40000; ++k) {
    sys.step();
    const auto& q = sys.particles();
    const double d = std::hypot(q.x[1] - q.x[0], q.y[1] - q.y[0], q.z[1] - q.z[0]);
    if (d < 2 * kR) {
      touched = true;
      continue;
    }
    ASSERT_EQ(sys.pairs().entries(), 2u) << "the pair must stay within the skin for the check";
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(q.fx[i], 0.0);
      ASSERT_EQ(q.fy[i], 0.0);
      ASSERT_EQ(q.fz[i], 0.0);
    }
    if (touched) {
      ASSERT_EQ(sys.pair_history().size(), 1u);  // one pair
      ASSERT_EQ(sys.pair_history().xi_x[0], 0.0);
      ASSERT_EQ(sys.pair_history().xi_y[0], 0.0);
      ASSERT_EQ(sys.pair_history().xi_z[0], 0.0);
      ASSERT_EQ(sys.pair_history().unloading[0], 0);
    }
  }
  EXPECT_TRUE(touched);
  EXPECT_GT(std::hypot(sys.particles().vy[1], sys.particles().vz[1]), 0) << "the collision must have happened";
}

// A random settling system of 2000 particles (above the serial threshold of parallel::for_each) with friction,
// adhesion, random velocities, adaptive dt and list rebuilds: 1 and 2 threads give the same bits.
TEST(Invariants, OneAndTwoThreadsGiveIdenticalBits) {
  Scenario s = validation::base_scenario(kR);
  s.material.youngs_modulus = 1e7;
  s.material.adhesion = 0.05;
  sync_material(s);
  s.species[0].count = 2000;
  s.height = 2000 * (4.0 / 3.0) * 3.14159265358979 * kR * kR * kR / (0.3 * s.width * s.width);
  s.skin = 0.05 * kR;  // rebuilds within the run
  s.seed = 5;
  const Particles start = [&] {
    Particles p = build_particles(s);
    Rng rng(6);
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.vx[i] = 0.05 * rng.normal();
      p.vy[i] = 0.05 * rng.normal();
      p.vz[i] = 0.05 * rng.normal();
    }
    return p;
  }();
  const int saved = parallel::threads();
  const std::size_t saved_below = parallel::serial_below();
  parallel::set_serial_below(256);  // 2000 particles: parallel loops on 2 threads
  std::vector<Particles> results;
  std::vector<double> times;
  for (int threads : {1, 2}) {
    parallel::set_threads(threads);
    System sys = build_system(s, start);
    for (int k = 0; k < 400; ++k) sys.step();
    EXPECT_GT(sys.contact_summary().pair_contacts, 50) << "contacts must form";
    EXPECT_GT(sys.neighbor_builds(), 2);
    int team = 0;
    team = parallel::Team::instance().threads();
    EXPECT_EQ(team, threads);
    results.push_back(sys.particles());
    times.push_back(sys.time());
  }
  parallel::set_threads(saved);
  parallel::set_serial_below(saved_below);
  EXPECT_EQ(times[0], times[1]);
  const Particles& a = results[0];
  const Particles& b = results[1];
  EXPECT_TRUE(same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z));
  EXPECT_TRUE(same_bits(a.vx, b.vx) && same_bits(a.vy, b.vy) && same_bits(a.vz, b.vz));
  EXPECT_TRUE(same_bits(a.fx, b.fx) && same_bits(a.fy, b.fy) && same_bits(a.fz, b.fz));
}

// build_particles is a function of the scenario: the same seed gives the same bits (positions, radii from a
// log-normal, species order), another seed a different placement.
TEST(Invariants, SameSeedGivesSameParticles) {
  Scenario s = validation::base_scenario(kR);
  s.species[0].distribution.kind = "lognormal";
  s.species[0].count = 300;
  Species fine = s.species[0];
  fine.name = "fine";
  fine.distribution.kind = "mono";
  fine.distribution.radius = 2.5e-5;
  fine.count = 200;
  s.species.push_back(fine);
  s.height = 3e-3;
  s.seed = 42;
  const Particles a = build_particles(s), b = build_particles(s);
  ASSERT_EQ(a.size(), 500u);
  EXPECT_TRUE(same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z));
  EXPECT_TRUE(same_bits(a.radius, b.radius) && same_bits(a.species, b.species) && same_bits(a.id, b.id));
  s.seed = 43;
  const Particles c = build_particles(s);
  EXPECT_FALSE(same_bits(a.x, c.x));
  EXPECT_FALSE(same_bits(a.radius, c.radius));
}

}  // namespace
}  // namespace sedem
