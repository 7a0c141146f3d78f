// Size distributions: exact sampling by number (inverse distribution functions, or rejection under a stated
// bound), the target's shares per bin by quadrature of the number density, and the realised distribution's CSV.
#include "scenario/size_distribution.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "core/units.hpp"

namespace sedem {
namespace {

constexpr std::int64_t max_rejections = 10000000;  // draws in a row outside the truncation or above the envelope
constexpr int continuous_bins = 20;                 // bins of the written lognormal and rosin-rammler distributions
constexpr int quadrature_points = 64;               // midpoints in ln r per bin for the target's shares

double sphere_volume(double r) { return (4.0 / 3.0) * units::pi * r * r * r; }

// A table is usable once the loader has checked it; before (in the cross-key checks of a file with errors) a
// malformed one is treated as one size.
bool is_usable_table(const SizeDistribution& d) {
  return d.radii.size() >= 2 && d.cumulative.size() == d.radii.size() && d.cumulative.back() > 0;
}

bool is_continuous(const SizeDistribution& d) {
  return (d.kind == "table" && is_usable_table(d)) || d.kind == "rosin-rammler" ||
         (d.kind == "lognormal" && d.sigma_ln > 0);
}

// Density of the distribution's basis measure per unit radius, up to a constant factor, at r inside the bounds.
double basis_density(const SizeDistribution& d, double r) {
  if (d.kind == "lognormal") {
    const double x = std::log(r / d.median) / d.sigma_ln;
    return std::exp(-0.5 * x * x) / r;
  }
  if (d.kind == "rosin-rammler") {  // q(x) = n x^(n-1) exp(-x^n), x = d / d63 = 2 r / d63
    const double x = 2 * r / d.d63;
    return d.n * std::pow(x, d.n - 1) * std::exp(-std::pow(x, d.n));
  }
  // table: Q linear in r between the given points, so the density is constant within each interval
  const auto& q = d.cumulative;
  const auto& x = d.radii;
  const std::size_t k = std::min<std::size_t>(
      static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), r) - x.begin()), x.size() - 1);
  const std::size_t i = k == 0 ? 0 : k - 1;
  return (q[i + 1] - q[i]) / (x[i + 1] - x[i]);
}

// Number density of the radius, up to a constant: the basis density, divided by r^3 for a volume basis (a volume
// share q3 dr holds q3 dr / V(r) particles).
double number_density(const SizeDistribution& d, double r) {
  const double q = basis_density(d, r);
  return basis_of(d) == "volume" ? q / (r * r * r) : q;
}

// {integral of the number density, of the number density times r^3} over [a, b]: midpoints in ln r.
std::pair<double, double> number_moments(const SizeDistribution& d, double a, double b) {
  const double la = std::log(a), h = (std::log(b) - la) / quadrature_points;
  double n0 = 0, n3 = 0;
  for (int k = 0; k < quadrature_points; ++k) {
    const double r = std::exp(la + (k + 0.5) * h), w = number_density(d, r) * r * h;
    n0 += w;
    n3 += w * r * r * r;
  }
  return {n0, n3};
}

// Edges of the bins of a continuous distribution (radii, increasing).
std::vector<double> bin_edges(const SizeDistribution& d) {
  if (d.kind == "table") return d.radii;
  const auto [lo, hi] = radius_bounds(d);
  std::vector<double> edges(continuous_bins + 1);
  for (int k = 0; k <= continuous_bins; ++k)
    edges[k] = lo * std::pow(hi / lo, static_cast<double>(k) / continuous_bins);
  edges.back() = hi;
  return edges;
}

// One draw of a continuous distribution by number into r; false when the draw is rejected.
using Draw = std::function<bool(Rng&, double&)>;

Draw lognormal_draw(const SizeDistribution& d) {
  // A truncated volume-based lognormal is, by number, the lognormal of the Hatch-Choate median truncated to the
  // same interval: the truncation test stays on the given median's factors.
  const double median = number_median(d), lo = d.min_factor * d.median, hi = d.max_factor * d.median;
  return [=, sigma = d.sigma_ln](Rng& rng, double& r) {
    r = median * std::exp(sigma * rng.normal());
    return !(r < lo || r > hi);
  };
}

