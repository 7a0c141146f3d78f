// The dimensionless groups (physics/dimensionless_groups.hpp) against PHYSICS.md's numbers, and what softening E
// with K_ad ~ E^(2/5) keeps (capture) and breaks (Bond number, P/sigma_y) (§9, §15).
#include <gtest/gtest.h>

#include <cmath>
#include <string_view>
#include <vector>

#include "physics/dimensionless_groups.hpp"

namespace sedem::physics {
namespace {

// The seed parameters (PHYSICS §1) at C = 0.1 with the piston of S5.
GroupInputs seed(double adhesion) {
  GroupInputs in;
  in.radius = 5e-5;
  in.density = 2500;
  in.density_difference = 1500;
  in.youngs_modulus = 1e11;
  in.poisson_ratio = 0.2;
  in.restitution = 0.9;
  in.friction = 0.1;
  in.adhesion = adhesion;
  in.g = 9.81;
  in.viscosity = 1e-3;
  in.suspension_viscosity = 1e-3 * std::pow(1 - 0.1 / 0.6, -1.5);
  in.has_piston = true;
  in.piston_load = 1e6;
  in.dt = 5e-9;
  in.switch_band = 1e-4;
  return in;
}

double value(const std::vector<GroupEntry>& table, std::string_view symbol) {
  for (const GroupEntry& g : table)
    if (g.symbol == symbol) return g.value;
  ADD_FAILURE() << "no row " << symbol;
  return NAN;
}

TEST(Groups, SeedNumbers) {
  const auto t = dimensionless_groups(seed(100));
  EXPECT_NEAR(value(t, "F_ad"), 5e-3, 1e-15);                   // §12: pair 5e-3 N at 100 N/m
  EXPECT_NEAR(value(t, "w_b"), 7.7048e-9, 0.0001e-9);           // §1
  EXPECT_NEAR(value(t, "Bo"), 5e-3 / 7.7048e-9, 1e-4 * 6.5e5);  // §5: F_ad ≈ 6.5e5 w_b
  EXPECT_NEAR(value(t, "P/sigma_y"), 20, 1e-9);                 // issue 14: ≈ 20 in the paper (sigma_y = 5e4 Pa)
  EXPECT_NEAR(value(t, "St"), 0.227, 0.001);                    // §4: St = rho_p v d/(9 mu) ≈ 0.23
  EXPECT_NEAR(value(t, "v_t"), 6.2189e-3, 0.0001e-3);           // §12, with KD at C = 0.1
  EXPECT_NEAR(value(t, "tau_p"), 1.0566e-3, 0.0001e-3);         // §12
  // §12: delta_eq of a pair at 100 N/m lies in 5.92-6.35e-8 m (F_ad/k_H)^(2/3); w_b adds 1e-6 of F_ad.
  EXPECT_NEAR(value(t, "delta_eq/r") * 5e-5, 5.92e-8, 0.01e-8);
  EXPECT_GT(value(t, "Ca"), 100);  // §5: at 100 N/m every collision sticks
  EXPECT_EQ(value(t, "kick/band") > 1, true) << "§15: at 100 N/m one switch kicks ~6000 v_h";
  EXPECT_NEAR(value(t, "kick") / (1e-4 * value(t, "v_t")), 6000, 1500);
}

// §5: K_ad,crit ≈ 0.6 N/m for equal spheres at v_t: the capture number is 1 there (0.594 N/m by the energy balance).
TEST(Groups, CaptureNumberIsOneAtTheCriticalAdhesion) {
  EXPECT_LT(value(dimensionless_groups(seed(0.55)), "Ca"), 1);
  EXPECT_GT(value(dimensionless_groups(seed(0.65)), "Ca"), 1);
  EXPECT_NEAR(value(dimensionless_groups(seed(0.594)), "Ca"), 1, 0.01);
  // delta_m solves (2/5) k_H delta^2.5 = KE0 + F_ad delta.
  const double k = 3.4722e8, ke = 2e-14, f = 1e-4;
  const double d = adhesive_max_overlap(k, ke, f);
  EXPECT_NEAR(0.4 * k * std::pow(d, 2.5), ke + f * d, 1e-12 * (ke + f * d));
  EXPECT_EQ(value(dimensionless_groups(seed(0)), "Ca"), 0);
}

// Softening E by f with K_ad x f^(2/5) and P x f: capture, the overlap ratio between piston and adhesion and the
// Stokes number are kept; the Bond number falls as f^(2/5), P/sigma_y as f^(3/5), delta_eq/r rises as f^(-2/5).
TEST(Groups, SofteningKeepsCaptureAndBreaksTheBondNumber) {
  const double f = 1e-5;  // 1e11 -> 1e6 Pa
  GroupInputs soft = seed(100 * std::pow(f, 0.4));
  soft.youngs_modulus = 1e11 * f;
  soft.piston_load = 1e6 * f;
  const auto a = dimensionless_groups(seed(100)), b = dimensionless_groups(soft);
  EXPECT_NEAR(value(b, "Ca") / value(a, "Ca"), 1, 1e-9);
  EXPECT_NEAR(value(b, "Bo") / value(a, "Bo"), std::pow(f, 0.4), 1e-12);
  EXPECT_NEAR(value(b, "P/sigma_y") / value(a, "P/sigma_y"), std::pow(f, 0.6), 1e-12);
  EXPECT_NEAR(value(b, "delta_P/r") / value(a, "delta_P/r"), 1, 1e-12);
  EXPECT_NEAR(value(b, "St"), value(a, "St"), 0);
  // w_b does not scale: 1e-4 relative at 1e6 Pa.
  EXPECT_NEAR(value(b, "delta_eq/r") / value(a, "delta_eq/r") / std::pow(f, -0.4), 1, 1e-3);
  for (const GroupEntry& g : b) {
    if (!g.is_group) continue;
    const double before = value(a, g.symbol);
    const bool expect_changed = g.symbol == "Bo" || g.symbol == "P/sigma_y" || g.symbol == "delta_eq/r" ||
                                g.symbol == "t_c/tau_p" || g.symbol == "kick/band";
    EXPECT_EQ(group_changed(before, g.value), expect_changed) << g.symbol << ": " << before << " -> " << g.value;
  }
}

TEST(Groups, ChangedIsRelativeAndHandlesZeroInfAndNaN) {
  EXPECT_FALSE(group_changed(1.0, 1.09));
  EXPECT_TRUE(group_changed(1.0, 1.11));
  EXPECT_TRUE(group_changed(1.0, 0.89));
  EXPECT_FALSE(group_changed(0.0, 0.0));
  EXPECT_TRUE(group_changed(0.0, 1e-30));
  EXPECT_FALSE(group_changed(INFINITY, INFINITY));
  EXPECT_FALSE(group_changed(NAN, NAN));
  EXPECT_TRUE(group_changed(NAN, 1.0));
  // Without a piston its rows do not apply.
  GroupInputs in = seed(100);
  in.has_piston = false;
  EXPECT_TRUE(std::isnan(value(dimensionless_groups(in), "P/sigma_y")));
}

}  // namespace
}  // namespace sedem::physics
