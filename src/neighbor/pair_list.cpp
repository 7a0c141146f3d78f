// Linked-cell construction of the full Verlet list, and the map from each new pair to its index in the old list.
#include "neighbor/pair_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "parallel/for_each.hpp"

namespace sedem::neighbor {
namespace {

struct Grid {
  int nx = 1, ny = 1, nz = 1;
  double cx = 1, cy = 1, cz = 1, z0 = 0;
  // Cell index of coordinate v (relative to the grid origin) with cell size c, clamped to [0, n); NaN goes to 0.
  static int clamp(double v, double c, int n) {
    const double k = std::floor(v / c);
    return k >= 0 ? (k < n ? static_cast<int>(k) : n - 1) : 0;
  }
  // Periodic index: wrapped into [0, n).
  static int wrap(double v, double c, int n) {
    const double k = std::floor(v / c);
    if (!std::isfinite(k)) return 0;
    const double m = k - n * std::floor(k / n);
    return std::min(n - 1, std::max(0, static_cast<int>(m)));
  }
};

}  // namespace

void PairListBuilder::build(const Particles& p, const Box& box, double skin, double max_radius, PairList& list) {
  const std::size_t n = p.size();
  ++builds_;
  std::swap(old_, list);

  // Grid: cells at least as wide as the largest cutoff, so the 27 surrounding cells hold every candidate.
  const double cell = 2 * max_radius + skin;
  // Non-finite coordinates (a blown-up run, caught by the fault monitor at the next output) are ignored here.
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (double z : p.z)
    if (std::isfinite(z)) {
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
  if (zmin > zmax) zmin = zmax = 0;
  Grid g;
  g.nx = std::max(1, static_cast<int>(std::floor(box.width / cell)));
  g.ny = g.nx;
  g.cx = g.cy = box.width / g.nx;
  g.z0 = zmin;
  // At most ~4 cells per particle in z: particles above the grid are clamped into its top cell, which keeps the
  // search exact (clamping preserves the order in z) and the memory bounded when a few particles fly away.
  const double layers = std::min((zmax - zmin) / cell, 4.0 * static_cast<double>(n) + 16.0);
  g.nz = std::max(1, static_cast<int>(layers) + 1);
  g.cz = cell;
  const std::size_t ncells = static_cast<std::size_t>(g.nx) * g.ny * g.nz;

  auto cell_index = [&](std::size_t i) {
    const int ix = box.periodic ? Grid::wrap(p.x[i], g.cx, g.nx) : Grid::clamp(p.x[i], g.cx, g.nx);
    const int iy = box.periodic ? Grid::wrap(p.y[i], g.cy, g.ny) : Grid::clamp(p.y[i], g.cy, g.ny);
    const int iz = Grid::clamp(p.z[i] - g.z0, g.cz, g.nz);
    return static_cast<std::uint32_t>((static_cast<std::size_t>(iz) * g.ny + iy) * g.nx + ix);
  };

  // Counting sort of particles by cell; stable, so each cell lists its particles in ascending order.
  cell_of_.resize(n);
  cell_start_.assign(ncells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell_of_[i] = cell_index(i);
    ++cell_start_[cell_of_[i] + 1];
  }
  std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
  cell_items_.resize(n);
  {
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) cell_items_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  }

  // The distinct cells around cell c (wrapping laterally when periodic), written to `out`.
  auto stencil = [&](std::uint32_t c, std::array<std::uint32_t, 27>& out) {
    const int ix = static_cast<int>(c % g.nx), iy = static_cast<int>((c / g.nx) % g.ny),
              iz = static_cast<int>(c / (static_cast<std::size_t>(g.nx) * g.ny));
    int count = 0;
    for (int dz = -1; dz <= 1; ++dz) {
      const int jz = iz + dz;
      if (jz < 0 || jz >= g.nz) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        int jy = iy + dy;
        if (box.periodic)
          jy = (jy + g.ny) % g.ny;
        else if (jy < 0 || jy >= g.ny)
          continue;
        for (int dx = -1; dx <= 1; ++dx) {
          int jx = ix + dx;
          if (box.periodic)
            jx = (jx + g.nx) % g.nx;
          else if (jx < 0 || jx >= g.nx)
            continue;
          const auto cj = static_cast<std::uint32_t>((static_cast<std::size_t>(jz) * g.ny + jy) * g.nx + jx);
          if (std::find(out.begin(), out.begin() + count, cj) == out.begin() + count) out[count++] = cj;
        }
      }
    }
    return count;
  };

  // For row i, call visit(j) for every j within the cutoff, in a fixed order.
  auto for_each_neighbor = [&](std::size_t i, auto&& visit) {
    std::array<std::uint32_t, 27> cells;
    const int nc = stencil(cell_of_[i], cells);
    const double xi = p.x[i], yi = p.y[i], zi = p.z[i], ri = p.radius[i];
    for (int k = 0; k < nc; ++k) {
      for (std::uint32_t a = cell_start_[cells[k]]; a < cell_start_[cells[k] + 1]; ++a) {
        const std::uint32_t j = cell_items_[a];
        if (j == i) continue;
        const double dx = wrap_delta(xi - p.x[j], box), dy = wrap_delta(yi - p.y[j], box), dz = zi - p.z[j];
        const double cut = ri + p.radius[j] + skin;
        if (dx * dx + dy * dy + dz * dz < cut * cut) visit(j);
      }
    }
  };

