// Initial placement: random sequential insertion with rejection on a hash grid, the S1 column, CSV files, and the
// dense packing (scenario/dense_packing.*).
#include "scenario/insertion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "core/units.hpp"
#include "io/csv.hpp"
#include "scenario/dense_packing.hpp"
#include "scenario/size_distribution.hpp"

namespace sedem {
namespace {

constexpr std::size_t max_reported = 20;            // problems of an insertion file listed in one error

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

void overlapping_rows(const std::vector<Placed>& placed, const std::vector<std::size_t>& line, const Scenario& s,
                      std::vector<std::string>& errors);

// The radii of every species, larger first (stable: equal radii keep species order), drawn as random_placement does.
Particles dense_placement(const Scenario& s, std::string* report) {
  Rng rng(s.seed);
  std::vector<std::pair<double, std::int32_t>> items;
  for (std::size_t k = 0; k < s.species.size(); ++k)
    for (double r : species_radii(s, k, rng)) items.emplace_back(r, static_cast<std::int32_t>(k));
  std::stable_sort(items.begin(), items.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> radii;
  std::vector<std::int32_t> species;
  for (const auto& [r, k] : items) radii.push_back(r), species.push_back(k);
  const DenseBox box{.width = s.width,
                     .height = s.height,
                     .periodic = s.lateral == "periodic",
                     .gap = s.gap,
                     .max_sweeps = s.max_sweeps};
  const DensePacking packed = dense_packing(radii, box, rng);
  if (!packed.converged)
    throw InputError(fmt::format(
        "{}: [insertion] mode = \"dense\": the relaxation left an overlap of {:.3g} of a radius after {} sweeps "
        "(max_sweeps) at C = {:.4g}; expected a packing without overlap: lower the volume fraction, or raise "
        "[insertion] max_sweeps",
        location(s, "insertion.mode"), packed.max_overlap, packed.sweeps, packed.concentration));
  if (report)
    *report = fmt::format("dense insertion: {} particles, C = {:.4g} of W^2 L0 in {} sweeps (seed {}); largest "
                          "overlap {:.3g} r, smallest surface gap {:.3g} m",
                          radii.size(), packed.concentration, packed.sweeps, s.seed, std::max(0.0, packed.max_overlap),
                          packed.min_gap);
  std::vector<Placed> placed(radii.size());
  for (std::size_t i = 0; i < radii.size(); ++i) placed[i] = {packed.x[i], packed.y[i], packed.z[i], radii[i]};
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
  std::vector<std::string> names;
  for (const Species& sp : s.species) names.push_back(sp.name);
  const auto rows = io::read_particle_csv(s.insertion_file, names);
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
    // A particle through the floor or a side wall beyond [output] max_overlap would fault at the first step.
    const double r = placed[i].r, limit = s.max_overlap * r;
    double through = r - placed[i].z;
    std::string_view wall = "the floor";
    using Wall = std::pair<double, std::string_view>;
    if (s.lateral == "walls")
      for (const auto& [depth, name] : std::array<Wall, 4>{{{r - placed[i].x, "the wall x = 0"},
                                                             {placed[i].x + r - w, "the wall x = W"},
                                                             {r - placed[i].y, "the wall y = 0"},
                                                             {placed[i].y + r - w, "the wall y = W"}}})
        if (depth > through) through = depth, wall = name;
    if (through > limit)
      errors.push_back(fmt::format("{}: particle at ({:g}, {:g}, {:g}) m, radius {:g} m, reaches {:.3g} of its radius "
                                   "through {}; expected at most [output] max_overlap = {:g}",
                                   where, placed[i].x, placed[i].y, placed[i].z, r, through / r, wall, s.max_overlap));
    if (errors.size() >= max_reported) break;
  }
  if (errors.empty()) overlapping_rows(placed, rows.line, s, errors);
  if (!errors.empty()) throw InputError(errors);
  return from_list(placed, species);
}

// Pairs of an insertion file that overlap beyond [output] max_overlap of the smaller radius (they would fault at
// the first step): a sort of the particles by cell of size 2 r_max, then the 27 neighbour cells of each.
void overlapping_rows(const std::vector<Placed>& placed, const std::vector<std::size_t>& line, const Scenario& s,
                      std::vector<std::string>& errors) {
  const std::size_t n = placed.size();
  if (n < 2) return;
  double r_max = 0;
  for (const Placed& p : placed) r_max = std::max(r_max, p.r);
  const bool periodic = s.lateral == "periodic";
  const std::int64_t nx = std::max<std::int64_t>(1, static_cast<std::int64_t>(s.width / (2 * r_max)));
  const double cell_x = s.width / static_cast<double>(nx), cell_z = 2 * r_max;
  constexpr std::int64_t max_layers = std::int64_t{1} << 30;
  const auto cell_of = [&](const Placed& p) {
    const auto ix = std::clamp<std::int64_t>(static_cast<std::int64_t>(p.x / cell_x), 0, nx - 1);
    const auto iy = std::clamp<std::int64_t>(static_cast<std::int64_t>(p.y / cell_x), 0, nx - 1);
    const auto iz = std::clamp<std::int64_t>(static_cast<std::int64_t>(p.z / cell_z), 0, max_layers);
    return std::array<std::int64_t, 3>{ix, iy, iz};
  };
  const auto key = [&](std::int64_t ix, std::int64_t iy, std::int64_t iz) { return (iz * nx + iy) * nx + ix; };
  std::vector<std::pair<std::int64_t, std::size_t>> sorted(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = cell_of(placed[i]);
    sorted[i] = {key(c[0], c[1], c[2]), i};
  }
  std::sort(sorted.begin(), sorted.end());
  const auto lateral_cells = [&](std::int64_t c) {  // the distinct neighbour columns (wrapped when periodic)
    std::vector<std::int64_t> out;
    for (std::int64_t d = -1; d <= 1; ++d) {
      const std::int64_t v = periodic ? ((c + d) % nx + nx) % nx : c + d;
      if (v >= 0 && v < nx && std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
    }
    return out;
  };
  std::size_t found = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Placed& a = placed[i];
    const auto c = cell_of(a);
    for (std::int64_t iz = std::max<std::int64_t>(0, c[2] - 1); iz <= c[2] + 1; ++iz)
      for (const std::int64_t iy : lateral_cells(c[1]))
        for (const std::int64_t ix : lateral_cells(c[0])) {
          const std::int64_t k = key(ix, iy, iz);
          auto it = std::lower_bound(sorted.begin(), sorted.end(), std::pair<std::int64_t, std::size_t>{k, i + 1});
          for (; it != sorted.end() && it->first == k; ++it) {
            const Placed& b = placed[it->second];
            double dx = a.x - b.x, dy = a.y - b.y;
            if (periodic) dx -= s.width * std::round(dx / s.width), dy -= s.width * std::round(dy / s.width);
            const double dz = a.z - b.z, reach = a.r + b.r;
            const double d2 = dx * dx + dy * dy + dz * dz;
            if (d2 >= reach * reach) continue;
            const double ratio = (reach - std::sqrt(d2)) / std::min(a.r, b.r);
            if (ratio <= s.max_overlap) continue;
            if (++found <= max_reported)
              errors.push_back(fmt::format("{}:{}: particle overlaps the particle of line {} by {:.3g} of the smaller "
                                           "radius; expected at most [output] max_overlap = {:g}",
                                           s.insertion_file, line[i], line[it->second], ratio, s.max_overlap));
          }
        }
  }
  if (found > max_reported)
    errors.push_back(fmt::format("{}: {} more overlapping pairs not shown", s.insertion_file, found - max_reported));
}

}  // namespace

Particles build_particles(const Scenario& s, std::string* report) {
  Particles p = s.insertion_mode == "column"  ? column_placement(s)
                : s.insertion_mode == "file"  ? file_placement(s)
                : s.insertion_mode == "dense" ? dense_placement(s, report)
                                              : random_placement(s);
  std::vector<std::string> errors;  // tracked ids are 0..N-1 here: N is known only now (lognormal sizes, files)
  for (std::size_t k = 0; k < s.track.size(); ++k)
    if (s.track[k] >= static_cast<std::int64_t>(p.size()) && errors.size() < max_reported)
      errors.push_back(fmt::format("{}: [output] track[{}] = {}: no particle has this id; expected an id in [0, {}] "
                                   "({} particles)",
                                   location(s, fmt::format("output.track.{}", k)), k, s.track[k],
                                   p.size() == 0 ? 0 : p.size() - 1, p.size()));
  if (!errors.empty()) throw InputError(errors);
  return p;
}

}  // namespace sedem
