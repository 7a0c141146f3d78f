// Pair list (neighbor::PairListBuilder) against brute force O(N^2), in walled and periodic boxes, and the
// carry-over of contact history across rebuilds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "core/particles.hpp"
#include "core/random.hpp"
#include "neighbor/pair_list.hpp"
#include "physics/contact/contact_history.hpp"

namespace sedem::neighbor {
namespace {

constexpr double kR = 5e-5;  // reference radius [m]

// n polydisperse particles (radii uniform in [0.5, 2] kR), uniform in the box; overlaps allowed.
Particles random_particles(std::size_t n, double width, double height, bool periodic, std::uint64_t seed) {
  Rng rng(seed);
  Particles p;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = rng.uniform(0.5 * kR, 2 * kR);
    p.radius[i] = r;
    p.x[i] = periodic ? rng.uniform(0, width) : rng.uniform(r, width - r);
    p.y[i] = periodic ? rng.uniform(0, width) : rng.uniform(r, width - r);
    p.z[i] = rng.uniform(r, height);
    p.id[i] = static_cast<std::int64_t>(i);
  }
  return p;
}

double max_radius(const Particles& p) { return *std::max_element(p.radius.begin(), p.radius.end()); }

// Row i of the brute-force list: every j != i with |x_i - x_j| < r_i + r_j + skin (minimum image), ascending.
std::vector<std::vector<std::uint32_t>> brute_force(const Particles& p, const Box& box, double skin) {
  const std::size_t n = p.size();
  std::vector<std::vector<std::uint32_t>> rows(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const double dx = wrap_delta(p.x[i] - p.x[j], box), dy = wrap_delta(p.y[i] - p.y[j], box), dz = p.z[i] - p.z[j];
      const double cut = p.radius[i] + p.radius[j] + skin;
      if (dx * dx + dy * dy + dz * dz < cut * cut) rows[i].push_back(static_cast<std::uint32_t>(j));
    }
  return rows;
}

// Compares the list with brute force; returns the number of pairs (i < j) that cross a periodic side.
std::size_t expect_matches_brute_force(const Particles& p, const Box& box, double skin) {
  PairListBuilder builder;
  PairList list;
  builder.build(p, box, skin, max_radius(p), list);
  const auto rows = brute_force(p, box, skin);
  const std::size_t n = p.size();
  EXPECT_EQ(list.offsets.size(), n + 1);
  EXPECT_EQ(list.offsets.front(), 0u);
  EXPECT_EQ(list.entries(), list.offsets.back());
  EXPECT_EQ(list.pair_count * 2, list.entries());
  EXPECT_EQ(builder.carried().size(), list.pair_count);
  // The pairs numbered in list order at their lower-id row; the other row's entry has the same number.
  std::uint32_t next = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
      const std::uint32_t j = list.neighbors[k];
      EXPECT_EQ(list.lower(i, k), j < i) << "row " << i << " entry " << k;
      if (j > i) {
        EXPECT_EQ(list.slot[k], next++) << "row " << i;
      }
    }
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = list.offsets[i]; k < list.upper[i]; ++k) {
      const std::uint32_t j = list.neighbors[k];
      const std::uint32_t* row = list.neighbors.data();
      const auto* at = std::find(row + list.offsets[j], row + list.offsets[j + 1], i);
      EXPECT_EQ(list.slot[k], list.slot[at - list.neighbors.data()]) << "pair " << j << "-" << i;
    }
  std::size_t pairs = 0, crossing = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::vector<std::uint32_t> row(list.neighbors.begin() + list.offsets[i],
                                         list.neighbors.begin() + list.offsets[i + 1]);
    EXPECT_TRUE(std::is_sorted(row.begin(), row.end()) && std::adjacent_find(row.begin(), row.end()) == row.end())
        << "row " << i << " must be strictly ascending";
    EXPECT_EQ(row, rows[i]) << "row " << i;  // same set: each close pair in both rows (symmetry), no far pair
    for (std::uint32_t j : row) {
      if (j <= i) continue;
      ++pairs;
      if (std::abs(p.x[i] - p.x[j]) > 0.5 * box.width || std::abs(p.y[i] - p.y[j]) > 0.5 * box.width) ++crossing;
    }
  }
  EXPECT_GT(pairs, n / 2) << "the configuration must be dense enough to test anything";
  return crossing;
}

TEST(PairList, MatchesBruteForceInWalledBox) {
  const Box box{1e-3, false};
  for (std::uint64_t seed : {1, 2}) {
    const Particles p = random_particles(1500, box.width, 2e-3, false, seed);
    EXPECT_EQ(expect_matches_brute_force(p, box, 0.4 * kR), 0u) << "no wrapping with walls";
  }
}

