// Rotating spheres against their analytic motion (MODEL.md §16, checks V24-V28 shared with `sedem validate`): the
// incline (rolling and sliding, and sliding as before with rotation off), sliding to rolling, rolling and twisting
// resistance, the spin's Stokes drag. Tolerances: 0.5 % (the issue's) for V24-V27, far above the measured errors
// (1e-7 to 1e-4, printed by `sedem validate`); V28 1e-4 with the exact decay, 1.5 dt/tau_r (first order) without. A wrong factor (the 2/5 of I, a lever arm, the 5/7)
// or a sign moves them by tens of percent.
#include <gtest/gtest.h>

#include <cmath>

#include "validation/checks.hpp"

namespace sedem::validation {
namespace {

void expect_pass(const CheckResult& r) {
  EXPECT_TRUE(r.pass()) << r.name << ": " << r.quantity << " measured " << r.measured << ", reference " << r.reference
                        << ", error " << r.error() << " > tolerance " << r.tolerance;
}

TEST(Rotation, V24InclineRollsAboveAndSlidesBelowTwoSeventhsTan) {
  // (2/7) tan(10 deg) = 0.0504: k_fr = 0.1 and 0.06 roll, 0.04 and 0.02 slide (and spin up).
  for (double friction : {0.1, 0.06, 0.04, 0.02}) {
    const auto results = check_incline_rolling(10, friction);
    ASSERT_EQ(results.size(), 2u);
    EXPECT_EQ(results[0].name.find("rolling") != std::string::npos, friction > 0.0504) << results[0].name;
    for (const auto& r : results) expect_pass(r);
  }
}

TEST(Rotation, V24WithoutRotationTheSphereSlidesAsBefore) {
  // k_fr = 0.1 would roll with rotation; without it the sphere slides at g'(sin - k_fr cos) (V7).
  const auto results = check_incline_rolling(10, 0.1, false);
  ASSERT_EQ(results.size(), 1u);
  expect_pass(results[0]);
  EXPECT_NEAR(results[0].reference, 0.44244, 1e-4);  // PHYSICS §14 V7
}

TEST(Rotation, V25SlidingSphereRollsAtFiveSeventhsWhateverTheFriction) {
  for (double friction : {0.05, 0.1, 0.5}) expect_pass(check_sliding_to_rolling(friction));
}

TEST(Rotation, V26ConstantTorqueDeceleratesAtFiveSeventhsMuRG) {
  for (double mu : {0.02, 0.05}) expect_pass(check_rolling_deceleration(mu));
}

TEST(Rotation, V26EpsdHoldsAStaticTorqueBelowTheCap) {
  for (const auto& r : check_rolling_static(0.1)) expect_pass(r);
}

TEST(Rotation, V27TwistingSpinSlowsAtTheCap) { expect_pass(check_twisting_deceleration(0.05)); }

TEST(Rotation, V28SpinDecaysWithTheRotationalStokesTime) {
  // Exact split decay: 1e-4. Drag torque in the pass: 1.5 dt/tau_r, its first-order error (the drag at the half-step
  // spin serves both kicks, as for the translation, where V2 measures near the terminal speed and does not see it).
  for (bool exact : {false, true}) expect_pass(check_spin_drag(exact));
}

}  // namespace
}  // namespace sedem::validation
