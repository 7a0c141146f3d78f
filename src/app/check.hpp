// `sedem check`: the characteristic numbers of a scenario, printed before running it.
#pragma once
#include "scenario/scenario.hpp"

namespace sedem::app {

// Prints the quantities of `sedem check`: N per species, C, t0, v_St, contact time, dt estimate, steps, wall time.
void print_check(const Scenario& scenario);

}  // namespace sedem::app
