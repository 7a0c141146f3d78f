// The piston of PHYSICS.md §8 against V12 and V13 of §14: free motion against the filter, Darcy flow through a
// frozen cake, and a free layer that stops the piston and carries its pressure to the floor.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "integrate/system.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"

namespace sedem {
namespace {

using validation::base_scenario;

Scenario piston_scenario(double resistance) {
  Scenario s = base_scenario();
  s.piston_mode = "darcy";
  s.piston_pressure = 1e6;
  s.outlet_pressure = 0;
  s.piston_start = s.height;
  s.filter_resistance = resistance;
  s.piston_friction = s.material.friction;
  s.dt_mode = "fixed";
  s.dt_value = 1e-6;
  return s;
}

// k_D(phi) = r_s^2 phi^3 / (37.5 (1 - phi)^2), written out here independently of the engine.
double kozeny_carman(double r, double porosity) {
  return r * r * std::pow(porosity, 3) / (37.5 * (1 - porosity) * (1 - porosity));
}

// A simple-cubic block of nx x nx columns and nz layers, columns spaced a > d apart laterally, layers touching
// with the given vertical gap.
Particles lattice(double r, int nx, int nz, double a, double vertical_gap) {
  std::vector<std::array<double, 3>> at;
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < nx; ++j) at.push_back({(i + 0.5) * a, (j + 0.5) * a, r + k * (2 * r + vertical_gap)});
  return validation::make_particles(at, r);
}

TEST(Piston, V12NoParticlesMovesAtTheFilterSpeed) {
  const Scenario s = piston_scenario(4.4e11);
  System sys = build_system(s, Particles{});
  const double z0 = sys.piston().position;
  // v_p = -(P_press - P0) / (mu0 R_m) = -2.2727e-3 m/s (§14 V12).
  const double v_expected = -1e6 / (1e-3 * 4.4e11);
  EXPECT_NEAR(v_expected, -2.2727e-3, 1e-7);
  for (int k = 0; k < 2000; ++k) sys.step();
  EXPECT_NEAR(sys.piston().velocity / v_expected, 1.0, 1e-9);
  const double linear = z0 + v_expected * sys.time();
  EXPECT_NEAR((sys.piston().position - linear) / (z0 - sys.piston().position), 0.0, 1e-9);
  EXPECT_EQ(sys.piston().contacts, 0);
  EXPECT_DOUBLE_EQ(sys.piston().cake_height, 0.0);
}

TEST(Piston, ZeroResistanceWithoutCakeIsAnInputError) {
  const Scenario s = piston_scenario(0.0);
  EXPECT_THROW(build_system(s, Particles{}), InputError);
}

TEST(Piston, V13FrozenLayerWithoutFilterGivesDarcySpeed) {
  Scenario s = piston_scenario(0.0);
  const double r = 5e-5;
  s.width = 1e-3;
  s.piston_start = 5e-3;  // far above the layer: no contact
  System sys = build_system(s, lattice(r, 10, 5, 1e-4, 0.0));
  sys.set_frozen(true);
  const walls::PistonState& p = sys.piston();
  // The simple-cubic block has C = pi/6 per layer: the cake is the block (h_L within its top slab) and its
  // porosity is near 1 - pi/6.
  ASSERT_GT(p.cake_height, 4.5 * 2 * r);
  ASSERT_LE(p.cake_height, 5 * 2 * r);
  EXPECT_NEAR(p.cake_porosity, 1 - 3.14159265358979 / 6, 0.03);
  sys.set_fixed_dt(1e-7);  // v_p ~ 50 m/s: 10 steps move the piston by 50 um, still far above the block
  for (int k = 0; k < 10; ++k) sys.step();
  const double expected = -kozeny_carman(r, p.cake_porosity) * 1e6 / (1e-3 * p.cake_height);
  EXPECT_NEAR(sys.piston().velocity / expected, 1.0, 1e-9);
  EXPECT_NEAR(p.resistance, p.cake_height / kozeny_carman(r, p.cake_porosity), 1e-9 * p.resistance);
  EXPECT_EQ(p.contacts, 0);
}

// A 4 x 4 x 3 block of touching spheres with the piston touching its top, at 100 Pa: E = 1e9 keeps the overlaps near
// 1e-4 r. With R_m = 4.4e10 the piston's reply time mu0 R_tot S / k_p (~2e-4 s) is long beside dt, as in the paper
// case (PHYSICS §8); the load then builds up within ~0.03 s.
Scenario free_layer_scenario(double dt) {
  Scenario s = piston_scenario(4.4e10);
  const double r = 5e-5;
  s.width = 4 * 1.005e-4;
  s.material.youngs_modulus = 1e9;
  validation::sync_material(s);
  s.piston_pressure = 100;
  s.piston_start = 3 * 2 * r;
  s.dt_value = dt;
  return s;
}

System free_layer(double dt) {
  const Scenario s = free_layer_scenario(dt);
  return build_system(s, lattice(5e-5, 4, 3, 1.005e-4, 0.0));
}

void run_to(System& sys, double t) {
  while (sys.time() < t - 0.5 * sys.dt()) sys.step();
}

TEST(Piston, V13FreeLayerStopsThePistonAndCarriesItsPressure) {
  System sys = free_layer(2e-7);
  run_to(sys, 0.06);
  const walls::PistonState& p = sys.piston();
  const double area = sys.piston_area();
  ASSERT_GT(p.contacts, 0);
  EXPECT_NEAR(p.particle_force / area / 100.0, 1.0, 5e-3);        // P_part -> P_press
  EXPECT_LT(std::abs(p.velocity), 1e-3 * 100 / (1e-3 * 4.4e10));  // stopped: < 1e-3 of the free speed
  double weights = 0;
  const Scenario s = free_layer_scenario(2e-7);
  for (std::size_t i = 0; i < sys.particles().size(); ++i) weights += validation::buoyant_weight(s, 5e-5);
  const ContactSummary c = sys.contact_summary();
  EXPECT_NEAR(c.floor_force / (area * 100.0 + weights), 1.0, 5e-3);
  EXPECT_LT(c.max_overlap_ratio, 1e-3);
}

TEST(Piston, V13HalvingTheStepChangesThePistonPathBelowOnePerMille) {
  System coarse = free_layer(2e-7), fine = free_layer(1e-7);
  const double z0 = coarse.piston().position;
  for (double t : {2e-3, 5e-3, 1e-2, 2e-2}) {
    run_to(coarse, t);
    run_to(fine, t);
    const double travelled = z0 - fine.piston().position;  // the compression of the block
    ASSERT_GT(travelled, 1e-9);
    EXPECT_LT(std::abs(coarse.piston().position - fine.piston().position) / travelled, 1e-3) << "t = " << t;
  }
}

TEST(Piston, MassivePistonTendsToTheDarcySpeed) {
  Scenario s = piston_scenario(4.4e11);
  s.piston_mode = "massive";
  s.piston_mass = 0.44;  // tau = M / (mu0 R_m S) = 1e-3 s
  const double tau = 0.44 / (1e-3 * 4.4e11 * s.width * s.width);
  s.dt_value = tau / 1000;
  System sys = build_system(s, Particles{});
  const double v_inf = -1e6 / (1e-3 * 4.4e11);
  run_to(sys, tau);
  EXPECT_NEAR(sys.piston().velocity / v_inf, 1 - std::exp(-1.0), 2e-3);  // implicit Euler: O(dt / tau)
  run_to(sys, 20 * tau);
  EXPECT_NEAR(sys.piston().velocity / v_inf, 1.0, 1e-6);
}

}  // namespace
}  // namespace sedem