Draw table_draw(const SizeDistribution& d) {
  const std::vector<double>& x = d.radii;
  const std::size_t bins = x.size() - 1;
  if (basis_of(d) == "number") {  // inverse of the piecewise-linear Q0
    return [x, q = d.cumulative](Rng& rng, double& r) {
      const double u = rng.uniform() * q.back();
      const auto k = static_cast<std::size_t>(std::upper_bound(q.begin(), q.end(), u) - q.begin()) - 1;
      r = x[k] + (u - q[k]) / (q[k + 1] - q[k]) * (x[k + 1] - x[k]);
      return true;
    };
  }
  // Q3 linear in r within a bin: number density c / r^3 there, whose distribution function inverts in closed form,
  // F(r) = (1/a^2 - 1/r^2) / (1/a^2 - 1/b^2). Bins are chosen by their number weight (c/2) (1/a^2 - 1/b^2).
  std::vector<double> weight(bins + 1, 0.0);
  for (std::size_t k = 0; k < bins; ++k) {
    const double c = (d.cumulative[k + 1] - d.cumulative[k]) / (x[k + 1] - x[k]);
    weight[k + 1] = weight[k] + 0.5 * c * (1 / (x[k] * x[k]) - 1 / (x[k + 1] * x[k + 1]));
  }
  return [x, weight](Rng& rng, double& r) {
    const double u = rng.uniform() * weight.back();
    const auto k = static_cast<std::size_t>(std::upper_bound(weight.begin(), weight.end(), u) - weight.begin()) - 1;
    const double t = (u - weight[k]) / (weight[k + 1] - weight[k]);
    const double ia = 1 / (x[k] * x[k]), ib = 1 / (x[k + 1] * x[k + 1]);
    r = 1 / std::sqrt(ia - t * (ia - ib));
    return true;
  };
}

// The rosin-rammler envelope of a volume basis: log h(x) = (n-3) ln x - x^n (x = d / d63), and its largest value on
// the truncation [min_factor, max_factor]: at an end or at the stationary point x* = ((n-3)/n)^(1/n) (n > 3).
double rosin_rammler_log_h(double n, double x) { return (n - 3) * std::log(x) - std::pow(x, n); }
double rosin_rammler_log_bound(const SizeDistribution& d) {
  const double n = d.n;
  double bound = std::max(rosin_rammler_log_h(n, d.min_factor), rosin_rammler_log_h(n, d.max_factor));
  if (n > 3) {
    const double x_star = std::pow((n - 3) / n, 1 / n);
    if (x_star > d.min_factor && x_star < d.max_factor) bound = std::max(bound, rosin_rammler_log_h(n, x_star));
  }
  return bound;
}

Draw rosin_rammler_draw(const SizeDistribution& d) {
  const double n = d.n, x_lo = d.min_factor, x_hi = d.max_factor, scale = 0.5 * d.d63;  // x = d / d63
  if (basis_of(d) == "number") {  // inverse of Q0(x) = 1 - exp(-x^n) between the truncation bounds
    const double q_lo = -std::expm1(-std::pow(x_lo, n)), q_hi = -std::expm1(-std::pow(x_hi, n));
    return [=](Rng& rng, double& r) {
      const double q = q_lo + rng.uniform() * (q_hi - q_lo);
      r = scale * std::clamp(std::pow(-std::log1p(-q), 1 / n), x_lo, x_hi);
      return true;
    };
  }
  // By volume: number density q3(x) / x^3 ~ x^(n-4) exp(-x^n). Rejection from the log-uniform proposal ~ 1/x on
  // [x_lo, x_hi]: the ratio h(x) = x^(n-3) exp(-x^n) is bounded by its largest value there, so every accepted draw
  // follows the target exactly (von Neumann's rejection method).
  const double log_bound = rosin_rammler_log_bound(d);
  const double l_lo = std::log(x_lo), l_span = std::log(x_hi) - l_lo;
  return [=](Rng& rng, double& r) {
    const double x = std::exp(l_lo + rng.uniform() * l_span);
    const double accept = std::log(1 - rng.uniform());  // in (-inf, 0]: log of a uniform in (0, 1]
    r = scale * std::clamp(x, x_lo, x_hi);
    return accept <= rosin_rammler_log_h(n, x) - log_bound;
  };
}

Draw make_draw(const SizeDistribution& d) {
  if (d.kind == "table") return table_draw(d);
  if (d.kind == "rosin-rammler") return rosin_rammler_draw(d);
  return lognormal_draw(d);
}

}  // namespace

const std::string& basis_of(const SizeDistribution& d) {
  static const std::string volume = "volume", number = "number";
  if (!d.basis.empty()) return d.basis;
  return d.kind == "lognormal" ? number : volume;
}

