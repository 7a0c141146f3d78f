// Verlet pair list in CSR form, built from a linked-cell grid, with the contact history held beside each
// entry. The list is "full": pair (i, j) appears in row i and in row j, and each entry knows its mirror, so a
// force kernel can evaluate each pair once (from its lower index) and every particle then gathers its forces in
// its own row order: results do not depend on the thread count.
#pragma once
#include <cstdint>
#include <vector>

#include "core/particles.hpp"

namespace sedem::neighbor {

// Lateral geometry of the box: [0, W]^2, walls or periodic in x and y; z is open above the floor.
struct Box {
  double width = 0;       // W [m]
  bool periodic = false;  // lateral periodic boundaries instead of side walls
};

// Minimum-image separation along a periodic lateral axis (identity for walls).
inline double wrap_delta(double d, const Box& box) {
  if (!box.periodic) return d;
  const double half = 0.5 * box.width;
  return d > half ? d - box.width : (d < -half ? d + box.width : d);
}

struct PairList {
  std::vector<std::uint32_t> offsets;    // row i is [offsets[i], offsets[i+1]); size n+1
  std::vector<std::uint32_t> neighbors;  // j, ascending within each row
  std::vector<double> xi_x, xi_y, xi_z;  // tangential spring of the contact [m]
  std::vector<std::uint8_t> unloading;   // hysteresis state: 0 = L, 1 = U
  std::vector<std::uint32_t> mirror;     // entry of the same pair in row j (derived: not part of the state)
  std::vector<std::uint32_t> upper;      // first entry of row i with j > i (derived)
  std::size_t entries() const { return neighbors.size(); }
};

// Fills list.mirror and list.upper from offsets and neighbors (rows ascending, every pair present in both rows).
void link_mirrors(PairList& list);

// Builds the pair list of all pairs closer than r_i + r_j + skin. Keeps its grid and scratch between builds.
class PairListBuilder {
 public:
  // Rebuilds `list` for the current positions. History of pairs present before and after is carried over.
  void build(const Particles& p, const Box& box, double skin, double max_radius, PairList& list);

  std::int64_t builds() const { return builds_; }
  void set_builds(std::int64_t builds) { builds_ = builds; }  // when a run is resumed

 private:
  std::vector<std::uint32_t> cell_of_, cell_start_, cell_items_;
  PairList old_;
  std::int64_t builds_ = 0;
};

}  // namespace sedem::neighbor
