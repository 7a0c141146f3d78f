// Dense packing by radius growth and overlap relaxation on a cell list rebuilt every sweep (the thread team's loops,
// deterministic for any thread count).
#include "scenario/dense_packing.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/random.hpp"
#include "core/units.hpp"
#include "parallel/for_each.hpp"

namespace sedem {
namespace {

constexpr double start_concentration = 0.2;  // solids fraction at the scaled radii of the first sweep [1]
constexpr double growth = 2e-3;              // relative rise of the radius scale per sweep [1]
constexpr double grow_below = 5e-2;          // grow while the largest overlap is below this fraction of a radius [1]
// Each particle moves by this fraction of each of its overlaps: 1.8 x the half of a plain Jacobi step (over-relaxed;
// 0.5 needs about 2.5x the sweeps at C = 0.52, one size, walls).
constexpr double push_fraction = 0.9;

// Particles sorted by cell (counting sort), cells of at least the largest contact distance.
class Cells {
 public:
  Cells(const DenseBox& box, double cell, const std::vector<double>& x, const std::vector<double>& y,
        const std::vector<double>& z)
      : periodic_(box.periodic) {
    nx_ = std::max(1, static_cast<int>(box.width / cell));
    nz_ = std::max(1, static_cast<int>(box.height / cell));
    size_x_ = box.width / nx_;
    size_z_ = box.height / nz_;
    const std::size_t n = x.size();
    cell_.resize(n);
    start_.assign(static_cast<std::size_t>(nx_) * nx_ * nz_ + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      cell_[i] = key(index(x[i], size_x_, nx_), index(y[i], size_x_, nx_), index(z[i], size_z_, nz_));
      ++start_[cell_[i] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    order_.resize(n);
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order_[fill[cell_[i]]++] = i;
  }

  // Calls f(j) for every particle j in the cells around (x, y, z), each cell once.
  template <class F>
  void around(double x, double y, double z, F&& f) const {
    const int cx = index(x, size_x_, nx_), cy = index(y, size_x_, nx_), cz = index(z, size_z_, nz_);
    std::array<int, 3> xs{}, ys{};
    const int nxs = lateral(cx, xs), nys = lateral(cy, ys);
    for (int iz = std::max(0, cz - 1); iz <= std::min(nz_ - 1, cz + 1); ++iz)
      for (int b = 0; b < nys; ++b)
        for (int a = 0; a < nxs; ++a) {
          const std::size_t c = key(xs[a], ys[b], iz);
          for (std::size_t k = start_[c]; k < start_[c + 1]; ++k) f(order_[k]);
        }
  }

 private:
  static int index(double v, double size, int n) { return std::clamp(static_cast<int>(v / size), 0, n - 1); }
  std::size_t key(int ix, int iy, int iz) const {
    return (static_cast<std::size_t>(iz) * nx_ + static_cast<std::size_t>(iy)) * nx_ + static_cast<std::size_t>(ix);
  }
  int lateral(int c, std::array<int, 3>& out) const {  // the distinct neighbour columns, wrapped when periodic
    int count = 0;
    for (int d = -1; d <= 1; ++d) {
      int v = c + d;
      if (periodic_) v = ((v % nx_) + nx_) % nx_;
      if (v < 0 || v >= nx_ || std::find(out.begin(), out.begin() + count, v) != out.begin() + count) continue;
      out[count++] = v;
    }
    return count;
  }

  bool periodic_;
  int nx_ = 1, nz_ = 1;
  double size_x_ = 1, size_z_ = 1;
  std::vector<std::size_t> cell_, start_, order_;
};

double wrap_delta(double d, double width, bool periodic) {
  return periodic ? d - width * std::round(d / width) : d;
}

}  // namespace

DensePacking dense_packing(const std::vector<double>& radii, const DenseBox& box, Rng& rng) {
  const std::size_t n = radii.size();
  DensePacking out;
  out.x.resize(n), out.y.resize(n), out.z.resize(n);
  if (n == 0) return out;
  std::vector<double> a(n);  // contact radius: half the gap added to each
  double volume = 0, a_max = 0;
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = radii[i] + 0.5 * box.gap;
    a_max = std::max(a_max, a[i]);
    volume += (4.0 / 3.0) * units::pi * a[i] * a[i] * a[i];
  }
  const double box_volume = box.width * box.width * box.height;
  out.concentration = volume / box_volume;  // at the contact radii, reset to the true radii below
  const auto lo_xy = [&](double r) { return box.periodic ? 0.0 : r; };
  const auto hi_xy = [&](double r) { return box.periodic ? box.width : box.width - r; };
  for (std::size_t i = 0; i < n; ++i) {
    out.x[i] = rng.uniform(lo_xy(a[i]), hi_xy(a[i]));
    out.y[i] = rng.uniform(lo_xy(a[i]), hi_xy(a[i]));
    out.z[i] = rng.uniform(a[i], box.height - a[i]);
  }
  double scale = std::min(1.0, std::cbrt(start_concentration / out.concentration));
  std::vector<double> dx(n), dy(n), dz(n);
  for (out.sweeps = 1; out.sweeps <= box.max_sweeps; ++out.sweeps) {
    const Cells cells(box, 2 * scale * a_max, out.x, out.y, out.z);
    // Each particle's displacement from the positions of the sweep's start, on the thread team: every i writes only
    // its own entries and the reductions are maxima, so the result does not depend on the thread count.
    const auto maxima = parallel::max_reduce_range<2>(n, {0.0, 0.0}, [&](std::size_t begin, std::size_t end,
                                                                        std::array<double, 2>& acc) {
      for (std::size_t i = begin; i < end; ++i) {
        double sx = 0, sy = 0, sz = 0;
        cells.around(out.x[i], out.y[i], out.z[i], [&](std::size_t j) {
          if (j == i) return;
          const double ex = wrap_delta(out.x[i] - out.x[j], box.width, box.periodic);
          const double ey = wrap_delta(out.y[i] - out.y[j], box.width, box.periodic);
          const double ez = out.z[i] - out.z[j], reach = scale * (a[i] + a[j]);
          const double d2 = ex * ex + ey * ey + ez * ez;
          if (d2 >= reach * reach) return;
          const double d = std::sqrt(d2), overlap = reach - d;
          acc[0] = std::max(acc[0], overlap / (scale * std::min(a[i], a[j])));
          acc[1] = std::max(acc[1], overlap);
          if (d > 0) {
            const double push = push_fraction * overlap / d;
            sx += push * ex, sy += push * ey, sz += push * ez;
          } else {  // coincident centres: apart along z by the lower index
            sz += (i < j ? -push_fraction : push_fraction) * overlap;
          }
        });
        dx[i] = sx, dy[i] = sy, dz[i] = sz;
        const double r = scale * a[i];  // a wall closer than the contact radius (clamped below)
        double wall = std::max(r - out.z[i], out.z[i] + r - box.height);
        if (!box.periodic)
          for (const double c : {out.x[i], out.y[i]}) wall = std::max({wall, r - c, c + r - box.width});
        acc[1] = std::max(acc[1], wall);
      }
    });
    const double worst = maxima[0];        // largest overlap / the smaller scaled contact radius
    const double worst_final = maxima[1];  // largest overlap at the full contact radii, walls included [m]
    const bool at_full_size = scale == 1.0;
    if (at_full_size && worst_final <= 0.5 * box.gap) {
      out.converged = true;
      break;
    }
    parallel::for_each(n, [&](std::size_t i) {
      const double r = scale * a[i];
      out.x[i] += dx[i], out.y[i] += dy[i], out.z[i] += dz[i];
      if (box.periodic) {
        out.x[i] -= box.width * std::floor(out.x[i] / box.width);
        out.y[i] -= box.width * std::floor(out.y[i] / box.width);
      } else {
        out.x[i] = std::clamp(out.x[i], r, box.width - r);
        out.y[i] = std::clamp(out.y[i], r, box.width - r);
      }
      out.z[i] = std::clamp(out.z[i], r, box.height - r);
    });
    if (!at_full_size && worst < grow_below) scale = std::min(1.0, scale * (1 + growth));
  }
  if (!out.converged) out.sweeps = box.max_sweeps;

