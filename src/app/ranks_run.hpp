// The app's layer of runs over ranks: MPI start-up for main and the MPI world (the one place of the app's
// `#if SEDEM_HAVE_MPI`), where a run steps (Engine), the loop of the ranks other than 0, and run_system's choice
// between MPI ranks, ranks as threads of this process (`--ranks N`) and a serial run.
#pragma once
#include <filesystem>

#include <nlohmann/json.hpp>

#include "app/runner.hpp"
#include "integrate/system.hpp"
#include "io/checkpoint.hpp"
#include "scenario/scenario.hpp"

namespace sedem::parallel {
class RankDomain;
}

namespace sedem::app {

// Runs command_line(argc, argv, rank, ranks): under mpirun with MPI initialised around it (a failure on one of
// several ranks aborts them all with its status), otherwise as the one process of a serial program (0, 1).
using CommandLine = int (*)(int argc, char** argv, int rank, int ranks);
int run_processes(int argc, char** argv, CommandLine command_line);

// Whether this process is one of several ranks of an MPI run (MPI initialised by main with more than one rank),
// and whether it is rank 0 (true in serial runs and in runs over threads: their ranks begin in run_system).
bool distributed();
bool is_root();
int mpi_ranks();  // the ranks of MPI_COMM_WORLD (1 without MPI)

// Run-control decisions of a step, taken together by all ranks of a distributed run.
// kStageDue: the next stage's condition held at a row; it begins after this step (a stage at a time needs no flag:
// every rank knows when it is due).
enum StepFlags : int { kOutputDue = 1, kCheckpointDue = 2, kStopDue = 4, kStageDue = 8 };

// Where a run steps: its own System (serial), or this rank's share of it under a decomposition (MPI processes or
// threads). In the latter case the RunLoop's System is rank 0's full copy, refreshed from a gather whenever an output
// or a checkpoint is due.
struct Engine {
  System* local = nullptr;                 // null: the RunLoop's System steps
  parallel::RankDomain* domain = nullptr;  // null: a serial run
  bool on_threads = false;                 // the ranks are threads of this process (--ranks), not MPI processes
  // Flags decided before a step (rank 0: outputs and checkpoints; any rank: a stop signal) ...
  void propose(int flags) const;
  // ... and, after it, as all ranks agreed on them.
  int agreed(int flags) const;
  // Refreshes `view` with the whole distributed state (collective); nothing in a serial run.
  void sync(System& view) const;
  // Frees what `view` holds of the whole state until the next sync (its arrays go back to the system); nothing in a
  // serial run, whose view is the stepping System.
  void release(System& view) const;
  int ranks() const;  // 1 in a serial run
  // At the end of a run (collective): summary.json's block on the ranks; null in a serial run.
  nlohmann::ordered_json rank_summary(double imbalance) const;
};

// Before a checkpoint is written (collective in a distributed run, where every rank calls it and rank 0 then writes):
// the stepping System's buffers, which the next step sizes anew, go back to the system, so that the checkpoint's own
// memory (HDF5's) comes in their place rather than on top. Results unchanged.
void before_checkpoint(System& live, parallel::RankDomain* domain);

// After the last step and the distributed run's last collective (collective too, then): the stepping System's
// buffers, and in a distributed run its share of the state, go back to the system before the final outputs.
void finished(System& live, parallel::RankDomain* domain);

// Runs `full` (the whole system, on every rank) over the ranks of MPI_COMM_WORLD, over options.ranks threads of this
// process (each with its own copy of `full`), or serially.
int run_system(const Scenario& scenario, const std::filesystem::path& dir, const RunOptions& options, System full,
               const io::RunProgress* resume_from);

}  // namespace sedem::app
