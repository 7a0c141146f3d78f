// The run loop of rank 0 (or of a serial run), and the SIGINT/SIGTERM/SIGHUP handling shared with the other ranks'
// loop.
#pragma once
#include <csignal>
#include <filesystem>

#include "app/ranks_run.hpp"
#include "app/runner.hpp"
#include "integrate/system.hpp"
#include "io/checkpoint.hpp"
#include "scenario/scenario.hpp"

namespace sedem::app {

// Steps `system` (or engine.local) to the scenario's duration with every output into dir, continuing
// `resume_from` when not null. Returns 0 when finished, kInterruptedStatus after SIGINT/SIGTERM/SIGHUP. A fault
// throws RuntimeError whose message ends saying which checkpoint is kept (or that none was written).
int run_loop(const Scenario& scenario, const std::filesystem::path& dir, const RunOptions& options, System system,
             const io::RunProgress* resume_from, const Engine& engine);

// The progress line's estimate of the wall time left [s]: the whole run's pace so far (wall_so_far seconds of wall
// time for t of simulated time, over every session of a resumed run), so that a run whose bed phase steps slower
// than its suspension phase is not judged by its fast start alone; infinite before any simulated time.
double eta_seconds(double t, double duration, double wall_so_far);

// SIGINT, SIGTERM and SIGHUP (a closed terminal) while a loop steps: catch_stop_signals() clears the caught signal and
// installs the handler, stop_signal() is the signal caught since (0: none), release_stop_signals() puts the previous
// handlers back.
using SignalHandler = decltype(SIG_DFL);
struct StopSignals {
  SignalHandler old_int, old_term, old_hup;
};
StopSignals catch_stop_signals();
int stop_signal();
void release_stop_signals(const StopSignals& previous);
// Catches them for its lifetime, and puts the previous handlers back on every way out (a return, an exception),
// except after keep(): a finished run keeps catching them until the process exits, so that a stop signal between its
// last output and the exit (a scheduler's SIGTERM) does not turn a complete run into one killed (status 143).
class StopSignalScope {
 public:
  StopSignalScope() : previous_(catch_stop_signals()) {}
  ~StopSignalScope() {
    if (!kept_) release_stop_signals(previous_);
  }
  StopSignalScope(const StopSignalScope&) = delete;
  StopSignalScope& operator=(const StopSignalScope&) = delete;
  void keep() { kept_ = true; }

 private:
  StopSignals previous_;
  bool kept_ = false;
};

}  // namespace sedem::app
