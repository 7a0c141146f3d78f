// The main job: run a scenario to its end, writing the time series, tracks, snapshots, final state and summary.
#pragma once
#include <filesystem>
#include <string>

#include "scenario/scenario.hpp"

namespace sedem::app {

struct RunOptions {
  std::filesystem::path output_dir;  // empty: the scenario's [run] output
  int threads = 0;                   // 0: OpenMP default
  bool force = false;                // replace an existing run in output_dir
  bool quiet = false;                // no progress line
};

// Runs the scenario. Throws InputError for a refused output directory or unplaceable particles (nothing is
// written then), RuntimeError for faults during the run.
void run_scenario(const Scenario& scenario, const RunOptions& options);

// Prints the quantities of `sedem check`: N per species, C, t0, v_St, contact time, dt estimate, steps, wall time.
void print_check(const Scenario& scenario);

}  // namespace sedem::app
