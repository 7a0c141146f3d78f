// The reader of checkpoint formats 2 and 3 (unnamed vectors, walls as groups 0-5, the scenario as uint8 bytes),
// kept so that runs checkpointed by an older sedem still resume bit for bit; and the checks both readers share.
#pragma once
#include <cstdint>
#include <string>

#include "io/checkpoint.hpp"
#include "io/hdf5_file.hpp"

namespace sedem::io {

// A checkpoint of format 2 (no checksums) or 3, from its open file.
Checkpoint read_legacy_checkpoint(const hdf5::Reader& r, std::int64_t version);

// Every saved particle field has one value per particle (RuntimeError naming the field otherwise); the derived
// fields (mass, inverse mass) are sized, to be filled from the scenario.
void finish_particles(Checkpoint& c, const std::string& path);

// Formats 2 to 5 keep the pair history per list entry (a pair in both its rows, the lower one a mirror); from format
// 6 it is kept per pair, as its lower-id particle sees it. This takes each pair's entry in its lower-id particle's
// row (a checkpoint is in id order: slot = id), numbered as PairList::slot numbers the pairs; RuntimeError naming
// the dataset when a field or the offsets do not fit the list.
void history_by_pair(SystemState& s, const std::string& path);

}  // namespace sedem::io
