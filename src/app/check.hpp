// `sedem check`: the characteristic numbers of a scenario, printed before running it, and the sanity checks that
// `check` and `run` share (warnings for suspicious input, errors for impossible input).
#pragma once
#include <cstdio>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "scenario/scenario.hpp"

namespace sedem::app {

// Prints the quantities of `sedem check`: N per species, C, t0, v_St, contact time, dt estimate, steps, wall time.
void print_check(const Scenario& scenario);

// The sanity checks of a scenario with its placed particles: returns the warnings (rho_p <= rho_f, a particle
// Reynolds number above 0.1, a fixed dt above the estimate, E below the softening bound), each naming where the
// suspicious value was given; throws InputError for impossible input (particles lighter than the fluid in a settling
// case, so t0 < 0; estimates that are not finite, e.g. viscosity = 0).
std::vector<std::string> sanity_warnings(const Scenario& scenario, const Particles& particles);

// sanity_warnings, each warning printed to `out` as "sedem: warning: ..." (nothing when out is null).
void report_sanity(const Scenario& scenario, const Particles& particles, std::FILE* out);

}  // namespace sedem::app
