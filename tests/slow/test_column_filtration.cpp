// Slow: cake filtration under the column coupling (MODEL.md §17). A nearly neutrally buoyant suspension (phi0 = 0.15,
// rho_p - rho_f = 100 kg/m^3: settling at 5e-5 m/s, 1/200 of the filtrate's speed) under a piston at constant pressure
// with a small filter resistance (R_m = 2e5 1/m, 2 % of R_tot in the window): the particles the filtrate carries build
// a cake on the filter whose resistance the column's drag gives. Ruth's constant-pressure law, dV/dt = dP / (mu0
// (alpha' V + R_m)) with a constant specific resistance alpha', holds once the first, looser layers have compacted
// (V > 0.6 V_end; before, alpha' rises from 0.25 to 0.95 of its final value, so V^2 / t falls from 5e-5 to 1.9e-5
// m^2/s): alpha' constant within 5 %, V^2 linear in t within 5 % at Ruth's rate 2 dP / (mu0 (alpha' + R_m/V)) within
// 5 %. The cake's particles carry the pressure drop: floor force = S (p'(top) - p'(0)) + buoyant weight within 1 %
// (the mean over the window; single samples scatter by 2 % as particles land).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "integrate/system.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"

namespace sedem {
namespace {

constexpr double kR = 5e-5, kWidth = 6e-4, kHeight = 2e-3, kPressure = 1000, kFilter = 2e5;

Scenario filtration_scenario() {
  Scenario s = validation::base_scenario(kR);
  s.fluid_coupling = "column";
  s.slab_height = 3e-4;
  s.viscosity = 1e-2;  // Re < 1 in the cake
  s.fluid_density = 2400;  // nearly neutrally buoyant: filtration, hardly any settling
  s.material.youngs_modulus = 2e7;  // overlaps below 1 % r under the cake's load
  s.material.friction = 0.1;
  validation::sync_material(s);
  s.width = kWidth;
  s.height = kHeight;
  s.piston_mode = "darcy";
  s.piston_pressure = kPressure;
  s.outlet_pressure = 0;
  s.filter_resistance = kFilter;
  s.piston_start = kHeight;
  s.piston_friction = 0.1;
  s.dt_mode = "adaptive";
  return s;
}

// phi0 = 0.15 of the box W^2 L0 at random, without overlaps.
Particles suspension() {
  const auto n = static_cast<std::size_t>(0.15 * kWidth * kWidth * kHeight / (4.0 / 3.0 * M_PI * kR * kR * kR));
  std::vector<std::array<double, 3>> at;
  std::uint64_t state = 2024;
  auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  while (at.size() < n) {
    const std::array<double, 3> q{kR + uniform() * (kWidth - 2 * kR), kR + uniform() * (kWidth - 2 * kR),
                                  kR + uniform() * (kHeight - 3 * kR)};
    bool free = true;
    for (const auto& o : at)
      free = free && (q[0] - o[0]) * (q[0] - o[0]) + (q[1] - o[1]) * (q[1] - o[1]) + (q[2] - o[2]) * (q[2] - o[2]) >
                         4.2 * kR * kR;
    if (free) at.push_back(q);
  }
  return validation::make_particles(at, kR);
}

TEST(SlowColumn, CakeFiltrationFollowsRuthAndTheCakeCarriesThePressureDrop) {
  const Scenario s = filtration_scenario();
  System sys = build_system(s, suspension());
  const double area = kWidth * kWidth;
  double solids = 0;
  for (double r : sys.particles().radius) solids += 4.0 / 3.0 * M_PI * r * r * r;
  // The filtrate when every particle is in a cake of phi = 0.58: V_end = L0 - solids / (0.58 S).
  const double v_end = kHeight - solids / (0.58 * area);
  std::vector<double> times, volumes, alphas, floor_ratio;
  double next = 0;
  while (sys.time() < 2.0 && sys.piston().contacts == 0) {
    sys.step();
    if (sys.time() < next) continue;
    next += 2e-3;
    const double v = kHeight - sys.piston().position;  // filtrate per area [m]
    // The resistance the filtrate meets beyond the filter, per filtrate volume [1/m^2]: the cake's (the suspension
    // above it moves with the fluid, its drag coefficients in R_col offset by A).
    const double alpha = (kPressure / (s.viscosity * std::abs(sys.piston().velocity)) - kFilter) / v;
    const double weight = static_cast<double>(sys.particles().size()) * validation::buoyant_weight(s, kR);
    const double floor = sys.contact_summary().floor_force / (area * sys.fluid_column()->pressure_difference() + weight);
    std::printf("t = %.4f s  V/V_end = %.3f  V^2/t = %.4e m^2/s  alpha' = %.4e 1/m^2  floor/(S dp + W) = %.4f\n",
                sys.time(), v / v_end, v * v / sys.time(), alpha, floor);
    if (v > 0.8 * v_end) break;     // the last of the suspension squeezed under the piston
    if (v < 0.6 * v_end) continue;   // the cake still compacting: alpha' rises from 0.25 to 0.95 of its final value
    times.push_back(sys.time());
    volumes.push_back(v);
    alphas.push_back(alpha);
    floor_ratio.push_back(floor);
  }
  ASSERT_GE(times.size(), 10u) << "the cake did not grow through the window (t = " << sys.time() << " s)";
  // Least squares V^2 = K t + c over the window.
  double st = 0, sv = 0, stt = 0, stv = 0, mean_alpha = 0, mean_v = 0, mean_floor = 0;
  const double m = static_cast<double>(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double y = volumes[k] * volumes[k];
    st += times[k];
    sv += y;
    stt += times[k] * times[k];
    stv += times[k] * y;
    mean_alpha += alphas[k] / m;
    mean_v += volumes[k] / m;
    mean_floor += floor_ratio[k] / m;
  }
  const double slope = (m * stv - st * sv) / (m * stt - st * st), intercept = (sv - slope * st) / m;
  double worst = 0, alpha_spread = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    worst = std::max(worst, std::abs(volumes[k] * volumes[k] / (slope * times[k] + intercept) - 1));
    alpha_spread = std::max(alpha_spread, std::abs(alphas[k] / mean_alpha - 1));
  }
  // Ruth: dV/dt = dP / (mu0 (alpha' V + R_m)), so d(V^2)/dt = 2 dP / (mu0 (alpha' + R_m / V)) while alpha' holds.
  const double ruth = 2 * kPressure / (s.viscosity * (mean_alpha + kFilter / mean_v));
  std::printf("Ruth: d(V^2)/dt = %.4e m^2/s against 2 dP/(mu0 (alpha' + R_m/V)) = %.4e (ratio - 1 = %+.4f); largest "
              "|V^2/(K t + c) - 1| = %.4f; alpha' within %.3f of its mean %.4e 1/m^2; floor/(S dp + W) = %.4f\n",
              slope, ruth, slope / ruth - 1, worst, alpha_spread, mean_alpha, mean_floor);
  EXPECT_NEAR(slope / ruth, 1.0, 0.05);  // V^2 grows at Ruth's rate
  EXPECT_LT(worst, 0.05);                // V^2 is linear in t
  EXPECT_LT(alpha_spread, 0.05);         // the cake's resistance is proportional to its solids (incompressible)
  EXPECT_NEAR(mean_floor, 1.0, 0.01);    // the cake carries the pressure drop to the floor
}

}  // namespace
}  // namespace sedem