TEST(PairList, MatchesBruteForceInPeriodicBox) {
  const Box box{1e-3, true};
  for (std::uint64_t seed : {3, 4}) {
    const Particles p = random_particles(1500, box.width, 2e-3, true, seed);
    EXPECT_GT(expect_matches_brute_force(p, box, 0.4 * kR), 10u) << "pairs across the periodic sides must be found";
  }
}

// Boxes only 2 and 3 cells wide (cell = 2 r_max + skin): the 3-cell stencil wraps onto itself, and every
// particle's neighbours include images across both sides.
TEST(PairList, MatchesBruteForceInNarrowPeriodicBoxes) {
  const double skin = 0.4 * kR;
  for (double cells : {2.5, 3.2}) {
    Particles p = random_particles(400, 1.0, 4e-3, true, 5);  // width fixed below, once r_max is known
    const double cell = 2 * max_radius(p) + skin;
    const Box box{cells * cell, true};
    Rng rng(6);
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.x[i] = rng.uniform(0, box.width);
      p.y[i] = rng.uniform(0, box.width);
    }
    EXPECT_GT(expect_matches_brute_force(p, box, skin), 10u) << cells << " cells wide";
  }
}

// History: pairs that survive a rebuild keep xi and the L/U state, new pairs start empty, and a pair that left
// the list does not get its old history back when it returns.
TEST(PairList, CarriesHistoryOfSurvivingPairsOnly) {
  const Box box{1e-3, true};
  const double skin = 0.4 * kR;
  const Particles a = random_particles(1000, box.width, 2e-3, true, 7);
  Particles b = a;
  Rng rng(8);
  for (std::size_t i = 0; i < b.size(); ++i) {  // moves of about the skin: many pairs leave, many enter
    b.x[i] = std::fmod(b.x[i] + rng.uniform(-skin, skin) + box.width, box.width);
    b.y[i] = std::fmod(b.y[i] + rng.uniform(-skin, skin) + box.width, box.width);
    b.z[i] += rng.uniform(-skin, skin);
  }
  PairListBuilder builder;
  PairList list;
  auto tag = [](std::uint32_t i, std::uint32_t j) { return 1e4 * i + j; };
  auto entries = [](const PairList& l) {  // each pair (lower slot, higher slot) and its number
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> m;
    for (std::uint32_t i = 0; i + 1 < l.offsets.size(); ++i)
      for (std::uint32_t k = l.upper[i]; k < l.offsets[i + 1]; ++k) m[{i, l.neighbors[k]}] = l.slot[k];
    return m;
  };

  // The engine's carry-over at a build: the new history takes each surviving pair's of the old one.
  physics::ContactHistory history;
  auto rebuild = [&](const Particles& at) {
    const physics::ContactHistory old = history;
    builder.build(at, box, skin, max_radius(at), list);
    history.assign(list.pair_count);
    history.carry(old, builder.carried(), PairListBuilder::kNone);
  };
  rebuild(a);
  for (const auto& [ij, k] : entries(list)) {
    const auto [i, j] = ij;
    history.xi_x[k] = tag(i, j);
    history.xi_y[k] = -tag(i, j);
    history.xi_z[k] = 0.5;
    history.unloading[k] = static_cast<std::uint8_t>((i + j) % 2);
  }
  const auto in_a = entries(list);

  rebuild(b);
  const auto in_b = entries(list);
  std::size_t kept = 0, fresh = 0;
  for (const auto& [ij, k] : in_b) {
    const auto [i, j] = ij;
    if (in_a.count(ij)) {
      ++kept;
      EXPECT_EQ(history.xi_x[k], tag(i, j));
      EXPECT_EQ(history.xi_y[k], -tag(i, j));
      EXPECT_EQ(history.xi_z[k], 0.5);
      EXPECT_EQ(history.unloading[k], (i + j) % 2);
    } else {
      ++fresh;
      EXPECT_EQ(history.xi_x[k], 0.0);
      EXPECT_EQ(history.xi_y[k], 0.0);
      EXPECT_EQ(history.xi_z[k], 0.0);
      EXPECT_EQ(history.unloading[k], 0);
    }
  }
  EXPECT_GT(kept, 100u);
  EXPECT_GT(fresh, 100u);

  rebuild(a);  // back to the first positions
  std::size_t returned = 0;
  for (const auto& [ij, k] : entries(list)) {
    const auto [i, j] = ij;
    if (in_b.count(ij)) {
      EXPECT_EQ(history.xi_x[k], tag(i, j)) << "kept through both rebuilds";
    } else {
      ++returned;
      EXPECT_EQ(history.xi_x[k], 0.0) << "pair " << i << "-" << j << " left the list: its history is gone";
      EXPECT_EQ(history.unloading[k], 0);
    }
  }
  EXPECT_GT(returned, 100u);
}

}  // namespace
}  // namespace sedem::neighbor
