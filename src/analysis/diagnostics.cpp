// Diagnostics of a packing (PHYSICS.md §10). Volumes are exact: sphere–slab volumes from the spherical-cap
// integral, sphere–box volumes from a closed form of the part of a ball beyond three orthogonal planes combined
// over the box's corners, so porosities need no sampling and no quadrature.
#include "analysis/diagnostics.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/units.hpp"

namespace sedem::analysis {
namespace {

constexpr double kPi = units::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSameSize = 1e-9;  // radii within this relative spread count as one size

double ball_volume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

// Sphere–box volumes. A quadrature over z of the disk–rectangle area converges only algebraically at the
// integrand's kinks (a (t - t_k)^{3/2} edge where the disk touches a face) and slowly when a face passes near the
// centre, so the volume is done in closed form instead. Part of the unit ball beyond x = a, y = b, z = c (a, b, c >=
// 0, depth = 1 - a^2 - b^2 - c^2 > 0): integrating y from b to the surface leaves, over the quarter disk x >= a,
// z >= c, x^2 + z^2 <= 1 - b^2, the height sqrt(1 - x^2 - z^2) - b. In polar coordinates (s, theta) of the (x, z)
// plane the radial integral is F(s0) = (1/3)(1 - s0^2)^{3/2} - (b/2)(1 - s0^2) + b^3/6 with s0 the distance to the
// quarter disk's straight edge. This function is the angular integral of F along the edge x = a (s0 = a/cos theta,
// from the corner's direction to the rim); with u = tan theta and q = 1 - a^2 (1 + u^2),
//   integral (1 - s0^2)^{3/2} dtheta = atan(u/sqrt q) - (a(3 - a^2)/2) asin(a u/sqrt(1 - a^2)) - (a^2/2) u sqrt q,
// integral (1 - s0^2) dtheta = theta - a^2 u. The part along z = c is the same with a and c swapped. The differences
// between the two ends are written as single atan2 of quantities already factored by depth, so that nothing cancels
// when the corner lies near the sphere or a plane passes near the centre.
double corner_edge_part(double a, double b, double c, double depth) {
  const double s_c = std::sqrt(c * c + depth);  // = sqrt(1 - a^2 - b^2): the rim's z on the edge x = a, y = b
  const double s_b = std::sqrt(b * b + depth);  // = sqrt(1 - a^2 - c^2): the sphere's y above the corner (a, c)
  const double e = depth * (1 - a * a) / (s_c * s_b + b * c);  // = s_c s_b - b c
  // Rim minus corner direction of atan(u/sqrt q), asin(a u/sqrt(1 - a^2)) and a^2 u sqrt q, i.e.
  // atan2(s_c, a b) - atan2(c, a s_b), atan2(s_c, b) - atan2(c, s_b) and a (b s_c - c s_b).
  const double t_atan = std::atan2(a * e, a * a * b * s_b + c * s_c);
  const double t_asin = std::atan2(e, b * s_b + c * s_c);
  const double mixed = b * s_c + c * s_b;
  const double t_alg = mixed > 0 ? depth * (b * b - c * c) / mixed : 0.0;  // = b s_c - c s_b
  const double tan_part = a * depth / (s_c + c);                           // a^2 (u_rim - u_corner) = a (s_c - c)
  const double angle = std::atan2(tan_part, a * a + c * s_c);              // theta_rim - theta_corner
  const double power_part = (t_atan - 0.5 * a * (3 - a * a) * t_asin - 0.5 * a * t_alg) / 3;
  return power_part - 0.5 * b * (angle - tan_part) + b * b * b / 6 * angle;
}

// Volume of the unit ball in {x >= a, y >= b, z >= c} for a, b, c >= 0.
double unit_corner_volume(double a, double b, double c) {
  const double depth = 1 - a * a - b * b - c * c;
  if (!(depth > 0)) return 0;
  // Corner on the y axis: a quarter of the cap above y = b, (pi/12)(1-b)^2(2+b); the general form needs a
  // direction for the corner in the (x, z) plane.
  if (a == 0 && c == 0) return kPi / 12 * (1 - b) * (1 - b) * (2 + b);
  return corner_edge_part(a, b, c, depth) + corner_edge_part(c, b, a, depth);
}

// Volume of the unit ball in {x >= q0, y >= q1, z >= q2}, q_k in [-inf, 1]; -inf means no bound. A negative bound is
// reflected: {x >= q} = {all x} - {x' >= -q} with x' = -x; an absent bound doubles the part with x >= 0.
double unit_beyond(std::array<double, 3> q) {
  for (std::size_t k = 0; k < 3; ++k) {
    if (q[k] < 0 && q[k] > -kInf) {
      std::array<double, 3> without = q, mirrored = q;
      without[k] = -kInf;
      mirrored[k] = -q[k];
      return unit_beyond(without) - unit_beyond(mirrored);
    }
  }
  double factor = 1;
  for (double& v : q) {
    if (v == -kInf) {
      factor *= 2;
      v = 0;
    }
  }
  return factor * unit_corner_volume(q[0], q[1], q[2]);
}

// Union–find over particle indices (path halving; union by size, ties to the lower index): deterministic, and the
// components' sizes do not depend on the order of the edges at all.
class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n), size_(n, 1) { std::iota(parent_.begin(), parent_.end(), 0); }
  std::size_t find(std::size_t i) {
    while (parent_[i] != i) {
      parent_[i] = parent_[parent_[i]];
      i = parent_[i];
    }
    return i;
  }
  void unite(std::size_t i, std::size_t j) {
    i = find(i);
    j = find(j);
    if (i == j) return;
    if (size_[i] < size_[j] || (size_[i] == size_[j] && j < i)) std::swap(i, j);
    parent_[j] = i;
    size_[i] += size_[j];
  }
  std::size_t size_of_root(std::size_t i) const { return size_[i]; }
  bool is_root(std::size_t i) const { return parent_[i] == i; }

