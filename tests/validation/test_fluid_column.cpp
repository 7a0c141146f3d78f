// The column coupling (fluid.coupling = "column", MODEL.md §17) against its analytic limits: the hindered settling of
// a uniform suspension (the correlation's balance, Richardson–Zaki), the dilute limit (Stokes), a fixed bed under an
// imposed flow (the correlation's pressure drop, drag sum = S dp), the piston's Darcy law through a fixed bed, the
// same results for every thread count, and a resume from a checkpoint bit for bit.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <vector>

#include "integrate/system.hpp"
#include "io/checkpoint.hpp"
#include "parallel/for_each.hpp"
#include "parallel/team.hpp"
#include "physics/body/dense_drag.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"
#include "random_placement.hpp"

namespace sedem {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 5e-5;  // particle radius [m]

Scenario column_scenario(double viscosity, const std::string& correlation, double slab) {
  Scenario s = validation::base_scenario(kR);
  s.fluid_coupling = "column";
  s.drag_correlation = correlation;
  s.slab_height = slab;
  s.viscosity = viscosity;
  s.dt_mode = "fixed";
  s.dt_value = 1e-6;
  return s;
}

// A simple-cubic block of nx x nx columns and nz layers at spacing a, its lowest layer's centre at z0 + a/2: every
// slab [k a, (k+1) a) that the block covers holds one full period, so its solid fraction is (pi/6)(d/a)^3 exactly.
Particles lattice(int nx, int nz, double a, double z0) {
  std::vector<std::array<double, 3>> at;
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < nx; ++j) at.push_back({(i + 0.5) * a, (j + 0.5) * a, z0 + (k + 0.5) * a});
  return validation::make_particles(at, kR);
}

double spacing_for(double phi) { return 2 * kR * std::cbrt(kPi / (6 * phi)); }

// The correlation's hindered settling speed: with zero net flux the superficial slip is the particle's velocity v,
// and the drag balances the weight less the suspension's pressure gradient, 3 pi mu d v F(phi, Re) = (1 - phi) w_b:
// v = v_St (1 - phi) / F(phi, rho_f d v / mu), by fixed-point iteration.
double hindered_speed(const Scenario& s, physics::DragCorrelation c, double phi) {
  const double v_st = 2 * kR * kR * (s.material.density - s.fluid_density) * s.g / (9 * s.viscosity);
  double v = v_st;
  for (int k = 0; k < 200; ++k) v = v_st * (1 - phi) / physics::drag_factor(c, phi, s.fluid_density * 2 * kR * v / s.viscosity);
  return v;
}

// The mean vertical velocity of the block's middle layers (their slabs are full periods throughout: the layers at the
// block's ends see partial slabs and settle at their own speed).
double middle_velocity(const System& sys, int nx, int nz) {
  const Particles& p = sys.particles();
  double sum = 0;
  int count = 0;
  for (int k = nz / 3; k < nz - nz / 3; ++k)
    for (int q = 0; q < nx * nx; ++q) {
      sum += p.vz[static_cast<std::size_t>(k * nx * nx + q)];
      ++count;
    }
  return sum / count;
}

struct Settled {
  double measured, expected, phi;
};

// A block of the given solid fraction settling in a closed column, lifted 3 spacings above the floor so that it
// lands on nothing within 15 relaxation times.
Settled settle_block(double phi, const std::string& correlation, double viscosity) {
  const double a = spacing_for(phi);
  const int nx = 4, nz = 12;
  Scenario s = column_scenario(viscosity, correlation, a);
  s.width = nx * a;
  s.height = (nz + 6) * a;
  System sys = build_system(s, lattice(nx, nz, a, 3 * a));
  const double tau = sys.fluid_column()->tau_min();
  sys.set_fixed_dt(tau / 50);
  while (sys.time() < 15 * tau) sys.step();
  const auto c = correlation == "di-felice" ? physics::DragCorrelation::kDiFelice : physics::DragCorrelation::kBeetstra;
  EXPECT_NEAR(sys.fluid_column()->solid_fraction()[6], phi, 1e-12 * phi);  // an interior slab: one full period
  return {-middle_velocity(sys, nx, nz), hindered_speed(s, c, phi), phi};
}

