// The research options of issue 14 (PHYSICS §15 E17): the friction cap on the elastic, the net or the
// adhesion-shifted load, and the seed paper's time-step rule (time_step.mode = "paper").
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

// The paper's rule: dt = k_t r (25 pi^2 drho^2 / (9 K^2 v_max))^(1/5), K = (2/3) E/(1 - nu^2), at the largest speed
// of a known state; nothing else limits it here (no contact, the drag and skin bounds far above).
TEST(PaperTimeStep, EqualsTheFormulaForAKnownState) {
  Scenario s = validation::base_scenario(5e-5);
  s.dt_mode = "paper";
  s.paper_factor = 0.3;
  s.g = 0;
  Particles p = validation::make_particles({{{2e-4, 5e-4, 5e-4}}, {{8e-4, 5e-4, 5e-4}}}, 5e-5);
  p.vx[0] = 4e-3;
  p.vz[1] = -7e-3;  // v_max = 7e-3 m/s
  System sys = build_system(s, std::move(p));
  const double pi = 3.14159265358979323846;
  const double K = (2.0 / 3.0) * 1e11 / (1 - 0.2 * 0.2), drho = 2500 - 1000, v = 7e-3;
  const double expected = 0.3 * 5e-5 * std::pow(25 * pi * pi * drho * drho / (9 * K * K * v), 0.2);
  EXPECT_NEAR(sys.dt(), expected, 1e-14 * expected);
  const DtCriteria c = sys.dt_criteria();
  EXPECT_EQ(c.collision, std::numeric_limits<double>::infinity()) << "the paper's rule replaces the collision bound";
  EXPECT_GT(c.drag, 100 * expected);
  EXPECT_GT(c.motion, 100 * expected);
  // PHYSICS §9 through the same rule: k_t = 0.1 at v_t with mu(C = 0.1) is 2.3e-8 s (the "paper's dt").
  const double v_t = 2 * 5e-5 * 5e-5 * drho * 9.81 / (9 * 1e-3 * std::pow(1 - 0.1 / 0.6, -1.5));
  EXPECT_NEAR(0.1 / 0.3 * expected * std::pow(v / v_t, 0.2), 2.3e-8, 0.05e-8);
}

// Unstable by design: a sphere held on the floor by K_ad = 100 N/m and nearly at rest. The adaptive step resolves
// the stiffened contact (below the Verlet bound 2 sqrt(m/k) of its stiffness k = k_n + k_t); the paper's rule sees
// only v_max = 1e-8 m/s and steps past that bound.
TEST(PaperTimeStep, IgnoresTheStiffnessOfAnAdhesiveContact) {
  auto build = [](const std::string& mode) {
    Scenario s = validation::base_scenario(5e-5);
    s.dt_mode = mode;
    s.g = 0;
    s.material.adhesion = 100;
    s.material.restitution_energy = 1;
    validation::sync_material(s);
    const double r = 5e-5, f_ad = 100 * 2 * r;
    const double delta = std::pow(f_ad / validation::wall_k_hertz(s, r), 2.0 / 3.0);  // at rest on the floor
    Particles p = validation::make_particles({{{5e-4, 5e-4, r - delta}}}, r);
    p.vx[0] = 1e-8;
    return build_system(s, std::move(p));
  };
  const System adaptive = build("adaptive"), paper = build("paper");
  const double bound = 2 * adaptive.dt_criteria().stiffness / 0.2;  // c_s = 0.2: stiffness = c_s sqrt(m/k)
  EXPECT_LT(adaptive.dt(), 0.5 * bound);
  EXPECT_GT(paper.dt(), 1.5 * bound);
  EXPECT_EQ(paper.dt(), paper.dt_criteria().paper);
}

}  // namespace
}  // namespace sedem