 private:
  std::vector<std::size_t> parent_, size_;
};

}  // namespace

double Region::volume() const {
  const double dx = x1 - x0, dy = y1 - y0, dz = z1 - z0;
  return dx > 0 && dy > 0 && dz > 0 ? dx * dy * dz : 0.0;
}

double sphere_slab_volume(double zc, double r, double z0, double z1) {
  const double a = std::max(z0 - zc, -r), b = std::min(z1 - zc, r);  // slab relative to the centre, clipped
  if (!(b > a)) return 0;
  // pi * integral_a^b (r^2 - t^2) dt = (pi/3)(b-a)(3r^2 - a^2 - ab - b^2); the bracket is written as a sum of
  // non-negative terms, (3/2)[(r^2-a^2) + (r^2-b^2)] + (a-b)^2/2, so thin caps near a pole keep full precision.
  const double bracket = 1.5 * ((r - a) * (r + a) + (r - b) * (r + b)) + 0.5 * (b - a) * (b - a);
  return kPi / 3 * (b - a) * bracket;
}

double sphere_box_volume(double xc, double yc, double zc, double r, const Region& box) {
  if (!(r > 0)) return 0;
  const std::array<double, 3> centre{xc, yc, zc};
  const std::array<double, 3> box_lo{box.x0, box.y0, box.z0}, box_hi{box.x1, box.y1, box.z1};
  std::array<double, 3> lo{}, hi{};  // box faces relative to the centre, in radii
  std::array<bool, 3> lo_cuts{}, hi_cuts{};
  int cut_axes = 0;
  std::size_t cut_axis = 0;
  double corner_sq = 0;  // squared distance (in radii) of the box corner farthest from the centre
  for (std::size_t k = 0; k < 3; ++k) {
    lo[k] = (box_lo[k] - centre[k]) / r;
    hi[k] = (box_hi[k] - centre[k]) / r;
    if (!(hi[k] > lo[k]) || hi[k] <= -1 || lo[k] >= 1) return 0;  // empty box or no overlap along this axis
    lo_cuts[k] = lo[k] > -1;
    hi_cuts[k] = hi[k] < 1;
    if (lo_cuts[k] || hi_cuts[k]) {
      ++cut_axes;
      cut_axis = k;
    }
    corner_sq += std::max(lo[k] * lo[k], hi[k] * hi[k]);
  }
  if (cut_axes == 0) return ball_volume(r);
  // Cut along one axis only (in particular a sphere laterally inside the box): a slab along that axis.
  if (cut_axes == 1) return sphere_slab_volume(centre[cut_axis], r, box_lo[cut_axis], box_hi[cut_axis]);
  if (corner_sq <= 1) return box.volume();  // the whole box lies inside the sphere
  // Inclusion–exclusion over the box's corners: 1[lo <= x < hi] = 1[x >= lo] - 1[x >= hi] per axis, where a face
  // outside the sphere is dropped (lower: no bound; upper: the term vanishes).
  double sum = 0;
  for (unsigned mask = 0; mask < 8; ++mask) {
    std::array<double, 3> q{};
    double sign = 1;
    bool vanishes = false;
    for (std::size_t k = 0; k < 3; ++k) {
      if (mask & (1u << k)) {
        if (!hi_cuts[k]) vanishes = true;
        q[k] = hi[k];
        sign = -sign;
      } else {
        q[k] = lo_cuts[k] ? lo[k] : -kInf;
      }
    }
    if (!vanishes) sum += sign * unit_beyond(q);
  }
  const double volume = sum * r * r * r;
  return std::clamp(volume, 0.0, std::min(ball_volume(r), box.volume()));
}