std::pair<double, double> radius_bounds(const SizeDistribution& d) {
  if ((d.kind == "discrete" || d.kind == "table") && !d.radii.empty()) {
    const auto [lo, hi] = std::minmax_element(d.radii.begin(), d.radii.end());
    return {*lo, *hi};
  }
  if (d.kind == "lognormal") return {d.min_factor * d.median, d.max_factor * d.median};
  if (d.kind == "rosin-rammler") return {0.5 * d.min_factor * d.d63, 0.5 * d.max_factor * d.d63};
  return {d.radius, d.radius};
}

double number_median(const SizeDistribution& d) {
  if (basis_of(d) == "number") return d.median;
  return d.median * std::exp(-3 * d.sigma_ln * d.sigma_ln);
}

double draw_acceptance(const SizeDistribution& d) {
  const auto phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };  // standard normal distribution
  if (d.kind == "lognormal" && d.sigma_ln > 0) {
    const double shift = std::log(d.median / number_median(d));  // 0 by number, 3 sigma^2 by volume
    return phi((std::log(d.max_factor) + shift) / d.sigma_ln) - phi((std::log(d.min_factor) + shift) / d.sigma_ln);
  }
  if (d.kind != "rosin-rammler" || basis_of(d) != "volume") return 1;
  const double n = d.n, a = std::log(d.min_factor), b = std::log(d.max_factor), log_bound = rosin_rammler_log_bound(d);
  const int steps = 400;  // midpoint rule in ln x
  double mean = 0;
  for (int k = 0; k < steps; ++k)
    mean += std::exp(rosin_rammler_log_h(n, std::exp(a + (k + 0.5) * (b - a) / steps)) - log_bound);
  return mean / steps;
}

double mean_particle_volume(const SizeDistribution& d) {
  if (d.kind == "discrete") {
    if (basis_of(d) == "number") {
      double mean = 0;  // sum f_k V_k
      for (std::size_t k = 0; k < std::min(d.radii.size(), d.fractions.size()); ++k)
        mean += d.fractions[k] * sphere_volume(d.radii[k]);
      return mean > 0 ? mean : sphere_volume(radius_bounds(d).second);
    }
    double inverse = 0;  // sum f_k / V_k = particles per unit solids volume
    for (std::size_t k = 0; k < std::min(d.radii.size(), d.fractions.size()); ++k)
      inverse += d.fractions[k] / sphere_volume(d.radii[k]);
    return inverse > 0 ? 1 / inverse : sphere_volume(radius_bounds(d).second);
  }
  if (d.kind == "lognormal" && basis_of(d) == "number") {
    if (d.sigma_ln == 0) return sphere_volume(d.median);
    const int steps = 400;  // midpoint rule in ln r
    const double a = std::log(d.min_factor), b = std::log(d.max_factor), h = (b - a) / steps;
    double weight = 0, moment = 0;
    for (int k = 0; k < steps; ++k) {
      const double x = a + (k + 0.5) * h, w = std::exp(-0.5 * x * x / (d.sigma_ln * d.sigma_ln));
      weight += w;
      moment += w * sphere_volume(d.median * std::exp(x));
    }
    return weight > 0 ? moment / weight : sphere_volume(d.median);  // a very narrow distribution underflows: mono
  }
  if (!is_continuous(d))
    return sphere_volume(d.kind == "lognormal" ? d.median : d.kind == "table" ? radius_bounds(d).second : d.radius);
  const std::vector<double> edges = bin_edges(d);
  double n0 = 0, n3 = 0;
  for (std::size_t k = 0; k + 1 < edges.size(); ++k) {
    const auto [a, b] = number_moments(d, edges[k], edges[k + 1]);
    n0 += a, n3 += b;
  }
  return n0 > 0 ? sphere_volume(1.0) * n3 / n0 : sphere_volume(radius_bounds(d).second);
}

