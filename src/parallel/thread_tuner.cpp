// The tuner's cycle: warm-up, a window at the current size, a few unmeasured steps and a window at a neighbouring
// size, the choice, and a hold before the next probe.
#include "parallel/thread_tuner.hpp"

#include <algorithm>

namespace sedem::parallel {

ThreadTuner::ThreadTuner(int most, const Settings& settings) : settings_(settings) {
  most = std::max(1, most);
  for (int size = 1; size < most; size *= 2) sizes_.push_back(size);
  sizes_.push_back(most);
  seconds_.assign(sizes_.size(), 0.0);
  current_ = reference_ = most;
  hold_ = settings_.first_hold_seconds / 2;  // the first hold, after the first probe, is first_hold_seconds
}

void ThreadTuner::begin(Phase phase, std::int64_t steps, double now) {
  phase_ = phase;
  phase_steps_ = steps;
  phase_time_ = now;
}

bool ThreadTuner::window_done(std::int64_t steps, double now) const {
  return steps - phase_steps_ >= settings_.window_steps && now - phase_time_ >= settings_.window_seconds;
}

double ThreadTuner::rate(std::int64_t steps, double now) const {
  return now > phase_time_ ? static_cast<double>(steps - phase_steps_) / (now - phase_time_) : 0.0;
}

std::map<int, double> ThreadTuner::seconds_at() const {
  std::map<int, double> at;
  for (std::size_t k = 0; k < sizes_.size(); ++k)
    if (seconds_[k] > 0) at[sizes_[k]] = seconds_[k];
  return at;
}

std::size_t ThreadTuner::index_of(int size) const {
  return static_cast<std::size_t>(std::find(sizes_.begin(), sizes_.end(), size) - sizes_.begin());
}

int ThreadTuner::neighbour() {
  const auto at = static_cast<std::ptrdiff_t>(index_of(current_));
  const bool has_below = at > 0, has_above = at + 1 < static_cast<std::ptrdiff_t>(sizes_.size());
  probe_up_ = !probe_up_;
  const bool up = has_above && (probe_up_ || !has_below);
  return sizes_[static_cast<std::size_t>(up ? at + 1 : at - 1)];
}

int ThreadTuner::after_step(std::int64_t steps, double step_seconds) {
  seconds_[index_of(current_)] += step_seconds;  // a few sizes: no map per step
  clock_ += step_seconds;
  const double now = clock_;
  if (sizes_.size() < 2) return current_;
  if (phase_steps_ < 0) begin(Phase::kWarmup, steps, now);
  switch (phase_) {
    case Phase::kWarmup:  // the first steps: the first list build, cold caches
      if (steps - phase_steps_ >= settings_.window_steps) begin(Phase::kReference, steps, now);
      break;
    case Phase::kReference:
      if (window_done(steps, now)) {
        reference_rate_ = rate(steps, now);
        reference_ = current_;
        current_ = neighbour();
        begin(Phase::kSettle, steps, now);
      }
      break;
    case Phase::kSettle:
      if (steps - phase_steps_ >= settings_.settle_steps) begin(Phase::kProbe, steps, now);
      break;
    case Phase::kProbe:
      if (window_done(steps, now)) {
        if (rate(steps, now) > (1 + settings_.margin) * reference_rate_) {
          hold_ = settings_.first_hold_seconds;  // a change: look again soon
        } else {
          current_ = reference_;
          hold_ = std::min(2 * hold_, settings_.longest_hold_seconds);
        }
        begin(Phase::kHold, steps, now);
      }
      break;
    case Phase::kHold:
      if (now - phase_time_ >= hold_) begin(Phase::kReference, steps, now);
      break;
  }
  return current_;
}

}  // namespace sedem::parallel
