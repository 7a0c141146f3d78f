// Invariants of rotating runs (contact.rotation): angular and linear momentum of an isolated frictional gas to
// round-off, kinetic energy through an elastic oblique collision that sticks, and bitwise results for 1 and 2 threads.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "core/random.hpp"
#include "integrate/system.hpp"
#include "parallel/for_each.hpp"
#include "parallel/team.hpp"
#include "physics/contact/effective.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "validation/checks.hpp"

namespace sedem {
namespace {

constexpr double kR = 5e-5;  // [m]

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

// Frictional, adhesive, rolling and twisting contacts; no gravity, no fluid.
Scenario gas_scenario() {
  Scenario s = validation::base_scenario(kR);
  s.g = 0;
  s.viscosity = 0;
  s.rotation = true;
  s.material.youngs_modulus = 1e8;
  s.material.friction = 0.3;
  s.material.adhesion = 0.5;
  s.material.rolling_friction = 0.1;
  s.material.twisting_friction = 0.05;
  validation::sync_material(s);
  return s;
}

struct Momenta {
  double p[3], l[3];  // linear [kg m/s] and angular momentum about the box centre [kg m^2/s]
  double scale;       // sum of the magnitudes of the angular terms
};
Momenta momenta(const Particles& q, double centre) {
  Momenta m{{0, 0, 0}, {0, 0, 0}, 0};
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double x = q.x[i] - centre, y = q.y[i] - centre, z = q.z[i] - centre, mass = q.mass[i];
    const double inertia = physics::sphere_inertia(mass, q.radius[i]);
    const double lx = mass * (y * q.vz[i] - z * q.vy[i]), ly = mass * (z * q.vx[i] - x * q.vz[i]),
                 lz = mass * (x * q.vy[i] - y * q.vx[i]);
    m.p[0] += mass * q.vx[i];
    m.p[1] += mass * q.vy[i];
    m.p[2] += mass * q.vz[i];
    m.l[0] += lx + inertia * q.wx[i];
    m.l[1] += ly + inertia * q.wy[i];
    m.l[2] += lz + inertia * q.wz[i];
    m.scale += std::abs(lx) + std::abs(ly) + std::abs(lz) +
               inertia * (std::abs(q.wx[i]) + std::abs(q.wy[i]) + std::abs(q.wz[i]));
  }
  return m;
}

TEST(RotationInvariants, FrictionalGasConservesAngularMomentumToRoundOff) {
  // 40 spheres of unequal radii (0.7 - 1.3 r) in a cluster at the box centre, random velocities and spins, colliding
  // with sliding, sticking, adhesion, rolling and twisting resistance; never near a plane. The pair torques are
  // -a_i n x F_t and -a_j n x F_t with a_i + a_j = |x_i - x_j|, plus a couple +-M: the total is conserved exactly up
  // to rounding (1e-12 of the sum of the magnitudes; a wrong sign or arm gives O(1)).
  Scenario s = gas_scenario();
  s.width = 4e-3;  // the planes far from the cluster
  const double c = 0.5 * s.width;
  Rng rng(3);
  std::vector<std::array<double, 3>> at;
  while (at.size() < 40) {
    const std::array<double, 3> x{c + 8 * kR * rng.uniform(-1, 1), c + 8 * kR * rng.uniform(-1, 1),
                                  c + 8 * kR * rng.uniform(-1, 1)};
    bool free = true;
    for (const auto& y : at)
      free = free && std::hypot(x[0] - y[0], x[1] - y[1], x[2] - y[2]) > 2.7 * kR;
    if (free) at.push_back(x);
  }
  Particles p = validation::make_particles(at, kR);
  p.set_rotation(true);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.radius[i] = kR * rng.uniform(0.7, 1.3);
    p.vx[i] = 0.3 * rng.normal();
    p.vy[i] = 0.3 * rng.normal();
    p.vz[i] = 0.3 * rng.normal();
    p.wx[i] = 2000 * rng.normal();
    p.wy[i] = 2000 * rng.normal();
    p.wz[i] = 2000 * rng.normal();
  }
  // Towards the centre, so that they collide.
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] -= 200 * (p.x[i] - c);
    p.vy[i] -= 200 * (p.y[i] - c);
    p.vz[i] -= 200 * (p.z[i] - c);
  }
  System sys = build_system(s, std::move(p));
  sys.set_fixed_dt(1e-8);
  const Momenta m0 = momenta(sys.particles(), c);
  std::int64_t contact_steps = 0;
  for (int k = 0; k < 30000; ++k) {
    sys.step();
    if (k % 100 == 0) contact_steps += sys.contact_summary().pair_contacts;
  }
  EXPECT_GE(contact_steps, 10) << "the gas must collide (contacts sampled every 100 steps)";
  EXPECT_EQ(sys.contact_summary().wall_contacts, 0) << "no plane may touch";
  const Momenta m1 = momenta(sys.particles(), c);
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(std::abs(m1.l[a] - m0.l[a]), 1e-12 * m0.scale) << "L component " << a;
    EXPECT_LE(std::abs(m1.p[a] - m0.p[a]), 1e-12 * m0.scale / (8 * kR)) << "p component " << a;
  }
}

