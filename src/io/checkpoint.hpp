// Checkpoints in HDF5 (self-describing: named datasets with unit and description attributes; `h5dump
// checkpoint.h5` shows them): the engine's whole evolving state,
// the run loop's progress and the resolved scenario, enough to continue a run bit for bit.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "integrate/state.hpp"

namespace sedem::io {

// 2: piston plane (walls/5) and /system/piston; 3: /progress/checksums; 4: named datasets with unit and description
// attributes, the scenario as a string, walls by name; 5: /system/rotation and, in rotating runs, omega, the torques
// and the rolling and twisting springs; 6: the pair history per pair (as the pair's lower-id particle sees it), not
// per list entry. Formats 2 (without checksums) to 5 are still read.
inline constexpr std::int64_t kCheckpointFormat = 6;

// Where the run loop stands: next output times, what the streamed files held, the snapshot series.
struct RunProgress {
  double next_series = 0, next_track = 0, next_snapshot = 0;   // next output times [s]
  double last_series_time = -1;                                // time of the last time-series row [s]
  std::int64_t snapshot_index = 0;                             // number of the next snapshot file
  std::uint64_t timeseries_bytes = 0, tracks_bytes = 0;        // length of timeseries.csv / tracks.csv so far
  bool has_checksums = false;                                  // false when read from a format-2 checkpoint
  std::uint64_t timeseries_checksum = 0, tracks_checksum = 0;  // io::fnv1a of those bytes
  std::vector<double> pvd_times;                               // snapshots written so far [s]
  std::vector<std::string> pvd_files;
  double wall_seconds = 0, output_seconds = 0;  // spent so far [s]
  // The staged protocol ([[stage]]): the stage running (0: the base scenario), when it began, whether the next one's
  // condition was met at the last row (it begins after the next step) and whether a speed condition is armed (the
  // speed was above its threshold once in this stage), where a piston this stage started was placed,
  // and the pressure its ramp starts from. Absent in checkpoints from before stages: the base scenario.
  std::int64_t stage = 0;
  double stage_begun = 0;        // [s]
  bool stage_pending = false;
  bool stage_armed = false;       // "piston-slow": the piston was faster than the threshold in this stage
  double stage_piston_start = 0;  // [m]
  double stage_ramp_from = 0;     // [Pa]
  // The feed ([feed]): particles fed, solids volume due and not placed, solids volume fed; and the reference settling
  // velocity v_t of the start (a System rebuilt from more particles would derive another).
  std::int64_t feed_count = 0;
  double feed_owed = 0, feed_volume = 0;  // [m^3]
  double settling_reference = 0;          // [m/s]; 0: none saved
};

struct Checkpoint {
  std::string scenario_toml;  // the resolved scenario
  RunProgress progress;
  SystemState system;
};

// Writes the checkpoint atomically (HDF5 writes path.tmp from the arrays in place, then fsync + rename): the
// previous checkpoint stays until the new one is complete. Every dataset carries HDF5's Fletcher-32 checksum.
void write_checkpoint(const std::filesystem::path& path, const std::string& scenario_toml, const RunProgress& progress,
                      const SystemState& system);
inline void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c) {
  write_checkpoint(path, c.scenario_toml, c.progress, c.system);
}

// Reads a checkpoint (format 2, 3, 4 or 5); throws RuntimeError naming the file and the dataset when it is missing, of
// another format version, or fails its checksum.
Checkpoint read_checkpoint(const std::filesystem::path& path);

}  // namespace sedem::io