double solid_volume(const Particles& p, const Region& region, bool full_width) {
  double total = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i];
    if (!(p.z[i] + r > region.z0 && p.z[i] - r < region.z1)) continue;
    if (full_width) {
      total += sphere_slab_volume(p.z[i], r, region.z0, region.z1);
    } else {
      if (!(p.x[i] + r > region.x0 && p.x[i] - r < region.x1 && p.y[i] + r > region.y0 && p.y[i] - r < region.y1))
        continue;
      total += sphere_box_volume(p.x[i], p.y[i], p.z[i], r, region);
    }
  }
  return total;
}

Profile concentration_profile(const Particles& p, double width, double bin, std::size_t bins, int species_count) {
  assert(width > 0 && bin > 0);
  Profile profile;
  profile.bin = bin;
  profile.z.resize(bins);
  for (std::size_t k = 0; k < bins; ++k) profile.z[k] = (static_cast<double>(k) + 0.5) * bin;
  profile.concentration.assign(bins, 0.0);
  profile.by_species.assign(static_cast<std::size_t>(std::max(species_count, 0)), std::vector<double>(bins, 0.0));
  if (bins == 0) return profile;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int s = i < p.species.size() ? p.species[i] : -1;
    std::vector<double>* species =
        s >= 0 && s < species_count ? &profile.by_species[static_cast<std::size_t>(s)] : nullptr;
    for_each_slab_part(p.z[i], p.radius[i], bin, bins, [&](std::size_t k, double v) {
      profile.concentration[k] += v;
      if (species) (*species)[k] += v;
    });
  }
  const double slab_volume = width * width * bin;
  for (double& c : profile.concentration) c /= slab_volume;
  for (auto& row : profile.by_species)
    for (double& c : row) c /= slab_volume;
  return profile;
}

double sediment_height(const Profile& profile, double c_star) {
  const auto& c = profile.concentration;
  for (std::size_t k = c.size(); k-- > 0;) {
    if (!(c[k] >= c_star)) continue;
    // Highest slab at or above C*: its centre, moved towards the next centre to where the straight line between
    // the two values crosses C*. The top slab has no neighbour above, so it gives its own centre.
    if (k + 1 == c.size()) return profile.z[k];
    const double fraction = (c[k] - c_star) / (c[k] - c[k + 1]);  // c[k+1] < C* <= c[k]: in [0, 1)
    return profile.z[k] + fraction * (profile.z[k + 1] - profile.z[k]);
  }
  return 0;
}

Clusters find_clusters(std::size_t n, const std::vector<std::uint8_t>& selected,
                       const std::vector<std::pair<std::uint32_t, std::uint32_t>>& contacts) {
  assert(selected.size() == n);
  DisjointSets sets(n);
  for (const auto& [i, j] : contacts) {
    if (i >= n || j >= n || !selected[i] || !selected[j]) continue;
    sets.unite(i, j);
  }
  Clusters clusters;
  std::size_t members = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!selected[i] || !sets.is_root(i)) continue;
    const std::size_t size = sets.size_of_root(i);
    if (size < 2) continue;
    ++clusters.count;
    members += size;
    clusters.largest = std::max(clusters.largest, static_cast<std::int64_t>(size));
  }
  if (clusters.count > 0) clusters.mean_size = static_cast<double>(members) / static_cast<double>(clusters.count);
  return clusters;
}

double coarse_threshold(const Particles& p) {
  if (p.size() == 0) return kInf;
  std::vector<double> radii = p.radius;
  std::sort(radii.begin(), radii.end());
  if (radii.back() <= radii.front() * (1 + kSameSize)) return kInf;
  // Distinct sizes: a new size starts where a radius exceeds the first radius of the current one by 1e-9 relative.
  std::size_t sizes = 1;
  for (std::size_t i = 1, start = 0; i < radii.size(); ++i) {
    if (radii[i] > radii[start] * (1 + kSameSize)) {
      ++sizes;
      start = i;
    }
  }
  // Discrete: two sizes, or a few (<= 16) each held on average by two or more particles.
  if (sizes == 2 || (sizes <= 16 && 2 * sizes <= radii.size())) return 0.5 * (radii.front() + radii.back());
  // Continuous: the smallest radius at which the cumulative solid volume reaches half the total.
  double total = 0;
  for (double r : radii) total += r * r * r;
  double cumulative = 0;
  for (double r : radii) {
    cumulative += r * r * r;
    if (cumulative >= 0.5 * total) return r;
  }
  return radii.back();
}