// Steps until the two spheres have met and parted again (at most 200000 steps); returns the number of samples (every
// 50 steps) in contact.
int collide(System& sys) {
  int in_contact = 0;
  for (int k = 0; k < 200000 && (in_contact == 0 || sys.contact_summary().pair_contacts > 0); ++k) {
    sys.step();
    if (k % 50 == 0 && sys.contact_summary().pair_contacts > 0) ++in_contact;
  }
  return in_contact;
}

// Kinetic energy (translation and spin) after an elastic (B = 1), undamped (zeta_t = 0) oblique collision of two
// spheres whose friction never slides, measured against before.
double oblique_energy_ratio(double rolling_friction, double offset, bool rotation = true) {
  Scenario s = gas_scenario();
  s.rotation = rotation;
  s.material.restitution_energy = 1;
  s.material.adhesion = 0;
  s.material.friction = 10;  // the cap is never reached
  s.material.rolling_friction = rolling_friction;
  s.material.twisting_friction = 0;
  s.tangential_damping = 0;
  s.rolling_damping = 0;
  validation::sync_material(s);
  const double c = 0.5 * s.width;
  Particles p = validation::make_particles({{{c - 1.2 * kR, c - offset * kR, c}}, {{c + 1.2 * kR, c, c}}}, kR);
  p.vx[0] = 0.05;
  p.vx[1] = -0.05;
  System sys = build_system(s, std::move(p));
  sys.set_fixed_dt(2e-9);
  const double e0 = sys.energy().kinetic;
  EXPECT_GT(collide(sys), 10);
  const Particles& q = sys.particles();
  if (rotation) {
    EXPECT_GT(std::abs(q.wz[0]), 1.0) << "the collision must spin the spheres";
  }
  return sys.energy().kinetic / e0;
}

TEST(RotationInvariants, ElasticStickingCollisionKeepsItsEnergy) {
  // The Cundall-Strack spring with k_t = 8 G* sqrt(R* delta) is not exactly conservative: its stiffness changes under
  // a fixed xi while the overlap changes (PHYSICS §6), and the translation-only model gains 0.6 % (offset r/2) and
  // 2.3 % (offset r) in these collisions. With the spins the tangential spring relaxes through them and the gain
  // falls to 0.10 % and 0.40 % (measured); 0.5 % bounds it and the rotating collision must do better than the
  // translation-only one. A wrong torque arm or I gives errors of tens of percent. Frictionless, rotation changes
  // nothing (1e-9).
  for (double offset : {0.5, 1.0}) {
    const double without = oblique_energy_ratio(0.0, offset, false);
    for (double mu_r : {0.0, 0.1}) {
      const double ratio = oblique_energy_ratio(mu_r, offset);
      EXPECT_NEAR(ratio, 1.0, 5e-3) << "offset " << offset << " mu_r " << mu_r;
      EXPECT_LT(std::abs(ratio - 1), std::abs(without - 1)) << "offset " << offset << " mu_r " << mu_r;
    }
  }
}