TEST(FluidColumn, HinderedSettlingFollowsTheCorrelation) {
  // The coupling reproduces the correlation's balance (continuity's return flow, the pressure gradient's share of the
  // weight) within 1e-3: after 15 relaxation times the transient is e^-15, and the terminal speed of the velocity
  // Verlet step with the drag at the half-step velocity is exact.
  for (const char* correlation : {"beetstra", "di-felice"})
    for (double phi : {0.05, 0.1, 0.2, 0.3}) {
      const Settled r = settle_block(phi, correlation, 5e-3);
      std::printf("%-9s phi = %.2f: v = %.6e m/s, the correlation's %.6e m/s (ratio - 1 = %.2e)\n", correlation, phi,
                  r.measured, r.expected, r.measured / r.expected - 1);
      EXPECT_NEAR(r.measured / r.expected, 1.0, 1e-3) << correlation << " phi = " << phi;
    }
}

TEST(FluidColumn, DiFeliceSettlesAtRichardsonZakiWithinItsScatter) {
  // Richardson–Zaki: v / v_t = (1 - phi)^n, n = 4.65 at Re_t < 0.2 (here Re_t = 0.03 at mu0 = 5e-3 Pa s); the
  // reported exponents scatter by +-0.2 (4.65 to 5.1), +-7 % of v at phi = 0.3: that is the tolerance. v_t is the
  // correlation's own single-particle speed (phi = 0).
  const Scenario s = column_scenario(5e-3, "di-felice", 3e-4);
  const double v_t = hindered_speed(s, physics::DragCorrelation::kDiFelice, 0.0);
  const double re_t = s.fluid_density * 2 * kR * v_t / s.viscosity;
  ASSERT_LT(re_t, 0.2);
  const double n = physics::richardson_zaki_exponent(re_t);
  for (double phi : {0.05, 0.1, 0.2, 0.3}) {
    const Settled r = settle_block(phi, "di-felice", 5e-3);
    const double rz = physics::richardson_zaki(phi, n);
    std::printf("di-felice phi = %.2f: v/v_t = %.4f, Richardson-Zaki (n = %.2f) %.4f (ratio - 1 = %+.3f)\n", phi,
                r.measured / v_t, n, rz, r.measured / v_t / rz - 1);
    EXPECT_NEAR(r.measured / v_t / rz, 1.0, 0.07) << "phi = " << phi << ": v/v_t = " << r.measured / v_t
                                                  << ", Richardson-Zaki " << rz;
  }
}

TEST(FluidColumn, DiluteLimitIsStokes) {
  // One particle in a 20 mm wide column (slab solid fraction 4e-6) at Re = 8e-3: Beetstra's F = 1 + 1.5 sqrt(phi) +
  // O(phi, Re) = 1.003, so the speed is Stokes' 2 r^2 drho g / (9 mu0) within 1 %.
  Scenario s = column_scenario(1e-2, "beetstra", 3e-4);
  s.width = 2e-2;
  System sys = build_system(s, validation::make_particles({{{1e-2, 1e-2, 5e-3}}}, kR));
  const double tau = sys.fluid_column()->tau_min();
  sys.set_fixed_dt(tau / 50);
  while (sys.time() < 15 * tau) sys.step();
  const double v_st = 2 * kR * kR * (s.material.density - s.fluid_density) * s.g / (9 * s.viscosity);
  EXPECT_NEAR(-sys.particles().vz[0] / v_st, 1.0, 1e-2);
  EXPECT_GT(-sys.particles().vz[0] / v_st, 0.99);
}

