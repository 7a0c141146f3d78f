// Verlet pair list in CSR form, built from a linked-cell grid. The list is "full": pair (i, j) appears in row i and
// in row j, and each entry knows its mirror, so a force kernel can evaluate each pair once (from its lower index) and
// every particle then gathers its forces in its own row order: results do not depend on the thread count. The
// contact history lives beside the list, one entry per list entry (physics/contact/contact_history.hpp); a build
// says which entry of the previous list each new entry continues, so that the history can follow.
#pragma once
#include <cstdint>
#include <vector>

#include "core/box.hpp"
#include "core/particles.hpp"

namespace sedem::neighbor {

struct PairList {
  std::vector<std::uint32_t> offsets;    // row i is [offsets[i], offsets[i+1]); size n+1
  std::vector<std::uint32_t> neighbors;  // j, ascending within each row
  std::vector<std::uint32_t> mirror;     // entry of the same pair in row j (derived: not part of the state)
  std::vector<std::uint32_t> upper;      // first entry of row i with j > i (derived)
  // Per entry, the pair's index among the pairs (the upper entries, numbered in list order), for per-pair arrays
  // that both rows of a pair read (derived).
  std::vector<std::uint32_t> slot;
  std::size_t pair_count = 0;  // number of pairs (derived)
  std::size_t entries() const { return neighbors.size(); }
};

// Fills list.mirror, list.upper, list.slot and list.pair_count from offsets and neighbors (rows ascending, every pair
// present in both rows).
void link_mirrors(PairList& list);

// Builds the pair list of all pairs closer than r_i + r_j + skin. Keeps its cell grid between builds; the previous
// list only while it builds the next.
class PairListBuilder {
 public:
  // Rebuilds `list` for the current positions; afterwards carried()[k] is the entry of the previous `list` (the
  // one passed in) that holds the same pair as new entry k, or kNone (a new pair, or no previous list of n rows).
  void build(const Particles& p, const Box& box, double skin, double max_radius, PairList& list);
  static constexpr std::uint32_t kNone = 0xffffffffu;
  const std::vector<std::uint32_t>& carried() const { return carried_; }
  void release_carried() { carried_ = {}; }  // once the history has followed (memory)

  std::int64_t builds() const { return builds_; }
  void set_builds(std::int64_t builds) { builds_ = builds; }  // when a run is resumed

 private:
  std::vector<std::uint32_t> cell_of_, cell_start_, cell_items_;
  PairList old_;
  std::vector<std::uint32_t> carried_;
  std::int64_t builds_ = 0;
};

}  // namespace sedem::neighbor