TEST(RotationInvariants, FrictionlessCollisionIsElasticAndLeavesTheSpins) {
  Scenario s = gas_scenario();
  s.material.restitution_energy = 1;
  s.material.adhesion = 0;
  s.material.friction = 0;
  s.material.rolling_friction = 0;
  s.material.twisting_friction = 0;
  validation::sync_material(s);
  const double c = 0.5 * s.width;
  Particles p = validation::make_particles({{{c - 1.2 * kR, c - 0.5 * kR, c}}, {{c + 1.2 * kR, c, c}}}, kR);
  p.set_rotation(true);
  p.vx[0] = 0.05;
  p.vx[1] = -0.05;
  p.wz[0] = 300;
  System sys = build_system(s, std::move(p));
  sys.set_fixed_dt(2e-9);
  const double e0 = sys.energy().kinetic;
  EXPECT_GT(collide(sys), 10);
  EXPECT_EQ(sys.particles().wz[0], 300.0);  // no tangential force, no rolling resistance: no torque
  EXPECT_NEAR(sys.energy().kinetic / e0, 1.0, 1e-9);
}

TEST(RotationInvariants, OneAndTwoThreadsGiveTheSameBits) {
  // 2000 frictional, adhesive, rolling spheres with random velocities and spins in a periodic box, with the serial
  // threshold lowered so that two threads split every loop: positions, velocities, spins, forces and torques agree
  // bit for bit.
  Scenario s = gas_scenario();
  s.g = 9.81;
  s.viscosity = 1e-3;
  s.lateral = "periodic";
  s.species[0].count = 2000;
  s.height = 2000 * (4.0 / 3.0) * 3.14159265358979 * kR * kR * kR / (0.3 * s.width * s.width);
  s.skin = 0.05 * kR;
  s.seed = 5;
  validation::sync_material(s);
  const Particles start = [&] {
    Particles p = build_particles(s);
    p.set_rotation(true);
    Rng rng(6);
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.vx[i] = 0.05 * rng.normal();
      p.vy[i] = 0.05 * rng.normal();
      p.vz[i] = 0.05 * rng.normal();
      p.wx[i] = 1000 * rng.normal();
      p.wy[i] = 1000 * rng.normal();
      p.wz[i] = 1000 * rng.normal();
    }
    return p;
  }();
  const int saved = parallel::threads();
  const std::size_t saved_below = parallel::serial_below();
  parallel::set_serial_below(256);
  std::vector<Particles> results;
  for (int threads : {1, 2}) {
    parallel::set_threads(threads);
    System sys = build_system(s, start);
    for (int k = 0; k < 300; ++k) sys.step();
    EXPECT_GT(sys.contact_summary().pair_contacts, 50) << "contacts must form";
    EXPECT_GT(sys.neighbor_builds(), 2);
    results.push_back(sys.particles());
  }
  parallel::set_threads(saved);
  parallel::set_serial_below(saved_below);
  const Particles& a = results[0];
  const Particles& b = results[1];
  EXPECT_TRUE(same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z));
  EXPECT_TRUE(same_bits(a.vx, b.vx) && same_bits(a.vy, b.vy) && same_bits(a.vz, b.vz));
  EXPECT_TRUE(same_bits(a.wx, b.wx) && same_bits(a.wy, b.wy) && same_bits(a.wz, b.wz));
  EXPECT_TRUE(same_bits(a.tqx, b.tqx) && same_bits(a.tqy, b.tqy) && same_bits(a.tqz, b.tqz));
  EXPECT_EQ(a.wx.size(), 2000u);
}

}  // namespace
}  // namespace sedem