  const std::int64_t* const id = p.id.size() == n ? p.id.data() : nullptr;
  auto by_id = [id](std::uint32_t a, std::uint32_t b) { return id ? id[a] < id[b] : a < b; };
  list.offsets.assign(n + 1, 0);
  parallel::for_each(n, [&](std::size_t i) {
    std::uint32_t count = 0;
    for_each_neighbor(i, [&](std::uint32_t) { ++count; });
    list.offsets[i + 1] = count;
  });
  std::partial_sum(list.offsets.begin(), list.offsets.end(), list.offsets.begin());
  const std::size_t total = list.offsets[n];
  list.neighbors.resize(total);
  carried_.assign(total, kNone);
  const bool has_old = old_.offsets.size() == n + 1;

  parallel::for_each(n, [&](std::size_t i) {
    std::uint32_t* row = list.neighbors.data() + list.offsets[i];
    std::uint32_t k = 0;
    for_each_neighbor(i, [&](std::uint32_t j) { row[k++] = j; });
    std::sort(row, row + k, by_id);
    if (!has_old) return;
    // Merge with the old row (both in ascending id): each surviving pair's entry before the build.
    std::uint32_t a = old_.offsets[i];
    const std::uint32_t a_end = old_.offsets[i + 1];
    for (std::uint32_t b = list.offsets[i]; b < list.offsets[i + 1] && a < a_end; ++b) {
      while (a < a_end && by_id(old_.neighbors[a], list.neighbors[b])) ++a;
      if (a < a_end && old_.neighbors[a] == list.neighbors[b]) carried_[b] = a;
    }
  });
  link_pairs(list, id);
  if (has_old) {  // per pair: the old index of each surviving pair (an upper entry continues an upper entry)
    std::vector<std::uint32_t> pair_from(list.pair_count, kNone);
    parallel::for_each(n, [&](std::size_t i) {
      for (std::uint32_t k = list.upper[i]; k < list.offsets[i + 1]; ++k)
        if (carried_[k] != kNone) pair_from[list.slot[k]] = old_.slot[carried_[k]];
    });
    carried_ = std::move(pair_from);
  } else {
    carried_.assign(list.pair_count, kNone);
  }
  old_ = PairList{};  // the previous list is not kept between builds (memory)
}

void link_pairs(PairList& list, const std::int64_t* id) {
  const std::size_t n = list.offsets.empty() ? 0 : list.offsets.size() - 1;
  list.upper.resize(n);
  auto key = [id](std::uint32_t j) { return id ? id[j] : static_cast<std::int64_t>(j); };
  parallel::for_each(n, [&](std::size_t i) {
    const auto* row = list.neighbors.data();
    const std::int64_t own = key(static_cast<std::uint32_t>(i));
    list.upper[i] = static_cast<std::uint32_t>(
        std::partition_point(row + list.offsets[i], row + list.offsets[i + 1],
                             [&](std::uint32_t j) { return key(j) <= own; }) -
        row);
  });
  // The pairs numbered in list order: row i's upper entries take the slots after those of rows < i; a lower entry
  // takes the slot of the same pair's entry in the other row (an upper entry there).
  list.slot.resize(list.entries());
  std::uint32_t next = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = list.upper[i]; k < list.offsets[i + 1]; ++k) list.slot[k] = next++;
  list.pair_count = next;
  parallel::for_each(n, [&](std::size_t i) {
    const std::int64_t own = key(static_cast<std::uint32_t>(i));
    for (std::uint32_t k = list.offsets[i]; k < list.upper[i]; ++k) {
      const std::uint32_t j = list.neighbors[k];
      const auto* first = list.neighbors.data() + list.offsets[j];
      const auto* last = list.neighbors.data() + list.offsets[j + 1];
      const auto* at = std::partition_point(first, last, [&](std::uint32_t m) { return key(m) < own; });
      list.slot[k] = list.slot[at - list.neighbors.data()];
    }
  });
}

void permute_rows(PairList& list, const std::vector<std::uint32_t>& from, const std::int64_t* id,
                  std::vector<std::uint32_t>& pair_from) {
  const std::size_t n = from.size();
  std::vector<std::uint32_t> to(n);
  for (std::size_t r = 0; r < n; ++r) to[from[r]] = static_cast<std::uint32_t>(r);
  std::vector<std::uint32_t> offsets(n + 1, 0);
  for (std::size_t r = 0; r < n; ++r) offsets[r + 1] = offsets[r] + (list.offsets[from[r] + 1] - list.offsets[from[r]]);
  std::vector<std::uint32_t> neighbors(list.entries());
  for (std::size_t r = 0; r < n; ++r) {
    const std::uint32_t old_begin = list.offsets[from[r]];
    for (std::uint32_t k = offsets[r]; k < offsets[r + 1]; ++k)
      neighbors[k] = to[list.neighbors[old_begin + (k - offsets[r])]];
  }
  const std::vector<std::uint32_t> old_slot = std::move(list.slot);
  const std::vector<std::uint32_t> old_offsets = std::move(list.offsets);
  list.offsets = std::move(offsets);
  list.neighbors = std::move(neighbors);
  link_pairs(list, id);
  // A row keeps its entries in order, and an upper entry stays upper (the ids do not change).
  pair_from.resize(list.pair_count);
  for (std::size_t r = 0; r < n; ++r)
    for (std::uint32_t k = list.upper[r]; k < list.offsets[r + 1]; ++k)
      pair_from[list.slot[k]] = old_slot[old_offsets[from[r]] + (k - list.offsets[r])];
}

}  // namespace sedem::neighbor