// A fixed simple-cubic bed from the floor (layers of spacing a = 1.1 d, phi = 0.3934) under the net upward flux J.
struct FixedBed {
  Scenario s;
  System sys;
  double phi, height;
};
FixedBed fixed_bed(double flux, const std::string& correlation) {
  const double a = 1.1 * 2 * kR;
  const int nx = 4, nz = 10;
  Scenario s = column_scenario(1e-3, correlation, a);
  s.width = nx * a;
  s.fluid_velocity_z = flux;
  System sys = build_system(s, lattice(nx, nz, a, 0.0));
  sys.set_frozen(true);
  return {s, std::move(sys), kPi / 6 * std::pow(2 * kR / a, 3), nz * a};
}

TEST(FluidColumn, FixedBedHasTheCorrelationsPressureDrop) {
  // -dp'/dz = n F_d / (1 - phi) = 18 mu0 phi J F(phi, rho_f d J / mu0) / (d^2 (1 - phi)) through a bed at rest, over
  // its height H (the slabs hold full periods of the lattice). Required within 1 %; the slab sums give it to round-off
  // (1e-9 asserted). The fluid's force on the particles, drag and pressure, sums to S dp (required 0.1 %, 1e-9
  // asserted), and the force pass adds it to the buoyant weights.
  for (const char* correlation : {"beetstra", "di-felice"})
    for (double flux : {1e-3, -2e-3, 5e-2}) {
      FixedBed b = fixed_bed(flux, correlation);
      for (int k = 0; k < 3; ++k) b.sys.step();
      const FluidColumn& c = *b.sys.fluid_column();
      const double d = 2 * kR, mu = b.s.viscosity;
      const auto corr =
          std::string(correlation) == "di-felice" ? physics::DragCorrelation::kDiFelice : physics::DragCorrelation::kBeetstra;
      const double f = physics::drag_factor(corr, b.phi, b.s.fluid_density * d * std::abs(flux) / mu);
      const double drop = 18 * mu * b.phi * flux * f / (d * d * (1 - b.phi)) * b.height;  // p'(0) - p'(H) [Pa]
      EXPECT_NEAR(-c.pressure_difference() / drop, 1.0, 1e-9) << correlation << " J = " << flux;
      const double area = b.s.width * b.s.width;
      EXPECT_NEAR(c.total_force_z() / (area * drop), 1.0, 1e-9) << correlation << " J = " << flux;
      double pass = 0;  // what the force pass summed beyond the buoyant weights
      const double w_b = validation::buoyant_weight(b.s, kR);
      for (std::size_t i = 0; i < b.sys.particles().size(); ++i) pass += b.sys.particles().fz[i] + w_b;
      EXPECT_NEAR(pass / (area * drop), 1.0, 1e-9) << correlation << " J = " << flux;
      // The pressure is linear through the bed: half the drop at mid-height.
      EXPECT_NEAR(-c.pressure_at(0.5 * b.height) / drop, 0.5, 1e-9);
    }
}

TEST(FluidColumn, BeetstraBedIsCarmanKozenyAtLowReynolds) {
  // The bed's resistance against Carman–Kozeny's 180 phi^2 / ((1 - phi)^3 d^2) (Beetstra's first term): the second
  // term adds (1 - phi)^4 (1 + 1.5 sqrt(phi)) / (10 phi) = 6.7 % at phi = 0.393 (Re = 1e-3 adds 1e-5).
  FixedBed b = fixed_bed(1e-5, "beetstra");
  b.sys.step();
  const double d = 2 * kR, phi = b.phi;
  const double carman = 180 * phi * phi / (std::pow(1 - phi, 3) * d * d) * b.s.viscosity * 1e-5 * b.height;
  const double extra = std::pow(1 - phi, 4) * (1 + 1.5 * std::sqrt(phi)) / (10 * phi);
  EXPECT_NEAR(-b.sys.fluid_column()->pressure_difference() / carman, 1 + extra, 1e-4);
}

