// Verlet pair list in CSR form, built from a linked-cell grid. The list is "full": pair (i, j) appears in row i and
// in row j, and both entries know the pair's index (its slot), so a force kernel can evaluate each pair once (from
// its lower id) and every particle then gathers its forces in its own row order. Rows are in ascending particle id,
// not slot, so that neither the thread count nor the order of the particles in memory (System's spatial order)
// changes a result. The contact history lives beside the list, one entry per pair, as seen from the pair's lower-id
// particle (physics/contact/contact_history.hpp); a build says which pair of the previous list each new pair
// continues, so that the history can follow.
#pragma once
#include <cstdint>
#include <vector>

#include "core/box.hpp"
#include "core/particles.hpp"

namespace sedem::neighbor {

struct PairList {
  std::vector<std::uint32_t> offsets;    // row i is [offsets[i], offsets[i+1]); size n+1
  std::vector<std::uint32_t> neighbors;  // j, in ascending id within each row
  std::vector<std::uint32_t> upper;      // first entry of row i with id(j) > id(i) (derived)
  // Per entry, the pair's index among the pairs (the upper entries, numbered in list order), for the per-pair arrays
  // that both rows of a pair read: the forces of a pass, the contact history (derived).
  std::vector<std::uint32_t> slot;
  std::size_t pair_count = 0;  // number of pairs (derived)
  std::size_t entries() const { return neighbors.size(); }
  // Whether entry k of row i is the pair seen from its higher-id particle (the per-pair history is stored as the
  // lower-id particle sees it: an odd field reads negated from this side).
  bool lower(std::size_t i, std::uint32_t k) const { return k < upper[i]; }
};

// Fills list.upper, list.slot and list.pair_count from offsets and neighbors (rows in ascending id, every pair
// present in both rows). `id`: the particles' ids by slot; null: the slot is the id.
void link_pairs(PairList& list, const std::int64_t* id = nullptr);

// The list of the same pairs after the particles moved to other slots: new slot r is old slot from[r]. Rows move
// whole (their order by id stays); pair_from[s] is the old index of new pair s (for the per-pair history).
void permute_rows(PairList& list, const std::vector<std::uint32_t>& from, const std::int64_t* id,
                  std::vector<std::uint32_t>& pair_from);

// Builds the pair list of all pairs closer than r_i + r_j + skin. Keeps its cell grid between builds; the previous
// list only while it builds the next.
class PairListBuilder {
 public:
  // Rebuilds `list` for the current positions; afterwards carried()[s] is the index of new pair s in the previous
  // `list` (the one passed in, over the same slots), or kNone (a new pair, or no previous list of n rows). Rows are
  // ordered by p.id, or by slot when p has no ids.
  void build(const Particles& p, const Box& box, double skin, double max_radius, PairList& list);
  static constexpr std::uint32_t kNone = 0xffffffffu;
  const std::vector<std::uint32_t>& carried() const { return carried_; }
  void release_carried() { carried_ = {}; }  // once the history has followed (memory)
  // The cell grid and carried() freed, to be sized anew by the next build (before a checkpoint: memory).
  void release_scratch() {
    cell_of_ = {};
    cell_start_ = {};
    cell_items_ = {};
    release_carried();
  }

  std::int64_t builds() const { return builds_; }
  void set_builds(std::int64_t builds) { builds_ = builds; }  // when a run is resumed

 private:
  std::vector<std::uint32_t> cell_of_, cell_start_, cell_items_;
  PairList old_;
  std::vector<std::uint32_t> carried_;
  std::int64_t builds_ = 0;
};

}  // namespace sedem::neighbor
