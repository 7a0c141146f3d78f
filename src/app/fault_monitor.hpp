// Fault checks of a run (§ faults): after every step a non-finite velocity or acceleration and a time step that is
// not finite and positive; at each output interval and before a checkpoint, non-finite state; at each output
// interval, overlaps beyond [output] max_overlap and runaway kinetic energy.
#pragma once
#include <string>
#include <utility>

#include "core/error.hpp"
#include "integrate/system.hpp"
#include "scenario/scenario.hpp"

namespace sedem::app {

// The blow-up of a particle that another rank holds, as a rank that sees it only in the step's maxima reports it (the
// rank that holds it names it). `note`: what the run loop adds to the message (the checkpoint kept).
class RemoteFault : public RuntimeError {
 public:
  explicit RemoteFault(std::string what, std::string note = {})
      : RuntimeError(what + note), base(std::move(what)), note(std::move(note)) {}
  std::string base, note;
};

// After every step (on every rank): throws RuntimeError when a particle's velocity or acceleration became
// non-finite (the step's maxima, which propagate it, are not finite) or the time step is not finite and positive.
void check_step(const System& sys);

// Throws RuntimeError when a particle of `sys` has a non-finite position, velocity or force (before a checkpoint).
void check_finite(const System& sys);

// Fault checks at each output interval (§ faults): non-finite state, overlaps beyond a fraction of r, kinetic
// energy beyond anything gravity and adhesion could have supplied. Throws RuntimeError naming step, time, ids.
class FaultMonitor {
 public:
  FaultMonitor(const Scenario& s, const System& sys);
  // Also warns, once, on stderr when the largest overlap first passes kOverlapBound of the radius (the bound the
  // model assumes; below max_overlap it is not a fault).
  void check(const System& sys, const ContactSummary& c);

  static constexpr double kOverlapBound = 0.01;

 private:
  double max_overlap_, energy_bound_ = 0;
  bool has_input_;
  bool warned_overlap_ = false;
};

}  // namespace sedem::app
