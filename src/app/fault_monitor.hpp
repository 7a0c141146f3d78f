// Fault checks of a run (§ faults): a time step that is not finite and positive, and, at each output interval,
// non-finite state, overlaps beyond [output] max_overlap and runaway kinetic energy.
#pragma once
#include <string>

#include "integrate/system.hpp"
#include "scenario/scenario.hpp"

namespace sedem::app {

// Throws RuntimeError when the time step of `sys` became non-finite or non-positive (checked after every step).
void check_time_step(const System& sys);

// Fault checks at each output interval (§ faults): non-finite state, overlaps beyond a fraction of r, kinetic
// energy beyond anything gravity and adhesion could have supplied. Throws RuntimeError naming step, time, ids.
class FaultMonitor {
 public:
  FaultMonitor(const Scenario& s, const System& sys);
  void check(const System& sys, const ContactSummary& c) const;

 private:
  [[noreturn]] static void fail(const System& sys, const std::string& what, const std::string& cause);
  double max_overlap_, energy_bound_ = 0;
  bool has_input_;
};

}  // namespace sedem::app
