// The dense drag correlations of the column coupling (physics/body/dense_drag.hpp) against their published forms,
// written out here independently, and their limits; Richardson–Zaki's exponent.
#include <gtest/gtest.h>

#include <cmath>

#include "physics/body/dense_drag.hpp"

namespace sedem::physics {
namespace {

// Beetstra, van der Hoef & Kuipers (2007) eq. (11), as printed.
double beetstra_printed(double phi, double re) {
  const double e = 1 - phi;
  return 10 * phi / (e * e) + e * e * (1 + 1.5 * std::sqrt(phi)) +
         0.413 * re / (24 * e * e) * (1 / e + 3 * phi * e + 8.4 * std::pow(re, -0.343)) /
             (1 + std::pow(10.0, 3 * phi) * std::pow(re, -(1 + 4 * phi) / 2));
}

TEST(DenseDrag, BeetstraIsThePrintedFormula) {
  for (double phi : {0.0, 0.05, 0.2, 0.4, 0.6})
    for (double re : {1e-6, 1e-2, 0.8, 10.0, 300.0})
      EXPECT_NEAR(beetstra_drag_factor(phi, re) / beetstra_printed(phi, re), 1.0, 1e-13) << phi << " " << re;
}

TEST(DenseDrag, BeetstraLimits) {
  EXPECT_EQ(beetstra_drag_factor(0.0, 0.0), 1.0);  // Stokes, exactly
  // Re -> 0 is continuous (the inertial term vanishes as Re^(1.5 + 2 phi - 0.343)).
  EXPECT_NEAR(beetstra_drag_factor(0.3, 1e-14), beetstra_drag_factor(0.3, 0.0), 1e-9);
  // The packed-bed value at phi = 0.6: Carman–Kozeny's 10 phi / (1 - phi)^2 = 37.5 plus 0.16 (1 + 1.5 sqrt(0.6)).
  EXPECT_NEAR(beetstra_drag_factor(0.6, 0.0), 37.5 + 0.16 * (1 + 1.5 * std::sqrt(0.6)), 1e-12);
  // The seed particle at v_St (Re = 0.82): 6.8 % above Stokes (PHYSICS §7's "inertial correction").
  EXPECT_NEAR(beetstra_drag_factor(0.0, 0.82), 1.068, 2e-3);
}

TEST(DenseDrag, DiFeliceIsThePrintedFormula) {
  for (double phi : {0.0, 0.1, 0.4})
    for (double re : {1e-3, 1.0, 31.6, 1e3}) {
      const double cd = std::pow(0.63 + 4.8 / std::sqrt(re), 2);
      const double chi = 3.7 - 0.65 * std::exp(-std::pow(1.5 - std::log10(re), 2) / 2);
      const double force_over_stokes = cd * re / 24 * std::pow(1 - phi, -chi);  // (1/8) C_D rho pi d^2 U^2 / (3 pi mu d U)
      EXPECT_NEAR(di_felice_drag_factor(phi, re) / force_over_stokes, 1.0, 1e-13);
    }
  EXPECT_NEAR(di_felice_drag_factor(0.0, 0.0), 0.96, 1e-15);                       // Dallavalle at Re -> 0
  EXPECT_NEAR(di_felice_drag_factor(0.5, 0.0), 0.96 * std::pow(0.5, -3.7), 1e-12);  // chi -> 3.7
}

TEST(DenseDrag, RichardsonZakiExponent) {
  EXPECT_EQ(richardson_zaki_exponent(0.01), 4.65);
  EXPECT_NEAR(richardson_zaki_exponent(0.5), 4.35 * std::pow(0.5, -0.03), 1e-15);
  EXPECT_NEAR(richardson_zaki_exponent(100), 4.45 * std::pow(100.0, -0.1), 1e-15);
  EXPECT_EQ(richardson_zaki_exponent(1e4), 2.39);
  EXPECT_NEAR(richardson_zaki(0.1, 4.65), std::pow(0.9, 4.65), 1e-15);
}

}  // namespace
}  // namespace sedem::physics
