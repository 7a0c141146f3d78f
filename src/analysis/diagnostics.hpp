// Diagnostics of a packing (PHYSICS.md §10): slab concentration with exact sphere–slab volumes, porosity, the
// sediment height and the paper's layer height, the suspension interface, flakes (connected components of the
// contact graph above the sediment), segregation, and the paper's per-particle pressure.
// Pure functions of positions, radii, species and contacts, so they are tested on hand-built configurations.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/particles.hpp"

namespace sedem::analysis {

// Axis-aligned box [x0,x1] x [y0,y1] x [z0,z1] [m].
struct Region {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0, z0 = 0, z1 = 0;
  double volume() const;  // 0 for an empty or inverted box
};

// Exact volume of the part of a sphere (centre height zc, radius r) between the planes z0 <= z1 (spherical caps).
double sphere_slab_volume(double zc, double r, double z0, double z1);

// Calls part(k, v) for each slab [k b, (k+1) b), k < bins, that the sphere (centre height zc, radius r) meets, in
// increasing k, with v its exact volume there (sphere_slab_volume); parts below 0 and above the top slab are not
// counted. The one slab walk of C(z) and of the fluid column (integrate/fluid_column.cpp).
template <class Part>
void for_each_slab_part(double zc, double r, double bin, std::size_t bins, Part&& part) {
  const double top = static_cast<double>(bins) * bin;
  const double lo = zc - r, hi = zc + r;
  if (bins == 0 || !(hi > 0 && lo < top)) return;
  const std::size_t first = lo > 0 ? static_cast<std::size_t>(lo / bin) : 0;
  const std::size_t last = hi < top ? std::min(bins - 1, static_cast<std::size_t>(hi / bin)) : bins - 1;
  for (std::size_t k = first; k <= last; ++k)
    part(k, sphere_slab_volume(zc, r, static_cast<double>(k) * bin, static_cast<double>(k + 1) * bin));
}

// Volume of the part of a sphere inside a box, in closed form: the volume of the ball beyond three orthogonal
// planes, combined by inclusion–exclusion over the box's corners (faces outside the sphere dropped; a box cut along
// one axis only is a slab, a box inside the sphere its own volume). Error ~1e-15 of the sphere's volume (checked
// against a Gauss–Legendre quadrature of the disk–rectangle area over z), so ~1e-12 relative unless the box holds
// only a sliver of the sphere. Lateral faces are not wrapped: use it only with side walls.
double sphere_box_volume(double xc, double yc, double zc, double r, const Region& box);

// Solid volume of all particles inside region. With full_width the region spans the whole lateral extent, so only
// its z-range matters (also right for periodic sides).
double solid_volume(const Particles& p, const Region& region, bool full_width);

// Slab concentration C(z) over the full width W^2: slabs [k b, (k+1) b), k = 0 .. bins-1. Each sphere adds its exact
// volume in each slab it meets; parts below 0 or above the top slab are not counted. by_species has species_count
// rows, row s from the particles with p.species = s (others count only in the total).
struct Profile {
  double bin = 0;                               // slab thickness [m]
  std::vector<double> z;                        // slab centres [m]
  std::vector<double> concentration;            // solid volume fraction, all species [1]
  std::vector<std::vector<double>> by_species;  // [species][slab] [1]
};
Profile concentration_profile(const Particles& p, double width, double bin, std::size_t bins, int species_count);

// Highest z with C(z) >= c_star: the centre of the highest slab with C >= c_star, moved linearly towards the next
// slab's centre to where C crosses c_star; the top slab itself (no slab above) gives its centre. 0 when no slab
// reaches c_star.
double sediment_height(const Profile& profile, double c_star);

// Connected components of the graph over the selected particles whose edges are the given contacts (pairs with
// an unselected end are ignored). Components of one particle are not clusters.
struct Clusters {
  std::int64_t count = 0;    // components of >= 2 particles (flakes)
  double mean_size = 0;      // mean particles per flake; 0 without flakes
  std::int64_t largest = 0;  // particles in the largest flake; 0 without flakes
};
Clusters find_clusters(std::size_t n, const std::vector<std::uint8_t>& selected,
                       const std::vector<std::pair<std::uint32_t, std::uint32_t>>& contacts);

// Particles count as coarse when their radius exceeds this threshold: the mean of the smallest and largest radius
// for discrete sizes, the volume-weighted median radius (the smallest radius at which the cumulative solid volume
// reaches half) for a continuous distribution (all sizes within 1e-9 relative: no coarse fraction, +inf). Sizes are
// discrete when there are two distinct radii (1e-9 relative), or at most 16 with at least twice as many particles.
double coarse_threshold(const Particles& p);

// Solid volume fraction of coarse particles (radius > threshold) among the particles whose centres lie in
// [z0, z1): NaN when none.
double coarse_fraction(const Particles& p, double threshold, double z0, double z1);

// Everything the time series reports.
struct DiagnosticSettings {
  double width = 0;       // W [m]
  bool periodic = false;  // periodic lateral sides (no side-wall exclusion for the bulk)
  double diameter = 0;    // d, slab thickness and the bulk margins' unit [m] (largest diameter)
  double c_star = 0.3;    // C* of the sediment height [1]
  double z_max = 0;       // top of the profile used for H_sed [m] (>= highest particle top)
};

struct Diagnostics {
  double sediment_height = 0;       // H_sed [m]
  double paper_layer_height = 0;    // top (z + r) of the particles with more than 5 contacts [m]; 0 if none
  double suspension_interface = 0;  // 99th percentile of z among particles with centres above H_sed [m], nearest
                                    // rank (the ceil(0.99 m)-th smallest of m); 0 if none
  double porosity_bulk = 0;         // [2d, W-2d]^2 x [3d, H_sed - 3d] (no lateral margin if periodic); NaN if empty
  double porosity_full = 0;         // [0, W]^2 x [0, H_sed]; NaN if H_sed = 0
  Clusters clusters;                // flakes among the particles with centres above H_sed
  double segregation_index = 0;     // coarse fraction in the lower half of the sediment minus that in the upper
                                    // half; NaN for a single size or an empty half
};

// contacts: per particle, its contact count (walls included); pairs: touching particle pairs. The profile for H_sed
// has slabs of d over [0, z_max] (ceil(z_max/d) of them, at least 1); porosities use exact volumes. O(N log N).
Diagnostics compute_diagnostics(const Particles& p, const std::vector<std::int32_t>& contacts,
                                const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs,
                                const DiagnosticSettings& settings);

// The fraction of the particles that rest on the floor: touching it (z < r) or touching, through a chain of
// touching pairs, one that does [1]; 1 for no particles. (The stage condition "landed".)
double floor_supported_fraction(const Particles& p, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs);

// The paper's layer pressure per particle, p_i = sum_j |f_el,ij| / (4 pi r_i^2) [Pa], from the summed elastic
// force of each particle's contacts.
std::vector<double> particle_pressure(const Particles& p, const std::vector<double>& elastic_sum);

}  // namespace sedem::analysis
