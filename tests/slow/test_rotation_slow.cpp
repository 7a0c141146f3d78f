// Slow: the heap left by a collapsing column of rotating spheres rises with the rolling friction mu_r (qualitative,
// three values; the angle-of-repose check, measured on a column collapse rather than a poured heap).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/random.hpp"
#include "integrate/system.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"

namespace sedem::validation {
namespace {

constexpr double kR = 5e-5, kD = 2 * kR;  // [m]

struct Heap {
  double height, radius, angle;  // top of the heap [m], 95th percentile of the distance from the axis [m], [deg]
};

// 456 spheres in a column of radius 3.2 d and 16 layers at the centre of a 30 d box, in air (no buoyancy, mu =
// 1.8e-5 Pa s), E = 1e7 Pa (softened: heap shapes do not depend on E at overlaps < 1e-3 d), B = 0.5, k_fr = 0.5 on
// pairs and floor, rotation on: released at rest, the column falls and spreads for 0.15 s (with mu_r > 0 the heap is
// then at rest). The heap: its top H and the radius R of 95 % of the spheres; the angle atan(H/R).
Heap collapse(double rolling_friction) {
  Scenario s = base_scenario(kR);
  s.width = 3e-3;
  s.height = 2e-3;
  s.fluid_density = 0;
  s.buoyancy = false;
  s.viscosity = 1.8e-5;
  s.material.youngs_modulus = 1e7;
  s.material.restitution_energy = 0.5;
  s.material.friction = 0.5;
  s.material.rolling_friction = rolling_friction;
  s.rotation = true;
  sync_material(s);
  const double c = 0.5 * s.width, spacing = 1.08 * kD;
  Rng rng(1);
  std::vector<std::array<double, 3>> at;
  for (int k = 0; k < 16; ++k)
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j) {
        const double shift = (k % 2) * 0.5;
        const double x = c + (i + shift) * spacing, y = c + (j + shift) * spacing;
        if ((x - c) * (x - c) + (y - c) * (y - c) > (3.2 * kD) * (3.2 * kD)) continue;
        at.push_back({x + rng.uniform(-2e-6, 2e-6), y + rng.uniform(-2e-6, 2e-6), kR + 1e-6 + k * spacing});
      }
  System sys = build_system(s, make_particles(at, kR));
  while (sys.time() < 0.15) sys.step();
  const Particles& p = sys.particles();
  // Without rolling resistance a few spheres still roll away over the floor (1e-3 m/s), braked only by the air.
  if (rolling_friction > 0) EXPECT_LT(sys.max_speed(), 1e-3) << "the heap must be at rest";
  std::vector<double> rho;
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    rho.push_back(std::hypot(p.x[i] - c, p.y[i] - c));
    top = std::max(top, p.z[i] + kR);
  }
  std::sort(rho.begin(), rho.end());
  const double radius = rho[static_cast<std::size_t>(0.95 * static_cast<double>(rho.size()))];
  return {top, radius, std::atan(top / radius) * 180 / 3.14159265358979};
}

TEST(SlowRotation, HeapOfACollapsedColumnRisesWithRollingFriction) {
  // Measured: mu_r = 0: H = 1.0 d, R = 18.8 d, 3.1 deg (the spheres roll apart into a monolayer); 0.1: 3.3 d,
  // 14.6 d, 12.7 deg; 0.3: 3.8 d, 12.6 d, 16.9 deg. Asserted: each step in mu_r raises the angle by at least 2 deg
  // and the height by at least a quarter diameter (about half the smaller measured steps).
  std::vector<Heap> heaps;
  for (double mu : {0.0, 0.1, 0.3}) {
    heaps.push_back(collapse(mu));
    std::printf("mu_r = %.1f: H = %.2f d, R95 = %.2f d, atan(H/R95) = %.1f deg\n", mu, heaps.back().height / kD,
                heaps.back().radius / kD, heaps.back().angle);
  }
  for (std::size_t k = 1; k < heaps.size(); ++k) {
    EXPECT_GT(heaps[k].angle, heaps[k - 1].angle + 2) << "step " << k;
    EXPECT_GT(heaps[k].height, heaps[k - 1].height + 0.25 * kD) << "step " << k;
  }
}

}  // namespace
}  // namespace sedem::validation
