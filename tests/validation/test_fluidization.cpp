// Minimum fluidization under the column coupling (MODEL.md §17): an upward flow through a permeable floor into a bed
// settled from a suspension. Below U_mf the bed is fixed, its pressure drop rises linearly with the flow and the
// floor carries the rest of its buoyant weight; above, the bed lifts off the floor and the pressure drop stays at the
// buoyant weight per area. U_mf, where the fixed-bed line meets that plateau, is compared with Wen & Yu (1966).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "analysis/diagnostics.hpp"
#include "integrate/system.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"
#include "random_placement.hpp"

namespace sedem {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 5e-5;  // the seed's particle radius [m]

// The seed's particles, fluid and friction (k_fr = 0.1) with E softened to 1e6 Pa (overlaps ~0.4 % r, PHYSICS §9),
// in a periodic box 0.6 mm wide: no side walls, so the bed packs as a bulk does.
Scenario bed_scenario(const std::string& coupling) {
  Scenario s = validation::base_scenario(kR);
  s.material.youngs_modulus = 1e6;
  validation::sync_material(s);
  s.width = 5e-4;
  s.height = 5e-3;
  s.lateral = "periodic";
  s.fixed_concentration = 0.0;  // the paper's settling: Stokes drag at mu0
  s.fluid_coupling = coupling;
  s.slab_height = 2 * kR;
  s.chatter_guard = 5;  // softened contacts: the L/U dead band of the fast examples
  return s;
}

// 600 particles placed at random, without overlap, in the lowest 4.2 mm (C = 0.30), settled for 0.33 s under the
// paper's Stokes drag at mu0 (the last land by 0.27 s), then at rest: a bed 21 d high, with its contact history.
State settled_bed() {
  Scenario s = bed_scenario("paper");
  test::Lcg rng{2024};
  const auto at = test::place_apart(rng, 600, {0.0, 0.0, kR}, {s.width, s.width, 4.2e-3 - 2 * kR}, 4.4 * kR * kR,
                                    s.width);
  System sys = build_system(s, validation::make_particles(at, kR));
  while (sys.time() < 0.33) sys.step();
  return sys.state();
}

struct Point {
  double flux, pressure_drop, floor_force, mean_vz, mean_z;
};

// The bed under the upward flux J for `duration` [s], from the state of `sys`: the column's p'(0) - p'(top), the
// floor force, the particles' mean vertical velocity and height at the end. A frozen bed takes 3 steps (its column is
// the same at every step).
Point flow(System& sys, const Scenario& s, double flux, double duration, bool frozen = false) {
  Scenario t = s;
  t.fluid_velocity_z = flux;
  sys.reconfigure(system_config(t));
  sys.set_frozen(frozen);
  const double end = sys.time() + duration;
  for (int k = 0; frozen ? k < 3 : sys.time() < end; ++k) {
    sys.step();
    if (sys.dt() < 1e-9) {  // the adaptive step collapses: a bed that blows up (e.g. an unstable fluid force)
      ADD_FAILURE() << "the time step fell to " << sys.dt() << " s at t = " << sys.time() << " s, J = " << flux;
      break;
    }
  }
  sys.set_frozen(false);
  const Particles& p = sys.particles();
  double vz = 0, z = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    vz += p.vz[i];
    z += p.z[i];
  }
  const double n = static_cast<double>(p.size());
  return {flux, -sys.fluid_column()->pressure_difference(), sys.contact_summary().floor_force, vz / n, z / n};
}

// Wen & Yu (1966): Ar = 1650 Re_mf + 24.5 Re_mf^2, Ar = rho_f (rho_p - rho_f) g d^3 / mu^2, Re_mf = rho_f d U_mf / mu.
double wen_yu(const Scenario& s) {
  const double d = 2 * kR, mu = s.viscosity, rho = s.fluid_density;
  const double ar = rho * (s.material.density - rho) * s.g * d * d * d / (mu * mu);
  return (std::sqrt(33.7 * 33.7 + 0.0408 * ar) - 33.7) * mu / (rho * d);
}

// Ergun (1952) at the bed's porosity eps: (1.75 / eps^3) Re^2 + 150 (1 - eps) / eps^3 Re = Ar.
double ergun(const Scenario& s, double eps) {
  const double d = 2 * kR, mu = s.viscosity, rho = s.fluid_density;
  const double ar = rho * (s.material.density - rho) * s.g * d * d * d / (mu * mu);
  const double a = 1.75 / (eps * eps * eps), b = 150 * (1 - eps) / (eps * eps * eps);
  return (-b + std::sqrt(b * b + 4 * a * ar)) / (2 * a) * mu / (rho * d);
}

