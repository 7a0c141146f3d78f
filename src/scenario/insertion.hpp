// Initial conditions (PHYSICS.md §8, eqs. 10–11): random non-overlapping placement, larger particles first;
// placement from a CSV file; and the column of S1.
#pragma once
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "scenario/scenario.hpp"
#include "scenario/size_distribution.hpp"  // species_radii

namespace sedem {

// Builds the initial particles (positions, radii, species, ids; velocities zero). Mass is set by System.
// Throws InputError when the particles cannot be placed or the insertion file is invalid. With mode = "dense",
// `report` (if given) receives a line: the concentration reached, the sweeps, the seed, the largest overlap.
Particles build_particles(const Scenario& scenario, std::string* report = nullptr);

}  // namespace sedem
