// The main job: run a scenario to its end, writing the time series, tracks, snapshots, final state and summary
// (src/app/run_loop.cpp; outputs.cpp writes the files, mpi_run.cpp spreads a run over MPI ranks).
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
  double imbalance = 1.1;            // MPI runs: rebalance when max/mean of the particles per rank exceeds it
  std::filesystem::path from;        // `run --from DIR`: start from the state of DIR's checkpoint (empty: none)
  bool fixed_threads = false;        // exactly `threads` (default: the faster team size up to it, by measurement)
};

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
