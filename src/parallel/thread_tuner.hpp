// The team size of a run, chosen by measurement: a machine may step a run slower on more threads than on fewer (a
// core shared with other work, a hypervisor that charges the threads of one process for writing near each other:
// README, Performance), and which is faster changes with the run's phase and the machine's hour. The tuner times
// the steps of the current size over a short window, then those of a neighbouring size over the next, and keeps the
// faster (a probe must win by a margin to be taken). It probes again after a hold that doubles while its choice
// stands and starts over when it changes. Its clock is the steps' own time: outputs between steps do not count. Results
// are bitwise the same for every team size (parallel/for_each.hpp), so the choice changes the speed of a run, never its
// numbers.
#pragma once
#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

namespace sedem::parallel {

class ThreadTuner {
 public:
  struct Settings {
    double window_seconds = 0.1;       // a measurement lasts at least this long [s] ...
    std::int64_t window_steps = 10;    // ... and this many steps
    std::int64_t settle_steps = 3;     // steps not measured after a change of size (the new members' caches)
    double margin = 0.05;              // a probed size is taken when it steps this much faster (5 %)
    double first_hold_seconds = 2.0;   // stepping time before the next probe, after a change [s] ...
    double longest_hold_seconds = 64;  // ... doubled while the choice stands, up to this
  };

  // Sizes from 1 to `most` (the --threads of the run); with most <= 1 there is nothing to choose.
  explicit ThreadTuner(int most) : ThreadTuner(most, Settings{}) {}
  ThreadTuner(int most, const Settings& settings);

  // After each step: the run's step count and the wall time of the step alone [s] (outputs and checkpoints between
  // steps are not the team's, so they are left out of every window). Returns the team size for the next step.
  int after_step(std::int64_t steps, double step_seconds);

  int current() const { return current_; }
  int most() const { return sizes_.back(); }
  // Wall seconds of the steps at each size so far (the sizes stepped on).
  std::map<int, double> seconds_at() const;

 private:
  enum class Phase { kWarmup, kReference, kSettle, kProbe, kHold };
  void begin(Phase phase, std::int64_t steps, double now);
  bool window_done(std::int64_t steps, double now) const;
  double rate(std::int64_t steps, double now) const;
  int neighbour();                       // the size to probe next: below and above the current one in turn
  std::size_t index_of(int size) const;  // its place in sizes_

  Settings settings_;
  std::vector<int> sizes_;       // the sizes tried: 1, 2, 4, ... below `most`, and `most`
  std::vector<double> seconds_;  // the step time at each of them [s]
  int current_ = 1;
  int reference_ = 1;  // the size measured before the probe
  bool probe_up_ = false;
  Phase phase_ = Phase::kWarmup;
  std::int64_t phase_steps_ = -1;  // steps and clock at the start of the phase (-1: none seen yet)
  double phase_time_ = 0;
  double reference_rate_ = 0;
  double hold_ = 0;
  double clock_ = 0;  // the sum of the step times: the clock of the windows and holds [s]
};

}  // namespace sedem::parallel
