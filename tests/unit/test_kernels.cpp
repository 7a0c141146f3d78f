// V1: contact and fluid kernels against formulas written out independently here (PHYSICS.md §3, §4, §7, §12).
#include <gtest/gtest.h>

#include <cmath>

#include "physics/body/drag.hpp"
#include "physics/contact/contact_law.hpp"
#include "physics/contact/effective.hpp"

namespace sedem::physics {
namespace {

constexpr double kRel = 1e-12;  // §14 V1: closed forms, so only round-off may differ

void expect_rel(double actual, double expected, double tol = kRel) {
  EXPECT_NEAR(actual, expected, tol * std::abs(expected)) << "actual " << actual << " expected " << expected;
}

TEST(Kernels, EqualPairSeedParameters) {
  const double e = 1e11, nu = 0.2, r = 5e-5;
  const double e_star = e / (2 * (1 - nu * nu));
  const double g = e / (2 * (1 + nu));
  expect_rel(effective_youngs(e, nu, e, nu), e_star);
  expect_rel(effective_shear(e, nu, e, nu), g / (2 * (2 - nu)));
  expect_rel(effective_radius(r, r), r / 2);
  expect_rel(hertz_stiffness(e_star, r / 2, false), (4.0 / 3.0) * e_star * std::sqrt(r / 2));
  expect_rel(hertz_stiffness(e_star, r / 2, true), std::sqrt(2.0) * (4.0 / 3.0) * e_star * std::sqrt(r / 2));
  expect_rel(adhesion_radius(effective_radius(r, r)), r);  // R_ad = r for equal spheres
  // §12 reference (5 digits given): 3.4722e8 N m^-1.5; the paper's K sqrt(R) is sqrt 2 larger (E1).
  EXPECT_NEAR(hertz_stiffness(e_star, r / 2, false), 3.4722e8, 0.00005e8);
  const double paper_k = (2.0 / 3.0) * e / (1 - nu * nu) * std::sqrt(2 * r * r / (2 * r));
  expect_rel(hertz_stiffness(e_star, r / 2, true), paper_k);
}

TEST(Kernels, UnequalPairAndUnlikeMaterials) {
  const double e1 = 1e11, nu1 = 0.2, e2 = 7e10, nu2 = 0.3, r1 = 2.5e-5, r2 = 5e-5, m1 = 1e-10, m2 = 8e-10;
  expect_rel(effective_youngs(e1, nu1, e2, nu2), 1 / ((1 - nu1 * nu1) / e1 + (1 - nu2 * nu2) / e2));
  const double g1 = e1 / (2 * (1 + nu1)), g2 = e2 / (2 * (1 + nu2));
  expect_rel(effective_shear(e1, nu1, e2, nu2), 1 / ((2 - nu1) / g1 + (2 - nu2) / g2));
  expect_rel(effective_radius(r1, r2), r1 * r2 / (r1 + r2));
  expect_rel(effective_mass(m1, m2), m1 * m2 / (m1 + m2));
  expect_rel(adhesion_radius(effective_radius(r1, r2)), 2 * r1 * r2 / (r1 + r2));
  // Mixing is symmetric bit for bit, which the pair's exact Newton's third law relies on.
  EXPECT_EQ(effective_youngs(e1, nu1, e2, nu2), effective_youngs(e2, nu2, e1, nu1));
  EXPECT_EQ(effective_radius(r1, r2), effective_radius(r2, r1));
}

TEST(Kernels, SphereWall) {
  const double e = 1e11, nu = 0.2, r = 5e-5;
  const double e_star = effective_youngs(e, nu, e, nu);                 // same-material wall
  EXPECT_NEAR(hertz_stiffness(e_star, r, false), 4.9105e8, 0.00005e8);  // §12
  expect_rel(hertz_stiffness(e_star, r, false) / hertz_stiffness(e_star, r / 2, false), std::sqrt(2.0));
}

TEST(Kernels, FluidAndPermeability) {
  EXPECT_NEAR(krieger_dougherty(1.0, 0.1), 1.31453, 0.000005);  // §7
  expect_rel(krieger_dougherty(1.0, 0.1), std::pow(1 - 0.1 / 0.6, -1.5));
  expect_rel(krieger_dougherty(1.0, 0.9), std::pow(1 - 0.55 / 0.6, -1.5));  // capped at 0.55 (factor 41.6)
  EXPECT_NEAR(krieger_dougherty(1.0, 0.9), 41.57, 0.01);
  EXPECT_NEAR(kozeny_carman(5e-5, 0.4), 1.1852e-11, 0.00005e-11);              // §12
  expect_rel(kozeny_carman(5e-5, 0.4), (1e-4 * 1e-4) * 0.064 / (150 * 0.36));  // Blake–Kozeny form
  EXPECT_NEAR(stokes_velocity(5e-5, 1500, 9.81, 1e-3), 8.1750e-3, 0.00005e-3);
}

// The law from j's side is the exact negative of i's side (every operation is odd in n, v and xi).
TEST(Kernels, ContactForceIsOddBitForBit) {
  const PairParams p{3.47e8, 1e7, 2e-3, 0.9, 0.1, 5e-3, 0.0};
  LawSettings s;
  s.switch_velocity = 1e-7;
  double a[3] = {1e-9, -2e-9, 3e-10}, b[3] = {-1e-9, 2e-9, -3e-10};
  std::uint8_t ua = 0, ub = 0;
  const double n[3] = {0.6, 0.0, 0.8}, v[3] = {1e-3, -2e-3, 5e-4};
  for (int step = 0; step < 5; ++step) {
    const auto fi = contact_force({n[0], n[1], n[2], 1e-8}, {v[0], v[1], v[2]}, 1e-8, p, s, {a[0], a[1], a[2], ua});
    const auto fj =
        contact_force({-n[0], -n[1], -n[2], 1e-8}, {-v[0], -v[1], -v[2]}, 1e-8, p, s, {b[0], b[1], b[2], ub});
    EXPECT_EQ(fi.fx, -fj.fx);
    EXPECT_EQ(fi.fy, -fj.fy);
    EXPECT_EQ(fi.fz, -fj.fz);
    EXPECT_EQ(ua, ub);
  }
}

// Hysteresis: loading uses k_H, unloading B k_H; the switch needs |overlap rate| > v_h.
TEST(Kernels, HysteresisBranchesAndDeadBand) {
  const PairParams p{1e8, 0, 0, 0.5, 0.0, 0.0, 0.0};
  LawSettings s;
  s.switch_velocity = 1e-4;
  double x = 0, y = 0, z = 0;
  std::uint8_t state = 0;
  const double delta = 1e-8, f_load = 1e8 * delta * std::sqrt(delta);
  // Approaching (v . n < 0): loading branch, force along +n on i.
  EXPECT_DOUBLE_EQ(contact_force({0, 0, 1, delta}, {0, 0, -1e-3}, 0, p, s, {x, y, z, state}).fz, f_load);
  // Separating slower than v_h: still L.
  EXPECT_DOUBLE_EQ(contact_force({0, 0, 1, delta}, {0, 0, 5e-5}, 0, p, s, {x, y, z, state}).fz, f_load);
  EXPECT_EQ(state, 0);
  // Separating faster than v_h: U, force B k_H delta^1.5.
  EXPECT_DOUBLE_EQ(contact_force({0, 0, 1, delta}, {0, 0, 2e-4}, 0, p, s, {x, y, z, state}).fz, 0.5 * f_load);
  EXPECT_EQ(state, 1);
  // At rest it keeps U.
  EXPECT_DOUBLE_EQ(contact_force({0, 0, 1, delta}, {0, 0, 0}, 0, p, s, {x, y, z, state}).fz, 0.5 * f_load);
  // Adhesion pulls i towards j: F_n = f_el - F_ad.
  const PairParams q{1e8, 0, 0, 1.0, 0.0, 1e-3, 0.0};
  std::uint8_t s2 = 0;
  EXPECT_DOUBLE_EQ(contact_force({0, 0, 1, delta}, {0, 0, 0}, 0, q, s, {x, y, z, s2}).fz, f_load - 1e-3);
}

// Chatter guard: the dead band widens to switch_kick * f_el * dt, so a slow separation inside it keeps state L.
TEST(Kernels, ChatterGuardWidensTheBand) {
  LawSettings s;
  s.switch_velocity = 1e-6;
  const double delta = 1e-8, f_load = 1e8 * delta * std::sqrt(delta), dt = 1e-7;
  const PairParams guarded{1e8, 0, 0, 0.9, 0.0, 0.0, 5 * 0.1 / 1e-9};  // band = 5 (1-B) f dt/m*
  const double band = 5 * 0.1 / 1e-9 * f_load * dt;
  ASSERT_GT(band, 10 * s.switch_velocity);
  double x = 0, y = 0, z = 0;
  std::uint8_t state = 0;
  contact_force({0, 0, 1, delta}, {0, 0, 0.5 * band}, dt, guarded, s, {x, y, z, state});
  EXPECT_EQ(state, 0) << "inside the widened band";
  contact_force({0, 0, 1, delta}, {0, 0, 1.5 * band}, dt, guarded, s, {x, y, z, state});
  EXPECT_EQ(state, 1) << "beyond the widened band";
}

// Coulomb cap: sliding friction has magnitude k_fr f_el and opposes the tangential velocity.
TEST(Kernels, FrictionCapOpposesSliding) {
  const double k_shear = 1e9;
  const PairParams p{1e8, k_shear, 0.0, 1.0, 0.1, 0.0, 0.0};
  LawSettings s;
  double x = 0, y = 0, z = 0;
  std::uint8_t state = 0;
  const double delta = 1e-8, f_el = 1e8 * delta * std::sqrt(delta);
  const auto c = contact_force({0, 0, 1, delta}, {1.0, 0, 0}, 1e-6, p, s, {x, y, z, state});  // large slip
  EXPECT_NEAR(c.fx, -0.1 * f_el, 1e-12 * f_el);
  EXPECT_NEAR(x, 0.1 * f_el / (k_shear * std::sqrt(delta)), 1e-12 * x);  // spring held at the cap
  // Small slip: elastic spring, force -k_t xi.
  double x2 = 0, y2 = 0, z2 = 0;
  const auto d = contact_force({0, 0, 1, delta}, {1e-9, 0, 0}, 1e-9, p, s, {x2, y2, z2, state});
  EXPECT_NEAR(d.fx, -k_shear * std::sqrt(delta) * 1e-18, 1e-30);
}

}  // namespace
}  // namespace sedem::physics