TEST(FluidColumn, PistonThroughAFixedBedFollowsDarcyWithTheColumnsResistance) {
  // The frozen bed under a piston far above it, R_m = 1e6 1/m (R_col = 1.5e7): v_p = -(P_press - P0) / (mu0 (R_m + R_col)), with
  // R_col = 18 phi F H / (d^2 (1 - phi)) of the bed at the filtrate's Reynolds number (lagged one step: converged
  // after a few), within 1e-6. The filter's drop mu0 R_m |v_p| plus the bed's make up P_press.
  const double a = 1.1 * 2 * kR;
  Scenario s = column_scenario(1e-3, "beetstra", a);
  s.width = 4 * a;
  s.piston_mode = "darcy";
  s.piston_pressure = 50;
  s.outlet_pressure = 0;
  s.filter_resistance = 1e6;
  s.piston_start = 5e-3;
  s.piston_friction = 0;
  System sys = build_system(s, lattice(4, 10, a, 0.0));
  sys.set_frozen(true);
  sys.set_fixed_dt(1e-7);
  for (int k = 0; k < 20; ++k) sys.step();
  const double phi = kPi / 6 * std::pow(2 * kR / a, 3), d = 2 * kR, h = 10 * a;
  const double v = sys.piston().velocity;
  const double f = physics::beetstra_drag_factor(phi, s.fluid_density * d * std::abs(v) / s.viscosity);
  const double r_col = 18 * phi * f * h / (d * d * (1 - phi));
  EXPECT_NEAR(sys.piston().column_resistance / r_col, 1.0, 1e-6);
  EXPECT_NEAR(v / (-50 / (s.viscosity * (1e6 + r_col))), 1.0, 1e-6);
  const double bed = sys.fluid_column()->pressure_difference(), filter = -s.viscosity * 1e6 * v;
  EXPECT_NEAR((bed + filter) / 50, 1.0, 1e-6);
  EXPECT_GT(bed, 0.5 * 50);  // the bed, not the filter, carries most of the drop here
}

TEST(FluidColumn, ASuspensionCarriedByTheFiltrateAddsNoResistance) {
  // A neutrally buoyant block (phi = 0.2) under the piston, above the filter: once the particles move with the
  // filtrate their drag vanishes, and the column's R_col (2 % of R_m here) is offset by A exactly, so the piston
  // moves at the free speed -(P_press - P0) / (mu0 R_m) of V12, the particles with it (J = v_p, u_f = v), and the
  // column carries no pressure difference. Within 1e-6 after 20 relaxation times.
  const double a = spacing_for(0.2);
  const int nx = 4, nz = 8;
  Scenario s = column_scenario(1e-3, "beetstra", a);
  s.width = nx * a;
  s.fluid_density = s.material.density;
  s.piston_mode = "darcy";
  s.piston_pressure = 100;
  s.outlet_pressure = 0;
  s.filter_resistance = 1e8;
  s.piston_start = (nz + 6) * a;
  s.piston_friction = 0;
  System sys = build_system(s, lattice(nx, nz, a, 3 * a));
  const double tau = sys.fluid_column()->tau_min();
  sys.set_fixed_dt(tau / 50);
  while (sys.time() < 20 * tau) sys.step();
  const double free = -100 / (s.viscosity * 1e8);
  ASSERT_GT(sys.piston().column_resistance, 0.01 * 1e8);
  EXPECT_NEAR(sys.piston().velocity / free, 1.0, 1e-6);
  EXPECT_NEAR(middle_velocity(sys, nx, nz) / free, 1.0, 1e-6);
  EXPECT_LT(std::abs(sys.fluid_column()->pressure_difference()), 1e-6 * 100);
}

// A small closed column (1 mm wide, 3 mm high) with E softened to 1e7 Pa for a large adaptive time step.
Scenario small_column() {
  Scenario s = column_scenario(1e-3, "beetstra", 3e-4);
  s.width = 1e-3;
  s.height = 3e-3;
  s.material.youngs_modulus = 1e7;
  validation::sync_material(s);
  s.dt_mode = "adaptive";
  return s;
}

