// Slow: V6 at the paper's stiffness (E = 1e11 Pa, adaptive dt): a ball dropped from a 1 mm gap onto the floor
// with mu = 0, B = 1 keeps its apex height within 1e-3 over 20 bounces.
#include <gtest/gtest.h>

#include <cmath>

#include "integrate/system.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"

namespace sedem::validation {
namespace {

TEST(SlowConservation, V6DroppedBallStiffAdaptive) {
  Scenario s = base_scenario();
  s.viscosity = 0;
  s.material.restitution_energy = 1;
  s.material.friction = 0;
  s.material.adhesion = 0;
  s.material.youngs_modulus = 1e11;
  sync_material(s);
  const double r = 5e-5, h0 = 1e-3;
  System sys = build_system(s, make_particles({{{0.5 * s.width, 0.5 * s.width, r + h0}}}, r));
  const double g_b = s.g * (s.material.density - s.fluid_density) / s.material.density;
  int bounces = 0;
  bool touched = false;
  double vz_prev = 0, worst = 0;
  while (bounces < 20 && sys.time() < 21 * 2 * std::sqrt(2 * h0 / g_b)) {
    sys.step();
    const auto& q = sys.particles();
    if (q.z[0] < r) touched = true;
    if (touched && q.z[0] > r && vz_prev > 0 && q.vz[0] <= 0) {
      worst = std::max(worst, std::abs(q.z[0] - r + q.vz[0] * q.vz[0] / (2 * g_b) - h0) / h0);
      touched = false;
      ++bounces;
    }
    vz_prev = q.vz[0];
  }
  EXPECT_EQ(bounces, 20);
  EXPECT_LT(worst, 1e-3);
  std::printf("V6 stiff ball: worst apex error %.3e over %d bounces, %lld steps\n", worst, bounces,
              static_cast<long long>(sys.steps()));
}

}  // namespace
}  // namespace sedem::validation
