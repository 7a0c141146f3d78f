// `sedem check`: the characteristic numbers of a scenario, printed before running it, and the sanity checks that
// `check` and `run` share (warnings for suspicious input, errors for impossible input).
#pragma once
#include <cstdio>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "physics/dimensionless_groups.hpp"
#include "scenario/scenario.hpp"

namespace sedem::app {

// Prints the quantities of `sedem check`: N per species, C, t0, v_St, contact time, dt estimate, steps, wall time,
// and the table of dimensionless groups.
void print_check(const Scenario& scenario);

// The dimensionless groups (physics/dimensionless_groups.hpp) of a scenario with its placed particles: the pair of
// the largest particles, their material, the time step `run` starts with (fixed, paper or the adaptive estimate).
std::vector<physics::GroupEntry> scenario_groups(const Scenario& scenario, const Particles& particles);

// Prints the groups as a table with units to stdout: one column, or with `softened` the softened values, their ratio
// and, for each group, "CHANGED" (more than 10 % apart) or "kept".
void print_groups(const std::vector<physics::GroupEntry>& groups, const std::vector<physics::GroupEntry>* softened);

// The sanity checks of a scenario with its placed particles: returns the warnings (rho_p <= rho_f, a particle
// Reynolds number above 0.1, a fixed dt above the estimate, E below the softening bound), each naming where the
// suspicious value was given; throws InputError for impossible input (particles lighter than the fluid in a settling
// case, so t0 < 0; estimates that are not finite, e.g. viscosity = 0).
std::vector<std::string> sanity_warnings(const Scenario& scenario, const Particles& particles);

// sanity_warnings, each warning printed to `out` as "sedem: warning: ..." (nothing when out is null).
void report_sanity(const Scenario& scenario, const Particles& particles, std::FILE* out);

}  // namespace sedem::app
