// Initial placement: random sequential insertion with rejection on a hash grid, the S1 column, CSV files.
#include "scenario/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "core/units.hpp"
#include "io/csv.hpp"

namespace sedem {
namespace {

double sphere_volume(double r) { return (4.0 / 3.0) * units::pi * r * r * r; }

struct Placed {
  double x, y, z, r;
};

// Uniform hash grid over the insertion region for the overlap test against already placed spheres.
class PlacementGrid {
 public:
  PlacementGrid(double width, double height, double cell, bool periodic) : width_(width), periodic_(periodic) {
    nx_ = std::max(1, static_cast<int>(width / cell));
    nz_ = std::max(1, static_cast<int>(height / cell));
    cell_x_ = width / nx_;
    cell_z_ = height / nz_;
    cells_.resize(static_cast<std::size_t>(nx_) * nx_ * nz_);
  }

  bool fits(const Placed& c, double gap) const {
    const int cx = index(c.x, cell_x_, nx_), cy = index(c.y, cell_x_, nx_), cz = index(c.z, cell_z_, nz_);
    const int reach_x = 1 + static_cast<int>(std::ceil((c.r + max_r_ + gap) / cell_x_));
    const int reach_z = 1 + static_cast<int>(std::ceil((c.r + max_r_ + gap) / cell_z_));
    // With periodic sides, visit each lateral cell at most once even when the reach wraps around.
    int lo = -reach_x, hi = reach_x;
    if (periodic_ && 2 * reach_x + 1 > nx_) {
      lo = -(nx_ / 2);
      hi = (nx_ - 1) / 2;
    }
    for (int dz = -reach_z; dz <= reach_z; ++dz) {
      const int iz = cz + dz;
      if (iz < 0 || iz >= nz_) continue;
      for (int dy = lo; dy <= hi; ++dy) {
        const int iy = wrap(cy + dy);
        if (iy < 0) continue;
        for (int dx = lo; dx <= hi; ++dx) {
          const int ix = wrap(cx + dx);
          if (ix < 0) continue;
          for (const Placed& o : cells_[(static_cast<std::size_t>(iz) * nx_ + iy) * nx_ + ix]) {
            const double ddx = lateral(c.x - o.x), ddy = lateral(c.y - o.y), ddz = c.z - o.z;
            const double min_d = c.r + o.r + gap;
            if (ddx * ddx + ddy * ddy + ddz * ddz <= min_d * min_d) return false;
          }
        }
      }
    }
    return true;
  }

  void add(const Placed& c) {
    max_r_ = std::max(max_r_, c.r);
    cells_[(static_cast<std::size_t>(index(c.z, cell_z_, nz_)) * nx_ + index(c.y, cell_x_, nx_)) * nx_ +
           index(c.x, cell_x_, nx_)]
        .push_back(c);
  }

 private:
  static int index(double v, double cell, int n) { return std::clamp(static_cast<int>(v / cell), 0, n - 1); }
  int wrap(int i) const {
    if (periodic_) return ((i % nx_) + nx_) % nx_;
    return (i < 0 || i >= nx_) ? -1 : i;
  }
  double lateral(double d) const {
    if (!periodic_) return d;
    return d > 0.5 * width_ ? d - width_ : (d < -0.5 * width_ ? d + width_ : d);
  }

  double width_;
  bool periodic_;
  double cell_x_ = 1, cell_z_ = 1, max_r_ = 0;
  int nx_ = 1, nz_ = 1;
  std::vector<std::vector<Placed>> cells_;
};

Particles from_list(const std::vector<Placed>& placed, const std::vector<std::int32_t>& species) {
  Particles p;
  p.resize(placed.size());
  for (std::size_t i = 0; i < placed.size(); ++i) {
    p.x[i] = placed[i].x;
    p.y[i] = placed[i].y;
    p.z[i] = placed[i].z;
    p.radius[i] = placed[i].r;
    p.species[i] = species[i];
    p.id[i] = static_cast<std::int64_t>(i);
  }
  return p;
}

Particles random_placement(const Scenario& s) {
  Rng rng(s.seed);
  struct Item {
    double r;
    std::int32_t species;
  };
  std::vector<Item> items;
  for (std::size_t k = 0; k < s.species.size(); ++k)
    for (double r : species_radii(s, k, rng)) items.push_back({r, static_cast<std::int32_t>(k)});
  // Larger particles first (§8); stable, so equal radii keep species order.
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.r > b.r; });
  if (items.empty()) return {};

  const bool periodic = s.lateral == "periodic";
  const double r_max = items.front().r;
  PlacementGrid grid(s.width, s.height, std::max(2 * r_max + s.gap, s.height / 4096), periodic);
  std::vector<Placed> placed;
  std::vector<std::int32_t> species;
  placed.reserve(items.size());
  std::int64_t attempts = 0;
  for (const Item& it : items) {
    const double lo_xy = periodic ? 0.0 : it.r, hi_xy = periodic ? s.width : s.width - it.r;
    if (hi_xy <= lo_xy || s.height - it.r <= it.r)
      throw InputError(fmt::format("{}: a particle of radius {:g} m does not fit in the {:g} m x {:g} m box",
                                   s.source_file, it.r, s.width, s.height));
    while (true) {
      if (++attempts > s.max_attempts)
        throw InputError(
            fmt::format("{}: [insertion] random placement gave up after {} attempts with {} of {} particles placed; "
                        "lower the volume fraction, enlarge the box, or raise [insertion] max_attempts",
                        s.source_file, s.max_attempts, placed.size(), items.size()));
      const Placed c{rng.uniform(lo_xy, hi_xy), rng.uniform(lo_xy, hi_xy), rng.uniform(it.r, s.height - it.r), it.r};
      if (grid.fits(c, s.gap)) {
        grid.add(c);
        placed.push_back(c);
        species.push_back(it.species);
        break;
      }
    }
  }
  return from_list(placed, species);
}

