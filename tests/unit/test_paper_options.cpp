// The research options of issue 14 (PHYSICS §15 E17): the friction cap on the elastic, the net or the
// adhesion-shifted load.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/random.hpp"
#include "integrate/system.hpp"
#include "physics/contact/contact_law.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"

namespace sedem {
namespace {

using physics::ContactForce;
using physics::FrictionCap;
using physics::LawSettings;
using physics::PairParams;

struct Outcome {
  ContactForce force;
  double xi[3];
  std::uint8_t unloading;
};

Outcome evaluate(const physics::ContactGeometry& g, const physics::RelativeVelocity& v, double dt, const PairParams& p,
                 const LawSettings& s, const double (&xi0)[3], std::uint8_t unloading) {
  Outcome o{{}, {xi0[0], xi0[1], xi0[2]}, unloading};
  o.force = physics::contact_force(g, v, dt, p, s, {o.xi[0], o.xi[1], o.xi[2], o.unloading});
  return o;
}

bool bitwise_equal(const Outcome& a, const Outcome& b) {
  const double x[] = {a.force.fx,        a.force.fy, a.force.fz, a.force.elastic,
                      a.force.stiffness, a.xi[0],    a.xi[1],    a.xi[2]};
  const double y[] = {b.force.fx,        b.force.fy, b.force.fz, b.force.elastic,
                      b.force.stiffness, b.xi[0],    b.xi[1],    b.xi[2]};
  return std::memcmp(x, y, sizeof x) == 0 && a.unloading == b.unloading;
}

// Without adhesion max(f_el - 0, 0) = f_el and f_el + 0 = f_el exactly: both options are today's law bit for bit,
// on random contacts that stick, slide, switch and use the regularized law.
TEST(FrictionCap, NetAndThorntonAreTheElasticCapWithoutAdhesion) {
  Rng rng(11);
  int sliding = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const double delta = std::pow(10.0, rng.uniform(-10, -6));
    double nx = rng.normal(), ny = rng.normal(), nz = rng.normal();
    const double norm = std::sqrt(nx * nx + ny * ny + nz * nz);
    nx /= norm, ny /= norm, nz /= norm;
    const double speed = std::pow(10.0, rng.uniform(-7, -1));
    const physics::RelativeVelocity v{speed * rng.normal(), speed * rng.normal(), speed * rng.normal()};
    const double xi_scale = std::pow(10.0, rng.uniform(-12, -5));
    const double xi0[3] = {xi_scale * rng.normal(), xi_scale * rng.normal(), xi_scale * rng.normal()};
    const double k_h = std::pow(10.0, rng.uniform(6, 9));
    const PairParams p{k_h, 1.5 * k_h,           1e-4 * std::sqrt(k_h), rng.uniform(0.5, 1.0), rng.uniform(0.05, 0.6),
                       0.0, rng.uniform(0, 1e10)};
    LawSettings elastic;
    elastic.switch_velocity = 1e-5;
    elastic.regularized_friction = trial % 5 == 0;
    const std::uint8_t state = trial % 2;
    const Outcome ref = evaluate({nx, ny, nz, delta}, v, 1e-8, p, elastic, xi0, state);
    for (FrictionCap cap : {FrictionCap::kNet, FrictionCap::kThornton}) {
      LawSettings other = elastic;
      other.friction_cap = cap;
      ASSERT_TRUE(bitwise_equal(ref, evaluate({nx, ny, nz, delta}, v, 1e-8, p, other, xi0, state)))
          << "trial " << trial << " cap " << static_cast<int>(cap);
    }
    const double fn = ref.force.fx * nx + ref.force.fy * ny + ref.force.fz * nz;
    const double ft = std::hypot(ref.force.fx - fn * nx, ref.force.fy - fn * ny, ref.force.fz - fn * nz);
    sliding += !elastic.regularized_friction && ft > (1 - 1e-9) * p.friction * ref.force.elastic;
  }
  EXPECT_GT(sliding, 200);  // the cap itself was reached
}

// A sliding adhesive contact: the tangential force is k_fr times the cap's normal force, opposing the slip, for each
// choice; the net cap vanishes when adhesion exceeds f_el.
TEST(FrictionCap, SlidingWithAdhesionCapsAtEachChoice) {
  const double k_h = 3.4722e8, delta = 1e-9, f_el = k_h * delta * std::sqrt(delta), k_fr = 0.1;
  for (double f_ad : {0.3 * f_el, 2.5 * f_el}) {
    const PairParams p{k_h, 1e9, 0.0, 1.0, k_fr, f_ad, 0.0};
    const double expected[] = {k_fr * f_el, k_fr * std::max(f_el - f_ad, 0.0), k_fr * (f_el + f_ad)};
    for (FrictionCap cap : {FrictionCap::kElastic, FrictionCap::kNet, FrictionCap::kThornton}) {
      for (bool regularized : {false, true}) {
        LawSettings s;
        s.friction_cap = cap;
        s.regularized_friction = regularized;
        s.regularization_velocity = 1e-9;  // far below the slip speed: the sign law's magnitude
        double x = 0, y = 0, z = 0;
        std::uint8_t state = 0;
        const ContactForce c = physics::contact_force({0, 0, 1, delta}, {1e-2, 0, 0}, 1e-6, p, s, {x, y, z, state});
        const double want = expected[static_cast<int>(cap)];
        // 1e-12 f_el: round-off of the rescaling ft * (F_max/|ft|); the regularized law is v/sqrt(v^2 + v_eps^2) =
        // 1 - 5e-15 below the cap at this speed.
        EXPECT_NEAR(c.fx, -want, 1e-12 * f_el) << "cap " << static_cast<int>(cap) << " f_ad/f_el " << f_ad / f_el;
        EXPECT_EQ(c.fy, 0.0);
        EXPECT_DOUBLE_EQ(c.fz, f_el - f_ad);  // the normal force is not touched by the cap
        if (cap == FrictionCap::kNet && f_ad > f_el) {
          EXPECT_EQ(c.fx, 0.0) << "no friction without a net load";
        }
      }
    }
  }
}

TEST(FrictionCap, TheScenarioKeyReachesTheLaw) {
  const std::pair<const char*, FrictionCap> choices[] = {
      {"elastic", FrictionCap::kElastic}, {"net", FrictionCap::kNet}, {"thornton", FrictionCap::kThornton}};
  for (const auto& [name, cap] : choices) {
    Scenario s = validation::base_scenario(5e-5);
    s.friction_cap = name;
    const System sys = build_system(s, validation::make_particles({{{5e-4, 5e-4, 5e-4}}}, 5e-5));
    EXPECT_EQ(sys.model().law.friction_cap, cap) << name;
  }
}

}  // namespace
}  // namespace sedem
