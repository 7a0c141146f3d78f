// Particle size distributions of a species: drawing the radii (exactly, by number, whatever the basis of the input),
// the target's number and volume shares per class or bin, and the realised distribution written beside a run.
#pragma once
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "core/particles.hpp"
#include "scenario/scenario.hpp"

namespace sedem {

class Rng;

// "volume" or "number": the basis the distribution's fractions, cumulative or median are stated in.
const std::string& basis_of(const SizeDistribution& d);

// Smallest and largest radius the distribution can produce [m].
std::pair<double, double> radius_bounds(const SizeDistribution& d);

// Mean particle volume of the distribution as it is drawn (by number, after truncation) [m^3].
double mean_particle_volume(const SizeDistribution& d);

// The lognormal's number median radius [m]: the median itself with basis "number"; with basis "volume" the
// Hatch-Choate conversion ln r_n = ln r_v - 3 sigma_ln^2 (Hatch & Choate 1929, J. Franklin Inst. 207, 369).
double number_median(const SizeDistribution& d);

// Share of the draws that species_radii accepts: the truncation's share of the number lognormal, the rosin-rammler
// volume basis' acceptance under its envelope; 1 for the others (the loader refuses a share below 1e-3).
double draw_acceptance(const SizeDistribution& d);

// Radii of every particle of species `k`, drawn from its distribution with `rng` (deterministic for a seed): `count`
// particles, or up to the species' volume fraction of the box W^2 L0.
std::vector<double> species_radii(const Scenario& scenario, std::size_t k, Rng& rng);

// One class (discrete, mono: lo = hi) or bin [lo, hi) of a species' distribution, target beside realised.
struct SizeBin {
  double lo = 0, hi = 0;                  // radius bounds [m]
  double target_number = 0, target_volume = 0;  // shares of the target distribution [1]
  std::size_t count = 0;                  // particles realised in the bin
  double number = 0, volume = 0;          // realised shares [1]
};

// The bins of species `k` (the classes of discrete, the intervals of a table, 20 logarithmic bins of the
// truncated lognormal and rosin-rammler) with the realised counts of the particles `p` of that species.
std::vector<SizeBin> size_bins(const Scenario& scenario, std::size_t k, const Particles& p);

// size_distribution.csv: one row per species and bin, diameters and shares with units in the header.
std::string size_distribution_csv(const Scenario& scenario, const Particles& p);

}  // namespace sedem