std::vector<double> species_radii(const Scenario& s, std::size_t k, Rng& rng) {
  const Species& sp = s.species[k];
  const SizeDistribution& d = sp.distribution;
  const double box_volume = s.width * s.width * s.height;
  const double target_volume = sp.volume_fraction * box_volume;
  std::vector<double> radii;
  if (d.kind == "mono") {
    const auto n = sp.count > 0 ? sp.count : std::llround(target_volume / sphere_volume(d.radius));
    radii.assign(static_cast<std::size_t>(n), d.radius);
  } else if (d.kind == "discrete" && basis_of(d) == "number") {
    // Number fractions: with a count, n_k = count f_k; with a volume, N = V / sum f_k V_k particles in all.
    const double mean = mean_particle_volume(d);
    for (std::size_t m = 0; m < d.radii.size(); ++m) {
      const auto n = sp.count > 0 ? std::llround(static_cast<double>(sp.count) * d.fractions[m])
                                  : std::llround(d.fractions[m] * target_volume / mean);
      radii.insert(radii.end(), static_cast<std::size_t>(n), d.radii[m]);
    }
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
  } else {  // drawn one by one by number: lognormal (truncated by rejection), table, rosin-rammler
    const Draw draw = make_draw(d);
    double volume = 0;
    std::int64_t rejected = 0;  // in a row; the loader keeps the accepted share >= 1e-3, so this is a guard
    while (sp.count > 0 ? static_cast<std::int64_t>(radii.size()) < sp.count : volume < target_volume) {
      double r = 0;
      if (!draw(rng, r)) {
        if (++rejected > max_rejections)
          throw InputError(fmt::format("{}: [species.{}.distribution]: {} {} draws in a row fell outside the "
                                       "truncation [min_factor, max_factor]; expected a truncation that keeps draws "
                                       "(widen it or lower sigma_ln)",
                                       location(s, fmt::format("species.{}.distribution", k)), k, max_rejections,
                                       d.kind));
        continue;
      }
      rejected = 0;
      // Stop at the radius that brings the volume closest to the target.
      if (sp.count == 0 && volume + sphere_volume(r) - target_volume > target_volume - volume) break;
      radii.push_back(r);
      volume += sphere_volume(r);
    }
  }
  return radii;
}

std::vector<SizeBin> size_bins(const Scenario& s, std::size_t k, const Particles& p) {
  const SizeDistribution& d = s.species[k].distribution;
  std::vector<SizeBin> bins;
  const bool classes = !is_continuous(d);
  if (d.kind == "discrete") {
    double n_sum = 0, v_sum = 0;
    for (std::size_t m = 0; m < d.radii.size(); ++m) {
      const double v = sphere_volume(d.radii[m]);
      const double number = basis_of(d) == "number" ? d.fractions[m] : d.fractions[m] / v;
      bins.push_back({.lo = d.radii[m], .hi = d.radii[m], .target_number = number, .target_volume = number * v});
      n_sum += number, v_sum += number * v;
    }
    for (SizeBin& b : bins) b.target_number /= n_sum, b.target_volume /= v_sum;
  } else if (classes) {  // mono, or a lognormal of zero width
    const double r = d.kind == "mono" ? d.radius : d.median;
    bins.push_back({.lo = r, .hi = r, .target_number = 1, .target_volume = 1});
  } else {
    const std::vector<double> edges = bin_edges(d);
    double n_sum = 0, v_sum = 0;
    for (std::size_t m = 0; m + 1 < edges.size(); ++m) {
      const auto [n0, n3] = number_moments(d, edges[m], edges[m + 1]);
      bins.push_back({.lo = edges[m], .hi = edges[m + 1], .target_number = n0, .target_volume = n3});
      n_sum += n0, v_sum += n3;
    }
    for (SizeBin& b : bins) b.target_number /= n_sum, b.target_volume /= v_sum;
  }
  std::size_t total = 0;
  double volume = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.species[i] != static_cast<std::int32_t>(k)) continue;
    const double r = p.radius[i];
    std::size_t m = 0;
    if (classes) {  // the nearest class
      for (std::size_t c = 1; c < bins.size(); ++c)
        if (std::abs(bins[c].lo - r) < std::abs(bins[m].lo - r)) m = c;
    } else {
      while (m + 1 < bins.size() && r >= bins[m].hi) ++m;
    }
    ++bins[m].count;
    bins[m].volume += r * r * r;
    ++total;
    volume += r * r * r;
  }
  for (SizeBin& b : bins) {
    b.number = total > 0 ? static_cast<double>(b.count) / static_cast<double>(total) : 0.0;
    b.volume = volume > 0 ? b.volume / volume : 0.0;
  }
  return bins;
}

std::string size_distribution_csv(const Scenario& s, const Particles& p) {
  std::string text =
      "species[text],kind[text],basis[text],d_lo[m],d_hi[m],count[1],number_fraction[1],volume_fraction[1],target_number_fraction[1],"
      "target_volume_fraction[1]\n";
  for (std::size_t k = 0; k < s.species.size(); ++k) {
    const SizeDistribution& d = s.species[k].distribution;
    for (const SizeBin& b : size_bins(s, k, p))
      text += fmt::format("{},{},{},{:.10g},{:.10g},{},{:.10g},{:.10g},{:.10g},{:.10g}\n", s.species[k].name, d.kind,
                          d.kind == "mono" ? "-" : basis_of(d), 2 * b.lo, 2 * b.hi, b.count, b.number, b.volume,
                          b.target_number, b.target_volume);
  }
  return text;
}

}  // namespace sedem
