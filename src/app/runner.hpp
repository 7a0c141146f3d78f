// The main job: run a scenario to its end, writing the time series, tracks, snapshots, final state and summary
// (src/app/run_loop.cpp; outputs.cpp writes the files, ranks_run.cpp spreads a run over ranks).
#pragma once
#include <filesystem>
#include <optional>
#include <string>

#include "scenario/scenario.hpp"

namespace sedem::app {

struct RunOptions {
  std::filesystem::path output_dir;  // empty: the scenario's [run] output
  int threads = 0;                   // 0: OpenMP default
  bool force = false;                // replace an existing run in output_dir
  bool quiet = false;                // no progress line
  double imbalance = 1.1;            // runs over ranks: rebalance when max/mean of the particles per rank exceeds it
  std::filesystem::path from;        // `run --from DIR`: start from the state of DIR's checkpoint (empty: none)
  bool fixed_threads = false;        // exactly `threads` (default: the faster team size up to it, by measurement)
  // The decomposition of MPI runs over this many threads of this process (1: one team of threads; 0: chosen by
  // ranks_for below).
  int ranks = 0;
};

// How many ranks on threads a run of `particles` on `threads` threads steps as when --ranks is not given: small
// systems (fewer than kRanksBelow particles per thread) step as one rank per thread, each with memory of its own,
// larger ones as one team. Measured on the development VM (2 cores, 2026-12-18): a 2000-sphere bed on 2 threads at
// 1.6x one thread as ranks against 0.9x as a team, a 2000-sphere suspension 1.15x against 0.77x; 2e4 and 2e5
// suspensions 1.27x and 1.17x as ranks against 1.5x and 1.77x as a team. Runs with a feed, and MPI runs, never.
inline constexpr std::size_t kRanksBelow = 4096, kRanksFrom = 256;
inline int ranks_for(std::size_t particles, int threads, bool feed) {
  if (feed || threads < 2) return 1;
  const auto t = static_cast<std::size_t>(threads);
  return particles >= kRanksFrom * t && particles < kRanksBelow * t ? threads : 1;
}

// Exit status of a run stopped by SIGINT/SIGTERM after writing its checkpoint.
inline constexpr int kInterruptedStatus = 3;

// Runs the scenario; returns 0 when finished or kInterruptedStatus. Throws InputError for a refused output
// directory or unplaceable particles (nothing is written then), RuntimeError for faults during the run (the last
// good checkpoint is kept).
int run_scenario(const Scenario& scenario, const RunOptions& options);

// Continues the run in `dir` from its checkpoint.h5, to the scenario's duration or to `until` (extending a
// finished run). Bitwise identical to an uninterrupted run; the time series and snapshots continue seamlessly.
int resume_run(const std::filesystem::path& dir, std::optional<double> until, const RunOptions& options);

}  // namespace sedem::app
