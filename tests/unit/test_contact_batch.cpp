// The vectorized contact law (physics/contact/contact_batch.hpp) against the scalar law, bit for bit: on random
// contacts of every regime (loading and unloading switches, springs rotated, capped and not, no friction, adhesion,
// the regularized option, each friction cap), on every SIMD target this build carries, and through whole steps of a
// packed system.
#include <gtest/gtest.h>

#include <hwy/targets.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "core/random.hpp"
#include "integrate/system.hpp"
#include "physics/contact/contact_batch.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"

namespace sedem {
namespace {

using physics::ContactBatch;

// A batch of `count` random touching contacts; params per lane unless `uniform`.
void fill_random(ContactBatch& b, std::size_t count, Rng& rng, const physics::PairParams* uniform) {
  b.uniform = uniform;
  for (std::size_t l = 0; l < count; ++l) {
    const double dist = 1e-4 * rng.uniform(0.9, 0.99999);
    double x = rng.normal(), y = rng.normal(), z = rng.normal();
    const double s = dist / std::sqrt(x * x + y * y + z * z);
    b.dx[l] = x * s;
    b.dy[l] = y * s;
    b.dz[l] = z * s;
    b.d2[l] = b.dx[l] * b.dx[l] + b.dy[l] * b.dy[l] + b.dz[l] * b.dz[l];
    b.reach[l] = rng.uniform(0, 1) < 0.2 ? 0.9e-4 * rng.uniform(0.5, 1.0) : 1e-4;  // a fifth of the pairs apart
    const double speed = std::pow(10.0, rng.uniform(-7, -1));  // around and far beyond the dead bands
    b.vx[l] = speed * rng.normal();
    b.vy[l] = speed * rng.normal();
    b.vz[l] = speed * rng.normal();
    const int kind = static_cast<int>(rng.uniform(0, 4));  // no spring, small, large (capped), tiny
    const double xi = kind == 0 ? 0.0 : kind == 1 ? 1e-9 : kind == 2 ? 1e-5 : 1e-170;
    b.xi_x[l] = xi * rng.normal();
    b.xi_y[l] = xi * rng.normal();
    b.xi_z[l] = xi * rng.normal();
    b.unloading[l] = rng.uniform(0, 1) < 0.5 ? 1.0 : 0.0;
    const double k_h = std::pow(10.0, rng.uniform(6, 9));
    b.set_params(l, {k_h, 1.5 * k_h, rng.uniform(0, 1) < 0.5 ? 0.0 : std::sqrt(k_h) * 1e-4, rng.uniform(0.5, 1.0),
                     rng.uniform(0, 1) < 0.2 ? 0.0 : rng.uniform(0.05, 0.6),
                     rng.uniform(0, 1) < 0.5 ? 0.0 : std::pow(10.0, rng.uniform(-8, -1)), rng.uniform(0, 1e10)});
  }
}

// Every output and history array of lanes [0, count), bitwise.
void expect_same(const ContactBatch& a, const ContactBatch& b, std::size_t count, const char* target) {
  auto same = [&](const double* x, const double* y, const char* what) {
    for (std::size_t l = 0; l < count; ++l)
      ASSERT_EQ(std::memcmp(&x[l], &y[l], sizeof(double)), 0)
          << target << ": " << what << " of lane " << l << ": " << x[l] << " vs " << y[l];
  };
  same(a.nx, b.nx, "nx");
  same(a.ny, b.ny, "ny");
  same(a.nz, b.nz, "nz");
  same(a.delta, b.delta, "delta");
  same(a.fx, b.fx, "fx");
  same(a.fy, b.fy, "fy");
  same(a.fz, b.fz, "fz");
  same(a.elastic, b.elastic, "elastic");
  same(a.stiffness, b.stiffness, "stiffness");
  same(a.xi_x, b.xi_x, "xi_x");
  same(a.xi_y, b.xi_y, "xi_y");
  same(a.xi_z, b.xi_z, "xi_z");
  same(a.unloading, b.unloading, "unloading");
}

TEST(ContactBatch, VectorLawIsBitwiseTheScalarLawOnEveryTarget) {
  const physics::PairParams shared{3e8, 4e8, 0.05, 0.9, 0.3, 1e-6, 1e9};
  const std::vector<std::int64_t> targets = hwy::SupportedAndGeneratedTargets();
  ASSERT_FALSE(targets.empty());
  int switched = 0, capped = 0, rotated = 0, apart = 0, net_zero = 0;
  int caps[3] = {0, 0, 0};
  for (std::int64_t target : targets) {
    hwy::SetSupportedTargetsForTest(target);
    Rng rng(7);
    for (int trial = 0; trial < 300; ++trial) {
      physics::LawSettings law;
      law.switch_velocity = trial % 3 == 0 ? 0.0 : 1e-4;
      law.regularized_friction = trial % 7 == 3;
      law.friction_cap = static_cast<physics::FrictionCap>((trial / 3) % 3);  // elastic, net, thornton
      const double dt = trial % 5 == 0 ? 0.0 : 1e-8;
      const std::size_t count = 1 + static_cast<std::size_t>(rng.uniform(0, ContactBatch::kLanes - 1));
      static ContactBatch vec, ref;
      fill_random(vec, count, rng, trial % 4 == 1 ? &shared : nullptr);
      std::memcpy(static_cast<void*>(&ref), &vec, sizeof(ContactBatch));
      const ContactBatch before = ref;
      physics::pair_forces(vec, count, law, dt);
      physics::pair_forces_scalar(ref, count, law, dt);
      expect_same(vec, ref, count, hwy::TargetName(target));
      if (HasFatalFailure()) break;
      // The same contacts with their geometry given (as planes are), the touching ones only.
      static ContactBatch given_vec, given_ref;
      std::size_t touching = 0;
      for (std::size_t l = 0; l < count; ++l) {
        if (!(before.d2[l] < before.reach[l] * before.reach[l])) continue;
        given_ref.nx[touching] = ref.nx[l];
        given_ref.ny[touching] = ref.ny[l];
        given_ref.nz[touching] = ref.nz[l];
        given_ref.delta[touching] = ref.delta[l];
        given_ref.vx[touching] = before.vx[l];
        given_ref.vy[touching] = before.vy[l];
        given_ref.vz[touching] = before.vz[l];
        given_ref.xi_x[touching] = before.xi_x[l];
        given_ref.xi_y[touching] = before.xi_y[l];
        given_ref.xi_z[touching] = before.xi_z[l];
        given_ref.unloading[touching] = before.unloading[l];
        given_ref.set_params(touching, before.params(l));
        ++touching;
      }
      given_ref.uniform = nullptr;
      std::memcpy(static_cast<void*>(&given_vec), &given_ref, sizeof(ContactBatch));
      physics::contact_forces(given_vec, touching, law, dt);
      physics::contact_forces_scalar(given_ref, touching, law, dt);
      expect_same(given_vec, given_ref, touching, hwy::TargetName(target));
      if (HasFatalFailure()) break;
      for (std::size_t l = 0; l < count; ++l) {  // the regimes the trials went through
        apart += !(before.d2[l] < before.reach[l] * before.reach[l]);
        switched += before.unloading[l] != ref.unloading[l];
        const double xi0 = std::sqrt(before.xi_x[l] * before.xi_x[l] + before.xi_y[l] * before.xi_y[l] +
                                     before.xi_z[l] * before.xi_z[l]);
        const double fn = ref.fx[l] * ref.nx[l] + ref.fy[l] * ref.ny[l] + ref.fz[l] * ref.nz[l];
        const double ft =
            std::hypot(ref.fx[l] - fn * ref.nx[l], ref.fy[l] - fn * ref.ny[l], ref.fz[l] - fn * ref.nz[l]);
        const double f_el = ref.elastic[l], f_ad = ref.params(l).adhesion_force;
        const double f_cap = law.friction_cap == physics::FrictionCap::kElastic ? f_el
                             : law.friction_cap == physics::FrictionCap::kNet   ? std::max(f_el - f_ad, 0.0)
                                                                                : f_el + f_ad;
        const double f_max = ref.params(l).friction * f_cap;
        const bool is_capped = !law.regularized_friction && f_max > 0 && ft > (1 - 1e-9) * f_max;
        capped += is_capped;
        caps[static_cast<int>(law.friction_cap)] += is_capped && f_ad > 0;
        net_zero += law.friction_cap == physics::FrictionCap::kNet && ref.params(l).friction > 0 && f_el < f_ad;
        rotated += xi0 > 0 && xi0 < 1e-6;
      }
    }
  }
  hwy::SetSupportedTargetsForTest(0);
  EXPECT_GT(apart, 100);
  EXPECT_GT(switched, 100);
  EXPECT_GT(capped, 100);
  EXPECT_GT(rotated, 100);
  for (int cap = 0; cap < 3; ++cap) EXPECT_GT(caps[cap], 30) << "adhesive lanes at the cap, friction_cap " << cap;
  EXPECT_GT(net_zero, 100);  // the net cap at zero: adhesion above f_el
}

// A packed lattice of two sizes in random motion: every particle in contact with its neighbours and the floor. The
// system stepped with the vectorized pair law and with the scalar one ends in the same state, bit for bit.
TEST(ContactBatch, StepsWithTheVectorLawEqualTheScalarLaw) {
  auto run = [](bool simd) {
    Scenario s = validation::base_scenario(5e-5);
    s.material.friction = 0.3;
    s.material.adhesion = 0.5;
    s.material.youngs_modulus = 1e8;
    for (auto& sp : s.species) sp.material = s.material;
    s.bottom_friction = s.material.friction;
    Rng rng(3);
    std::vector<std::array<double, 3>> at;
    const double a = 0.99e-4;  // lattice spacing just below a diameter: every neighbour overlaps
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
        for (int k = 0; k < 6; ++k) at.push_back({2e-4 + i * a, 2e-4 + j * a, 0.49e-4 + k * a});
    Particles p = validation::make_particles(at, 5e-5);
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.radius[i] *= i % 3 == 0 ? 0.999 : 1.0;  // two sizes: parameters per contact
      p.vx[i] = 1e-3 * rng.normal();
      p.vy[i] = 1e-3 * rng.normal();
      p.vz[i] = 1e-3 * rng.normal();
    }
    System sys = build_system(s, std::move(p));
    sys.set_simd_law(simd);
    sys.set_fixed_dt(2e-8);
    for (int k = 0; k < 300; ++k) sys.step();
    return sys.state();
  };
  const State vec = run(true), ref = run(false);
  auto same = [](const std::vector<double>& x, const std::vector<double>& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
  };
  EXPECT_TRUE(same(vec.particles.x, ref.particles.x));
  EXPECT_TRUE(same(vec.particles.vz, ref.particles.vz));
  EXPECT_TRUE(same(vec.particles.fx, ref.particles.fx));
  EXPECT_TRUE(same(vec.history.xi_x, ref.history.xi_x));
  EXPECT_EQ(vec.history.unloading, ref.history.unloading);
  std::size_t touching = 0;
  for (double v : vec.history.xi_x) touching += v != 0;
  EXPECT_GT(touching, 500u);  // the pairs did touch and slide (540 of them)
}

}  // namespace
}  // namespace sedem