  // The result at the true radii: the largest overlap (pairs and walls) and the smallest surface gap.
  const Cells cells(box, 2 * a_max, out.x, out.y, out.z);
  double true_volume = 0;
  out.min_gap = box.height;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = radii[i];
    true_volume += (4.0 / 3.0) * units::pi * r * r * r;
    double wall = r - out.z[i];
    wall = std::max(wall, out.z[i] + r - box.height);
    if (!box.periodic)
      for (const double c : {out.x[i], out.y[i]}) wall = std::max({wall, r - c, c + r - box.width});
    out.max_overlap = std::max(out.max_overlap, wall / r);
    cells.around(out.x[i], out.y[i], out.z[i], [&](std::size_t j) {
      if (j <= i) return;
      const double ex = wrap_delta(out.x[i] - out.x[j], box.width, box.periodic);
      const double ey = wrap_delta(out.y[i] - out.y[j], box.width, box.periodic);
      const double ez = out.z[i] - out.z[j];
      const double surface = std::sqrt(ex * ex + ey * ey + ez * ez) - r - radii[j];
      out.min_gap = std::min(out.min_gap, surface);
      out.max_overlap = std::max(out.max_overlap, -surface / std::min(r, radii[j]));
    });
  }
  out.concentration = true_volume / box_volume;
  return out;
}

}  // namespace sedem