// A random suspension of 300 particles in a small closed column (E softened to 1e7 Pa for a large time step), stirred
// at up to 1 cm/s: collisions, the floor, slabs with partial particles.
System random_suspension() {
  Scenario s = small_column();
  test::Lcg rng{12345};
  const double side = 1e-3 - 2 * kR;
  const auto at = test::place_apart(rng, 300, {kR, kR, kR}, {side, side, side}, 4.4 * kR * kR);
  Particles p = validation::make_particles(at, kR);
  for (std::size_t i = 0; i < p.size(); ++i) {  // stirred: collisions from the first steps
    p.vx[i] = 0.02 * (rng.uniform() - 0.5);
    p.vy[i] = 0.02 * (rng.uniform() - 0.5);
    p.vz[i] = 0.02 * (rng.uniform() - 0.5);
  }
  return build_system(s, std::move(p));
}

TEST(FluidColumn, SameResultsForEveryThreadCount) {
  // The loops split 300 particles only when told to (they run serially below serial_below() iterations).
  const int before = parallel::threads();
  const std::size_t serial_before = parallel::serial_below();
  parallel::set_serial_below(16);
  std::vector<Particles> runs;
  for (int threads : {1, 2}) {
    parallel::set_threads(threads);
    System sys = random_suspension();
    std::int64_t touched = 0;  // contacts seen along the way (collisions rebound: B = 0.9, no adhesion)
    for (int k = 0; k < 1500; ++k) {
      sys.step();
      if (k % 10 == 0) touched += sys.contact_summary().pair_contacts + sys.contact_summary().wall_contacts;
    }
    ASSERT_GT(touched, 0);
    runs.push_back(sys.particles());
  }
  parallel::set_threads(before);
  parallel::set_serial_below(serial_before);
  for (std::size_t i = 0; i < runs[0].size(); ++i) {
    ASSERT_EQ(runs[0].z[i], runs[1].z[i]) << i;
    ASSERT_EQ(runs[0].vz[i], runs[1].vz[i]) << i;
    ASSERT_EQ(runs[0].fz[i], runs[1].fz[i]) << i;
  }
}

TEST(FluidColumn, ResumesFromACheckpointBitForBit) {
  // Under a piston (the column's R_col and offset are part of its law): 600 steps straight, or 300, a checkpoint
  // written and read, a new System restored from it, and 300 more.
  Scenario s = small_column();
  s.piston_mode = "darcy";
  s.piston_pressure = 20;
  s.filter_resistance = 1e8;
  s.piston_start = 1.5e-3;
  s.piston_friction = 0.1;
  const Particles initial = random_suspension().particles();
  std::vector<std::array<double, 3>> at;
  for (std::size_t i = 0; i < initial.size(); ++i)
    if (initial.z[i] + kR < 1.4e-3) at.push_back({initial.x[i], initial.y[i], initial.z[i]});
  System straight = build_system(s, validation::make_particles(at, kR));
  for (int k = 0; k < 600; ++k) straight.step();

  System first = build_system(s, validation::make_particles(at, kR));
  for (int k = 0; k < 300; ++k) first.step();
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "sedem_column_resume.h5";
  std::filesystem::remove(file);
  io::write_checkpoint(file, "", io::RunProgress{}, first.state());
  const io::Checkpoint c = io::read_checkpoint(file);
  std::filesystem::remove(file);
  EXPECT_TRUE(c.system.fluid_column);
  EXPECT_EQ(c.system.piston.column_pressure, first.piston().column_pressure);
  System second = build_system(s, validation::make_particles(at, kR));
  second.restore(c.system);
  for (int k = 0; k < 300; ++k) second.step();
  ASSERT_EQ(straight.steps(), second.steps());
  EXPECT_EQ(straight.piston().position, second.piston().position);
  EXPECT_NE(straight.piston().position, 1.5e-3);
  for (std::size_t i = 0; i < straight.particles().size(); ++i) {
    ASSERT_EQ(straight.particles().z[i], second.particles().z[i]) << i;
    ASSERT_EQ(straight.particles().vz[i], second.particles().vz[i]) << i;
  }
}

}  // namespace
}  // namespace sedem
