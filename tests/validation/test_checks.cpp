// PHYSICS.md §14 checks shared with `sedem validate`, here over the parameter ranges §14 asks for.
#include <gtest/gtest.h>

#include "validation/checks.hpp"

namespace sedem::validation {
namespace {

void expect_pass(const CheckResult& r) {
  EXPECT_TRUE(r.pass()) << r.name << ": " << r.quantity << " measured " << r.measured << ", reference " << r.reference
                        << ", error " << r.error() << " > tolerance " << r.tolerance;
}

TEST(Validation, V1Kernels) { expect_pass(check_kernels()); }

TEST(Validation, V2SettlingWithoutAndWithKriegerDougherty) {
  for (double c : {0.0, 0.1})
    for (const auto& r : check_settling(c)) expect_pass(r);
}

TEST(Validation, V2SettlingLiteralGravityAndExactDrag) {
  for (const auto& r : check_settling(0.0, false, false)) expect_pass(r);  // rho g: v_t = 1.3625e-2 m/s
  for (double c : {0.0, 0.1})
    for (const auto& r : check_settling(c, true, true)) expect_pass(r);
}

TEST(Validation, V4StaticColumnStiff) {
  for (const auto& r : check_static_column(1e11)) expect_pass(r);
}

TEST(Validation, V5RestitutionAllSpeedsAndB) {
  for (bool wall : {false, true})
    for (double b : {0.5, 0.9, 1.0})
      for (double v : {1e-4, 1e-2, 1.0}) expect_pass(check_restitution(wall, b, v, 1e7));
  expect_pass(check_restitution(false, 0.9, 1e-2, 1e11));
  expect_pass(check_restitution(true, 0.9, 1e-2, 1e11));
}

TEST(Validation, V5ContactTimeConverges) {
  for (bool wall : {false, true}) {
    const auto r = check_contact_time(wall, 1e-2, 1e7);
    for (const auto& c : r) expect_pass(c);
    EXPECT_LT(r[1].error(), r[0].error()) << "contact-time error must fall as dt is halved";
  }
  for (const auto& c : check_contact_time(true, 1e-2, 1e11)) expect_pass(c);
}

TEST(Validation, V7SlidingAcceleration) { expect_pass(check_friction_slide(10)); }

TEST(Validation, V8PullOffIndependentOfBAndE) {
  for (bool wall : {true, false})
    for (double b : {0.5, 0.9, 1.0})
      for (double e : {1e9, 1e11}) expect_pass(check_pull_off(wall, b, e));
}

TEST(Validation, V9AdhesiveEquilibrium) { expect_pass(check_adhesive_equilibrium()); }

TEST(Validation, V11ChatterSuppressedByDeadBand) {
  expect_pass(check_chatter(1e-4));
  const auto literal = check_chatter(0);
  RecordProperty("literal_switch_std_over_mean", std::to_string(literal.measured));
  std::printf("V11: std/mean of f_el with the literal switch (v_h = 0): %.3e\n", literal.measured);
}

}  // namespace
}  // namespace sedem::validation
