// `sedem soften FILE --modulus E_SOFT [--output NEW.toml] [--force]`: the scenario rewritten at another Young's
// modulus with the rescalings the physics needs (PHYSICS §9, §15), and the dimensionless groups before and after.
#pragma once
#include <string>
#include <vector>

#include "scenario/scenario.hpp"

namespace sedem::app {

struct SoftenOptions {
  std::string file;     // the scenario
  std::string modulus;  // E_soft [Pa] as given on the command line
  std::string output;   // the softened scenario; empty: FILE's stem + "-E<E_soft>.toml" beside FILE
  bool force = false;   // replace an existing output file
};

// Every modulus scaled by f = E_soft / E_ref (E_ref: the material of the largest particle, which gets E_soft
// exactly); K_ad (the materials' and the floor's) by f^(2/5), which keeps capture; the piston's pressure, outlet
// pressure, filter resistance and mass by f, which keeps the piston contacts' overlap and the free piston speed; a
// fixed dt by f^(-2/5), as the contact time. The dead band (relative to v_t) and the chatter guard (relative to the
// switch kick at the run's dt) are kept, as PHYSICS §15 asks of a case and its softened twin.
Scenario softened_scenario(const Scenario& scenario, double e_ref, double e_soft);

// The command: loads and validates FILE, writes the softened text (FILE's text with the rescaled values replaced in
// place and the missing keys added; a header says what changed) atomically, and prints the rescalings and the table
// of groups at both moduli. Nothing is written on bad input (InputError) or when the output exists without --force.
// Returns the exit status (0).
int soften_scenario(const SoftenOptions& options);

}  // namespace sedem::app