Particles column_placement(const Scenario& s) {
  const double r = s.species.front().distribution.radius;
  std::vector<Placed> placed;
  for (std::int64_t k = 0; k < s.column_count; ++k)
    placed.push_back({0.5 * s.width, 0.5 * s.width, r + s.gap + static_cast<double>(k) * (2 * r + s.gap), r});
  return from_list(placed, std::vector<std::int32_t>(placed.size(), 0));
}

Particles file_placement(const Scenario& s) {
  const auto rows = io::read_particle_csv(s.insertion_file);
  const std::size_t n = rows.x.size();
  const auto nspecies = static_cast<std::int64_t>(std::max<std::size_t>(1, s.species.size()));
  std::vector<Placed> placed(n);
  std::vector<std::int32_t> species(n, 0);
  std::vector<std::string> errors;
  for (std::size_t i = 0; i < n; ++i) {
    placed[i] = {rows.x[i], rows.y[i], rows.z[i], rows.radius[i]};
    if (!rows.species.empty()) species[i] = static_cast<std::int32_t>(rows.species[i]);
    const std::string where = fmt::format("{}:{}", s.insertion_file, rows.line[i]);
    if (species[i] >= nspecies)
      errors.push_back(fmt::format("{}: species = {}: expected an index in [0, {}] ([[species]] entries)", where,
                                   species[i], nspecies - 1));
    if (!(2 * placed[i].r < s.width))
      errors.push_back(
          fmt::format("{}: radius = {:g} m: particle diameter {:g} m does not fit in the box; expected a "
                      "diameter below [domain] width = {:g} m",
                      where, placed[i].r, 2 * placed[i].r, s.width));
    // Centres must lie inside the box; touching a wall (a small overlap, as in a settled bed) is allowed.
    const double w = s.width;
    if (!(placed[i].x >= 0 && placed[i].x <= w && placed[i].y >= 0 && placed[i].y <= w && placed[i].z > 0))
      errors.push_back(
          fmt::format("{}: particle centre at ({:g}, {:g}, {:g}) m: expected inside the box "
                      "[0, {:g}]^2 x (0, inf) m",
                      where, placed[i].x, placed[i].y, placed[i].z, w));
    if (errors.size() >= 20) break;
  }
  if (!errors.empty()) throw InputError(errors);
  return from_list(placed, species);
}

}  // namespace

std::vector<double> species_radii(const Scenario& s, std::size_t k, Rng& rng) {
  const Species& sp = s.species[k];
  const SizeDistribution& d = sp.distribution;
  const double box_volume = s.width * s.width * s.height;
  const double target_volume = sp.volume_fraction * box_volume;
  std::vector<double> radii;
  if (d.kind == "mono") {
    const auto n = sp.count > 0 ? sp.count : std::llround(target_volume / sphere_volume(d.radius));
    radii.assign(static_cast<std::size_t>(n), d.radius);
  } else if (d.kind == "discrete") {
    // Fractions are volume fractions of the species; with a count, numbers follow f_k / V_k.
    double number_weight = 0;
    for (std::size_t m = 0; m < d.radii.size(); ++m) number_weight += d.fractions[m] / sphere_volume(d.radii[m]);
    for (std::size_t m = 0; m < d.radii.size(); ++m) {
      const double share = d.fractions[m] / sphere_volume(d.radii[m]);
      const auto n = sp.count > 0 ? std::llround(static_cast<double>(sp.count) * share / number_weight)
                                  : std::llround(d.fractions[m] * target_volume / sphere_volume(d.radii[m]));
      radii.insert(radii.end(), static_cast<std::size_t>(n), d.radii[m]);
    }
  } else {  // lognormal, truncated to [min_factor, max_factor] x median by rejection
    double volume = 0;
    while (sp.count > 0 ? static_cast<std::int64_t>(radii.size()) < sp.count : volume < target_volume) {
      const double r = d.median * std::exp(d.sigma_ln * rng.normal());
      if (r < d.min_factor * d.median || r > d.max_factor * d.median) continue;
      // Stop at the radius that brings the volume closest to the target.
      if (sp.count == 0 && volume + sphere_volume(r) - target_volume > target_volume - volume) break;
      radii.push_back(r);
      volume += sphere_volume(r);
    }
  }
  return radii;
}

Particles build_particles(const Scenario& s) {
  if (s.insertion_mode == "column") return column_placement(s);
  if (s.insertion_mode == "file") return file_placement(s);
  return random_placement(s);
}

}  // namespace sedem
