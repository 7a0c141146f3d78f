// Initial conditions (PHYSICS.md §8, eqs. 10–11): random non-overlapping placement, larger particles first;
// placement from a CSV file; and the column of S1.
#pragma once
#include <vector>

#include "core/particles.hpp"
#include "scenario/scenario.hpp"

namespace sedem {

// Radii of every particle of species `s`, drawn from its distribution with `rng` (deterministic for a seed).
std::vector<double> species_radii(const Scenario& scenario, std::size_t s, class Rng& rng);

// Builds the initial particles (positions, radii, species, ids; velocities zero). Mass is set by System.
// Throws InputError when the particles cannot be placed or the insertion file is invalid.
Particles build_particles(const Scenario& scenario);

}  // namespace sedem
