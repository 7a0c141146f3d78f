// The staged protocol of a run ([[stage]], scenario/stages.cpp) as it runs: which stage is on, when the next one
// begins (at its time, exactly, or at the first time-series row where its condition holds), and its start on the
// System. Shared by rank 0's run loop and the other ranks' loop, which take the same decisions at the same steps.
#pragma once
#include <limits>
#include <string>

#include "integrate/system.hpp"
#include "io/checkpoint.hpp"
#include "scenario/scenario.hpp"

namespace sedem::app {

class StagePlan {
 public:
  // `at`: where a resumed run stands (the stage fields of its progress); a fresh run starts in stage 0.
  StagePlan(const Scenario& base, const io::RunProgress& at);

  bool staged() const { return !base_->stages.empty(); }
  std::int64_t index() const { return at_.stage; }  // 0: the base scenario; k: the k-th [[stage]]
  std::int64_t count() const { return static_cast<std::int64_t>(base_->stages.size()); }
  const Scenario& current() const;
  // Where the plan stands, for the checkpoint (copied into io::RunProgress).
  void save(io::RunProgress& progress) const;

  // When the next stage begins if a time decides it: its start, or the end of the hold before it, not before the
  // hold; infinite when there is none, when a condition decides it, or when it is pending.
  double next_time() const;
  // At a time-series row of `full` (the whole system): whether the next stage's condition holds, once the hold
  // before it is over. The stage then begins after the next step (every rank of a distributed run agrees on it in
  // that step). Returns true when it became pending.
  bool test_condition(const System& full, const ContactSummary& c);
  bool pending() const { return at_.stage_pending; }

  // Begins the next stage on `live` (and on `view`, rank 0's full copy of a distributed run, when not null) at
  // live.time(); returns the log line.
  std::string begin_next(System& live, System* view);
  // A System built from the base scenario, resumed: the running stage's configuration before its state is restored.
  void resume_on(System& sys) const;

 private:
  SystemConfig config_of(std::int64_t stage) const;
  const Scenario* base_;
  io::RunProgress at_;  // only its stage fields are used
  std::string condition_note_;  // what the condition measured when it held
};

// The plan in words, one line per stage (sedem check): when each begins and what it changes.
std::string stage_plan_text(const Scenario& s);

}  // namespace sedem::app