TEST(Fluidization, BedLiftsAtWenYusMinimumFluidizationVelocity) {
  const Scenario s = bed_scenario("column");
  const State settled = settled_bed();
  const Particles& bed = settled.particles;
  System sys = build_system(s, bed);
  sys.continue_from(settled);
  const double area = s.width * s.width;
  const double weight = static_cast<double>(bed.size()) * validation::buoyant_weight(s, kR);  // W_b [N]
  const double plateau = weight / area;                                                       // W_b / S [Pa]
  // The bed's porosity: its solids over the volume below its height H_sed (§10: C >= 0.3 on slabs of one diameter).
  const analysis::Profile profile = analysis::concentration_profile(bed, s.width, 2 * kR, 50, 1);
  const double height = analysis::sediment_height(profile, 0.3);
  const double phi = static_cast<double>(bed.size()) * 4.0 / 3.0 * kPi * kR * kR * kR / (area * height);
  const double u_wy = wen_yu(s), u_ergun = ergun(s, 1 - phi);

  // The fixed-bed line: the settled bed held in place (its column is then exact after one step) under 0.4 and 0.8
  // U_WY. At these Reynolds numbers (Re < 0.01) the pressure drop is linear in J within 1 % (Beetstra's inertial
  // term adds < 0.3 %), and the fluid's force on the particles, drag and pressure, is S dP (1e-9: the slab sums).
  const Point low = flow(sys, s, 0.4 * u_wy, 0, true);
  const double fluid_force = sys.fluid_column()->total_force_z();
  const Point high = flow(sys, s, 0.8 * u_wy, 0, true);
  EXPECT_NEAR(high.pressure_drop / low.pressure_drop, 2.0, 0.02);
  EXPECT_NEAR(fluid_force / (area * low.pressure_drop), 1.0, 1e-9);
  // It meets the plateau W_b / S at U_mf.
  const double u_mf = plateau / (high.pressure_drop / high.flux);

  // The bed free. Below U_mf (0.8 U_mf for 20 ms) it rests on the floor: in the steady state the floor carries
  // W_b - S dP = 0.2 W_b; while the bed unloads (its contacts relax against the drag, which the particles' upward
  // motion lowers, over a poroelastic time of ~40 ms at E = 1e6 Pa) more, so only a floor force above 0.1 W_b is
  // asserted. Above it (1.25 U_mf for 50 ms) the bed lifts off the floor: the floor's contacts unload (they open
  // after ~40 ms; below 5 % of W_b is asserted, since the floor layer, looser (phi = 0.52 in the lowest slab), has a
  // local U_mf 1.8x the bed's and may stay), the pressure drop is the plateau within 3 %, and the bed rises as a plug
  // at J - U_mf, where the slip of its particles gives the drag of U_mf (within 15 %: the floor layer's particles
  // rest).
  const Point below = flow(sys, s, 0.8 * u_mf, 0.02);
  EXPECT_GT(below.floor_force, 0.1 * weight);
  EXPECT_LT(below.pressure_drop, 0.85 * plateau);
  const Point above = flow(sys, s, 1.25 * u_mf, 0.05);
  EXPECT_LT(above.floor_force, 0.05 * weight);
  EXPECT_NEAR(above.pressure_drop / plateau, 1.0, 0.03);
  EXPECT_NEAR(above.mean_vz / (above.flux - u_mf), 1.0, 0.15);
  EXPECT_GT(above.mean_z, below.mean_z);

  std::printf(
      "bed: %zu particles, H_sed = %.4g m, phi = %.4f; U_mf measured %.4g m/s, Wen-Yu %.4g m/s (ratio %.3f), "
      "Ergun at eps = %.3f %.4g m/s (ratio %.3f)\n",
      bed.size(), height, phi, u_mf, u_wy, u_mf / u_wy, 1 - phi, u_ergun, u_mf / u_ergun);
  std::printf(
      "fixed bed dP %.4g Pa at J = %.3g m/s, %.4g Pa at %.3g m/s; plateau W_b/S = %.4g Pa; at 0.8 U_mf floor "
      "%.3f W_b, dP/plateau %.3f; at 1.25 U_mf floor %.2e W_b, dP/plateau %.4f, mean v_z %.3g m/s (J - U_mf = "
      "%.3g)\n",
      low.pressure_drop, low.flux, high.pressure_drop, high.flux, plateau, below.floor_force / weight,
      below.pressure_drop / plateau, above.floor_force / weight, above.pressure_drop / plateau, above.mean_vz,
      above.flux - u_mf);
  // Wen & Yu's correlation within 10 % (the tolerance: its own scatter is about +-30 %).
  EXPECT_NEAR(u_mf / u_wy, 1.0, 0.10);
}

}  // namespace
}  // namespace sedem
