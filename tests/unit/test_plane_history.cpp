// The planes keep a contact history only for the particles near them (physics::PlaneHistory, refreshed by
// integrate/plane_contacts): the entries follow refreshes and permutations, a per-particle view round-trips, and in
// a running System every particle that touches a plane (the fixed ones, and a piston that comes down from farther
// than the refresh's margin) has its entry there at every step, while a settled bed keeps entries for few.
#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

#include "core/random.hpp"
#include "integrate/system.hpp"
#include "physics/contact/plane_history.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "validation/checks.hpp"
#include "walls/planes.hpp"

namespace sedem {
namespace {

using physics::ContactHistory;
using physics::PlaneHistory;

PlaneHistory plane_of(std::vector<std::uint32_t> slots, std::vector<double> xi) {
  PlaneHistory h;
  h.assign(true, true, false);
  ContactHistory scratch;
  h.set_particles(slots, scratch);
  for (std::size_t e = 0; e < xi.size(); ++e) h.history.xi_x[e] = xi[e];
  return h;
}

TEST(PlaneHistory, ARefreshKeepsTheEntriesOfTheParticlesThatStayNear) {
  PlaneHistory h = plane_of({2, 5, 9}, {0.2, 0.5, 0.9});
  std::vector<std::uint32_t> near = {1, 5, 9, 12};
  ContactHistory scratch;
  h.set_particles(near, scratch);
  ASSERT_EQ(h.size(), 4u);
  EXPECT_EQ(h.history.xi_x, (std::vector<double>{0.0, 0.5, 0.9, 0.0}));
  EXPECT_EQ(h.find(9), 2u);
  EXPECT_EQ(h.find(2), PlaneHistory::npos);
  EXPECT_EQ(h.value(&ContactHistory::xi_x, 5), 0.5);
  EXPECT_EQ(h.value(&ContactHistory::xi_x, 2), 0.0);                    // no entry: the initial state
  EXPECT_TRUE(h.history.xi_y.size() == 4 && h.history.roll_x.empty());  // the layout: spring, no rotation
}

TEST(PlaneHistory, EntriesFollowTheirParticlesToNewSlots) {
  PlaneHistory h = plane_of({0, 3}, {1.0, 3.0});
  h.permute({3, 2, 1, 0});  // new slot r is old slot 3 - r
  EXPECT_EQ(h.particle, (std::vector<std::uint32_t>{0, 3}));
  EXPECT_EQ(h.history.xi_x, (std::vector<double>{3.0, 1.0}));
  h.permute({1, 0, 2, 3});
  EXPECT_EQ(h.particle, (std::vector<std::uint32_t>{1, 3}));
  EXPECT_EQ(h.history.xi_x, (std::vector<double>{3.0, 1.0}));
}

TEST(PlaneHistory, APerParticleViewRoundTripsItsSetEntries) {
  PlaneHistory h = plane_of({1, 4, 6}, {0.0, 4.0, 0.0});
  h.history.unloading[2] = 1;  // slot 6: unloading, no spring
  const ContactHistory dense = h.dense(8);
  ASSERT_EQ(dense.size(), 8u);
  EXPECT_EQ(h.dense(&ContactHistory::xi_x, 8), (std::vector<double>{0, 0, 0, 0, 4.0, 0, 0, 0}));
  EXPECT_TRUE(h.dense(&ContactHistory::roll_x, 8).empty());  // a field the plane does not keep
  const PlaneHistory back = PlaneHistory::from_dense(dense, false);
  EXPECT_TRUE(back.present && back.spring);
  EXPECT_EQ(back.particle, (std::vector<std::uint32_t>{4, 6}));  // slot 1 held the initial state
  EXPECT_TRUE(back.fits(h, 8));
  EXPECT_FALSE(back.fits(h, 6));  // an entry beyond the slots
  PlaneHistory frictionless;
  frictionless.assign(true, false, false);
  EXPECT_FALSE(back.fits(frictionless, 8));
  EXPECT_TRUE(PlaneHistory{}.fits(frictionless, 8));  // nothing to give: fits any layout
}

// Fails the test at the first particle that touches a plane without an entry there.
void expect_every_plane_contact_has_an_entry(const System& sys, const std::string& what) {
  const Particles& p = sys.particles();
  const walls::Planes& planes = sys.model().planes;
  for (int q = 0; q < planes.active_count; ++q) {
    const int w = planes.active[q];
    const PlaneHistory& h = sys.plane_history(static_cast<Wall>(w));
    for (std::size_t i = 0; i < p.size(); ++i) {
      double dist, nx, ny, nz;
      walls::plane_geometry(p, i, static_cast<Wall>(w), sys.model().box, sys.piston().position, dist, nx, ny, nz);
      if (dist < p.radius[i])
        ASSERT_NE(h.find(i), PlaneHistory::npos)
            << what << ": particle " << i << " touches plane " << w << " at t = " << sys.time() << " s";
    }
  }
}

TEST(PlaneHistory, EveryParticleThatTouchesAWallHasItsEntry) {
  constexpr double r = 5e-5;
  Scenario s = validation::base_scenario(r);
  s.material.youngs_modulus = 1e7;
  s.material.friction = 0.3;
  validation::sync_material(s);
  s.bottom_friction = s.material.friction;
  s.species[0].count = 300;
  s.height = 300 * (4.0 / 3.0) * 3.14159265358979 * r * r * r / (0.3 * s.width * s.width);
  s.seed = 5;
  Particles start = build_particles(s);
  Rng rng(7);  // fast in every direction: the walls are hit between list builds
  for (std::size_t i = 0; i < start.size(); ++i) {
    start.vx[i] = 0.1 * rng.normal();
    start.vy[i] = 0.1 * rng.normal();
    start.vz[i] = 0.1 * rng.normal() - 0.05;
  }
  System sys = build_system(s, start);
  std::int64_t touched = 0;
  for (int k = 0; k < 3000; ++k) {
    sys.step();
    expect_every_plane_contact_has_an_entry(sys, "walls");
    if (HasFatalFailure()) return;
    touched += sys.contact_summary().wall_contacts;
  }
  EXPECT_GT(sys.neighbor_builds(), 5);
  EXPECT_GT(touched, 3000) << "the particles must meet the walls for the check to mean anything";
}

// A simple-cubic layer of 4 x 4 x 3 spheres of r = 50 um on the floor of a box 4 columns wide, fixed dt.
constexpr double kLayerR = 5e-5, kColumn = 1.005e-4;
Scenario layer_scenario() {
  Scenario s = validation::base_scenario(kLayerR);
  s.width = 4 * kColumn;
  s.material.youngs_modulus = 1e9;
  validation::sync_material(s);
  s.dt_mode = "fixed";
  s.dt_value = 1e-6;
  return s;
}
Particles layer() {
  std::vector<std::array<double, 3>> at;
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) at.push_back({(i + 0.5) * kColumn, (j + 0.5) * kColumn, kLayerR + k * 2 * kLayerR});
  return validation::make_particles(at, kLayerR);
}
// The scenario with a Darcy piston starting at z = start [m]: P = 100 Pa against R_m [1/m].
Scenario with_piston(Scenario s, double resistance, double start) {
  s.piston_mode = "darcy";
  s.piston_pressure = 100;
  s.outlet_pressure = 0;
  s.filter_resistance = resistance;
  s.piston_friction = s.material.friction;
  s.piston_start = start;
  return s;
}

TEST(PlaneHistory, APistonFromAfarFindsItsParticlesEntered) {
  // Free speed 2.3 mm/s against R_m = 4.4e7 1/m, from three skins above the layer's top: beyond the refresh's margin.
  const Scenario plain = layer_scenario();
  System sys = build_system(with_piston(plain, 4.4e7, 6 * kLayerR + 3 * plain.skin), layer());
  const std::int64_t builds = sys.neighbor_builds();
  for (int k = 0; k < 40000 && sys.piston().contacts == 0; ++k) {
    sys.step();
    expect_every_plane_contact_has_an_entry(sys, "piston");
    if (HasFatalFailure()) return;
  }
  ASSERT_GT(sys.piston().contacts, 0) << "the piston must reach the layer";
  for (int k = 0; k < 2000; ++k) {
    sys.step();
    expect_every_plane_contact_has_an_entry(sys, "piston, pressing");
    if (HasFatalFailure()) return;
  }
  EXPECT_EQ(sys.neighbor_builds(), builds) << "the piston's own refresh, not a list build, must find the layer";
  EXPECT_EQ(sys.piston().contacts, 16);
}

// A stage that brings a piston in finds the particles near it where the piston starts, before its first step.
TEST(PlaneHistory, APistonAStageBringsInKeepsItsNearParticlesFromTheStart) {
  const Scenario plain = layer_scenario();
  System sys = build_system(plain, layer());
  for (int k = 0; k < 10; ++k) sys.step();
  sys.reconfigure(system_config(with_piston(plain, 4.4e10, 6 * kLayerR - 1e-8)));  // on the top: touching at once
  EXPECT_EQ(sys.plane_history(kPiston).size(), 16u) << "the top layer is near the piston where it starts";
  for (int k = 0; k < 200; ++k) {
    sys.step();
    expect_every_plane_contact_has_an_entry(sys, "staged piston");
    if (HasFatalFailure()) return;
  }
  EXPECT_EQ(sys.piston().contacts, 16);
}

TEST(PlaneHistory, ASettledBedKeepsEntriesForItsOuterParticlesOnly) {
  constexpr double r = 5e-5;
  Scenario s = validation::base_scenario(r);
  s.species[0].count = 0;
  validation::sync_material(s);
  std::vector<std::array<double, 3>> at;  // 9 x 9 columns of 6 spheres, touching: a fifth at a side or the floor
  const double a = s.width / 9;
  for (int k = 0; k < 6; ++k)
    for (int i = 0; i < 9; ++i)
      for (int j = 0; j < 9; ++j) at.push_back({(i + 0.5) * a, (j + 0.5) * a, r + k * 2 * r});
  ASSERT_GE(a, 2 * r);
  System sys = build_system(s, validation::make_particles(at, r));
  for (int k = 0; k < 10; ++k) sys.step();
  std::size_t entries = 0, expected = 0;
  for (int w = 0; w < kWallCount; ++w) entries += sys.plane_history(static_cast<Wall>(w)).size();
  const Particles& p = sys.particles();
  for (std::size_t i = 0; i < p.size(); ++i)  // within r + 1.5 skin of a side or the floor
    for (double d : {p.x[i], s.width - p.x[i], p.y[i], s.width - p.y[i], p.z[i]}) expected += d < r + 1.5 * s.skin;
  EXPECT_EQ(entries, expected);
  EXPECT_LT(entries, p.size()) << "a history per particle and plane would be " << kWallCount << " per particle";
}

}  // namespace
}  // namespace sedem