double coarse_fraction(const Particles& p, double threshold, double z0, double z1) {
  double coarse = 0, total = 0;  // solid volumes / (4 pi / 3)
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!(p.z[i] >= z0 && p.z[i] < z1)) continue;
    const double r = p.radius[i], v = r * r * r;
    total += v;
    if (r > threshold) coarse += v;
  }
  return total > 0 ? coarse / total : kNaN;
}

Diagnostics compute_diagnostics(const Particles& p, const std::vector<std::int32_t>& contacts,
                                const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs,
                                const DiagnosticSettings& settings) {
  assert(settings.width > 0 && settings.diameter > 0);
  assert(contacts.size() == p.size());
  const std::size_t n = p.size();
  const double w = settings.width, d = settings.diameter;
  Diagnostics out;

  const auto bins = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(std::max(settings.z_max, 0.0) / d)));
  const double h = sediment_height(concentration_profile(p, w, d, bins, 0), settings.c_star);
  out.sediment_height = h;

  out.porosity_full = h > 0 ? 1 - solid_volume(p, {0, w, 0, w, 0, h}, true) / (w * w * h) : kNaN;
  // Bulk: 3d above the floor and below H_sed, 2d from the side walls (none with periodic sides, which also means
  // particles whose centres lie outside [0, W] laterally still count fully).
  const double margin = settings.periodic ? 0.0 : 2 * d;
  const Region bulk{margin, w - margin, margin, w - margin, 3 * d, h - 3 * d};
  const double bulk_volume = bulk.volume();
  out.porosity_bulk = bulk_volume > 0 ? 1 - solid_volume(p, bulk, settings.periodic) / bulk_volume : kNaN;

  double layer_top = 0;
  std::vector<double> suspended;
  std::vector<std::uint8_t> above(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (i < contacts.size() && contacts[i] > 5) layer_top = std::max(layer_top, p.z[i] + p.radius[i]);
    if (p.z[i] > h) {
      suspended.push_back(p.z[i]);
      above[i] = 1;
    }
  }
  out.paper_layer_height = layer_top;
  // Nearest-rank 99th percentile: the ceil(0.99 m)-th smallest of the m suspended centres.
  if (!suspended.empty()) {
    const std::size_t m = suspended.size(), rank = (99 * m + 99) / 100;
    const auto it = suspended.begin() + static_cast<std::ptrdiff_t>(rank - 1);
    std::nth_element(suspended.begin(), it, suspended.end());
    out.suspension_interface = *it;
  }
  out.clusters = find_clusters(n, above, pairs);

  const double threshold = coarse_threshold(p);
  out.segregation_index = std::isinf(threshold)
                              ? kNaN
                              : coarse_fraction(p, threshold, 0, 0.5 * h) - coarse_fraction(p, threshold, 0.5 * h, h);
  return out;
}

std::vector<double> particle_pressure(const Particles& p, const std::vector<double>& elastic_sum) {
  assert(elastic_sum.size() == p.size());
  std::vector<double> pressure(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i];
    pressure[i] = elastic_sum[i] / (4 * kPi * r * r);
  }
  return pressure;
}

double floor_supported_fraction(const Particles& p, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs) {
  const std::size_t n = p.size();
  if (n == 0) return 1;
  // Union-find over the touching pairs, the floor as element n.
  std::vector<std::size_t> parent(n + 1);
  for (std::size_t i = 0; i <= n; ++i) parent[i] = i;
  const auto root = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  const auto join = [&](std::size_t a, std::size_t b) {
    a = root(a), b = root(b);
    if (a != b) parent[a] = b;
  };
  for (std::size_t i = 0; i < n; ++i)
    if (p.z[i] < p.radius[i]) join(i, n);
  for (const auto& [i, j] : pairs) join(i, j);
  std::size_t supported = 0;
  for (std::size_t i = 0; i < n; ++i) supported += root(i) == root(n) ? 1 : 0;
  return static_cast<double>(supported) / static_cast<double>(n);
}

}  // namespace sedem::analysis
