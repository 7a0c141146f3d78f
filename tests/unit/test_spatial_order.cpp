// The spatial order of a serial run (System::set_spatial_order): the particles sit in memory in the Morton order of
// the pair list's cells while the run steps, and every bit of the result is the one of the run in id order: the
// particles, the pair list with its history, the plane histories, the clock. Walls and periodic sides, translation
// only and rotating, with accessors in the middle (which put the arrays back in id order for a while).
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "core/random.hpp"
#include "integrate/system.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "validation/checks.hpp"

namespace sedem {
namespace {

constexpr double kR = 5e-5;  // [m]

// Whether a and b hold the same bits; if not, says where they first differ.
template <class T>
::testing::AssertionResult same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << "sizes " << a.size() << " and " << b.size();
  for (std::size_t k = 0; k < a.size(); ++k)
    if (std::memcmp(&a[k], &b[k], sizeof(T)) != 0)
      return ::testing::AssertionFailure() << "entry " << k << " of " << a.size() << ": " << +a[k] << " and " << +b[k];
  return ::testing::AssertionSuccess();
}

struct Snapshot {
  Particles particles;
  neighbor::PairList pairs;
  physics::ContactHistory history;
  std::vector<physics::ContactHistory> walls;
  double time = 0;
  std::int64_t builds = 0;
};

Snapshot take(const System& sys) {
  Snapshot out{sys.particles(), sys.pairs(), sys.pair_history(), {}, sys.time(), sys.neighbor_builds()};
  for (int w = 0; w < kWallCount; ++w) out.walls.push_back(sys.wall_history(static_cast<Wall>(w)));
  return out;
}

void expect_same(const Snapshot& a, const Snapshot& b, const std::string& what) {
  EXPECT_EQ(a.time, b.time) << what;
  EXPECT_EQ(a.builds, b.builds) << what;
  Particles::for_each_field([&](const char* name, auto field, unsigned) {
    EXPECT_TRUE(same_bits(a.particles.*field, b.particles.*field)) << what << ": particle field " << name;
  });
  EXPECT_TRUE(same_bits(a.pairs.offsets, b.pairs.offsets)) << what;
  EXPECT_TRUE(same_bits(a.pairs.neighbors, b.pairs.neighbors)) << what;
  physics::ContactHistory::for_each_field([&](const char* name, auto field, auto) {
    EXPECT_TRUE(same_bits(a.history.*field, b.history.*field)) << what << ": pair history " << name;
    for (int w = 0; w < kWallCount; ++w)
      EXPECT_TRUE(same_bits(a.walls[w].*field, b.walls[w].*field)) << what << ": plane " << w << " history " << name;
  });
}

// A settling, adhesive, frictional system with random velocities, adaptive dt and list rebuilds.
Scenario settling(bool periodic, bool rotation) {
  Scenario s = validation::base_scenario(kR);
  s.material.youngs_modulus = 1e7;
  s.material.adhesion = 0.05;
  s.material.friction = 0.3;
  if (rotation) {
    s.rotation = true;
    s.material.rolling_friction = 0.05;
    s.material.twisting_friction = 0.05;
  }
  for (auto& sp : s.species) sp.material = s.material;
  s.bottom_friction = s.material.friction;
  s.bottom_adhesion = s.material.adhesion;
  if (periodic) s.lateral = "periodic";
  s.species[0].count = 700;
  s.height = 700 * (4.0 / 3.0) * 3.14159265358979 * kR * kR * kR / (0.3 * s.width * s.width);
  s.skin = 0.05 * kR;
  s.seed = 11;
  return s;
}

Particles shaken(const Scenario& s) {
  Particles p = build_particles(s);
  Rng rng(3);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] = 0.05 * rng.normal();
    p.vy[i] = 0.05 * rng.normal();
    p.vz[i] = 0.05 * rng.normal() - 0.05;
  }
  return p;
}

TEST(SpatialOrder, ChangesNoBitOfTheRun) {
  for (const bool periodic : {false, true})
    for (const bool rotation : {false, true}) {
      const std::string what = std::string(periodic ? "periodic" : "walls") + (rotation ? ", rotating" : "");
      const Scenario s = settling(periodic, rotation);
      const Particles start = shaken(s);
      std::vector<Snapshot> middle, end;
      int steps_spatial = 0;
      for (const bool spatial : {false, true}) {
        System sys = build_system(s, start);
        sys.set_spatial_order(spatial);
        sys.refresh();  // the list built again, now in the order under test
        for (int k = 0; k < 300; ++k) {
          sys.step();
          steps_spatial += sys.spatially_ordered();
        }
        middle.push_back(take(sys));  // back in id order: the next 64 steps run so
        for (int k = 0; k < 300; ++k) {
          sys.step();
          steps_spatial += sys.spatially_ordered();
        }
        end.push_back(take(sys));
        EXPECT_GT(sys.neighbor_builds(), 3) << what << ": the lists must be rebuilt";
        EXPECT_GT(sys.contact_summary().pair_contacts, 20) << what << ": contacts must form";
      }
      EXPECT_GT(steps_spatial, 400) << what << ": the spatial run must step in the spatial order";
      expect_same(middle[0], middle[1], what + ", after 300 steps");
      expect_same(end[0], end[1], what + ", after 600 steps");
    }
}

// The force pass's two ways of storing pair forces (System::set_pair_storage): dense (every pair's force stored and
// read, the bed's path) and sparse (only the touching pairs', a suspension's) give every bit alike, on a system
// where both would be chosen in turn (a settling suspension forming a bed) and with periodic sides.
TEST(PairStorage, DenseAndSparseChangeNoBit) {
  for (const bool periodic : {false, true}) {
    const std::string what = periodic ? "periodic" : "walls";
    const Scenario s = settling(periodic, false);
    const Particles start = shaken(s);
    std::vector<Snapshot> end;
    for (const PairStorage storage : {PairStorage::kDense, PairStorage::kSparse, PairStorage::kAuto}) {
      System sys = build_system(s, start);
      sys.set_pair_storage(storage);
      for (int k = 0; k < 600; ++k) sys.step();
      end.push_back(take(sys));
      EXPECT_GT(sys.contact_summary().pair_contacts, 20) << what << ": contacts must form";
    }
    expect_same(end[0], end[1], what + ": dense against sparse");
    expect_same(end[0], end[2], what + ": dense against the default");
  }
}

}  // namespace
}  // namespace sedem
