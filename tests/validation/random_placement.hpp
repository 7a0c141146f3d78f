// Test helper: random, non-overlapping starting positions that are the same on every machine and compiler (for the
// setups whose tolerances rest on one particular packing: the fluidization bed, the stirred column).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sedem::test {

// A 64-bit linear congruential generator (Knuth's MMIX constants); uniform() is in [0, 1) with 53 bits.
struct Lcg {
  std::uint64_t state;
  double uniform() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  }
};

// `count` centres: each drawn at lo + u span on each axis (x, y, z in that order) and kept when its squared distance
// to every centre kept before exceeds min_distance2 (minimum image in x and y over `period` when it is > 0).
inline std::vector<std::array<double, 3>> place_apart(Lcg& rng, std::size_t count, const std::array<double, 3>& lo,
                                                      const std::array<double, 3>& span, double min_distance2,
                                                      double period = 0) {
  std::vector<std::array<double, 3>> at;
  while (at.size() < count) {
    const double x = lo[0] + rng.uniform() * span[0];
    const double y = lo[1] + rng.uniform() * span[1];
    const double z = lo[2] + rng.uniform() * span[2];
    bool free = true;
    for (const auto& o : at) {
      double dx = std::abs(x - o[0]), dy = std::abs(y - o[1]);
      if (period > 0) {
        dx = std::min(dx, period - dx);
        dy = std::min(dy, period - dy);
      }
      const double dz = z - o[2];
      if (!(dx * dx + dy * dy + dz * dz > min_distance2)) {
        free = false;
        break;
      }
    }
    if (free) at.push_back({x, y, z});
  }
  return at;
}

}  // namespace sedem::test
