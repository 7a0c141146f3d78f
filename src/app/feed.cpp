// The continuous feed: the solids volume due per step, each fed particle's species, radius and place (its own random
// stream of the run's seed, so that a resumed run feeds the same particles), and the batch added to the System.
#include "app/feed.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "core/units.hpp"
#include "scenario/size_distribution.hpp"

namespace sedem::app {
namespace {

constexpr int kTries = 200;          // candidate places per particle and step
constexpr double kStuckVolumes = 50;  // owed volume, in mean particle volumes, at which the feed gives up

double sphere_volume(double r) { return 4.0 / 3.0 * units::pi * r * r * r; }

// The seed of fed particle k: a splitmix64 step of the run's seed and k (independent streams).
std::uint64_t particle_seed(std::uint64_t seed, std::int64_t k) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(k) + 0xFEEDull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// One radius of a distribution, by number.
double one_radius(const Scenario& single, std::size_t k, Rng& rng) {
  const SizeDistribution& d = single.species[k].distribution;
  if (d.kind == "mono") return d.radius;
  if (d.kind == "discrete") {  // the class by its number share
    std::vector<double> share(d.radii.size());
    for (std::size_t m = 0; m < d.radii.size(); ++m)
      share[m] = basis_of(d) == "number" ? d.fractions[m] : d.fractions[m] / sphere_volume(d.radii[m]);
    double u = rng.uniform() * std::accumulate(share.begin(), share.end(), 0.0);
    for (std::size_t m = 0; m < share.size(); ++m)
      if ((u -= share[m]) < 0) return d.radii[m];
    return d.radii.back();
  }
  return species_radii(single, k, rng).front();  // drawn kinds: one draw with count = 1
}

}  // namespace

Feed::Feed(const Scenario& s, FeedProgress at) : s_(s), at_(at) {
  active_ = s.feed_rate > 0 || s.feed_filtration;
  if (!active_) return;
  // A particle of species k with probability proportional to its volume share over its mean particle volume: the
  // fed solids have the species' volume shares of the initial suspension.
  const std::size_t ns = std::max<std::size_t>(1, s.species.size());
  double total = 0;
  for (std::size_t k = 0; k < ns; ++k) {
    Scenario one = s;
    if (s.species.empty()) {
      one.species.push_back(Species{.name = "species0", .volume_fraction = 0.1, .material = s.material});
    }
    one.species[k].count = 1;
    const Species& sp = one.species[k];
    const double mean = mean_particle_volume(sp.distribution);
    const double share = s.species.empty() ? 1.0
                         : sp.volume_fraction > 0 ? sp.volume_fraction
                                                  : static_cast<double>(s.species[k].count) * mean;
    total += share / mean;
    species_weight_.push_back(total);
    single_.push_back(std::move(one));
  }
  for (double& w : species_weight_) w /= total;
}

Feed::Drawn Feed::draw(std::int64_t k, const System& sys, bool& placed) const {
  Rng rng(particle_seed(s_.seed, k));
  const double u = rng.uniform();
  std::size_t species = 0;
  while (species + 1 < species_weight_.size() && u >= species_weight_[species]) ++species;
  Drawn d{one_radius(single_[species], species, rng), static_cast<std::int32_t>(species), 0, 0, 0};
  const double r = d.radius, w = s_.width;
  const double top = sys.has_piston() ? sys.piston().position : s_.height;
  const double lo = top - s_.feed_layer + r, hi = top - r;
  const bool periodic = sys.box().periodic;
  const Particles& p = sys.particles();
  placed = false;
  for (int t = 0; t < kTries && !placed; ++t) {
    d.x = periodic ? rng.uniform(0, w) : rng.uniform(r, w - r);
    d.y = periodic ? rng.uniform(0, w) : rng.uniform(r, w - r);
    d.z = rng.uniform(lo, hi);
    placed = true;
    for (std::size_t i = 0; i < p.size() && placed; ++i) {
      if (std::abs(p.z[i] - d.z) >= p.radius[i] + r + s_.gap) continue;
      double dx = p.x[i] - d.x, dy = p.y[i] - d.y;
      if (periodic) {
        dx -= w * std::round(dx / w);
        dy -= w * std::round(dy / w);
      }
      const double reach = p.radius[i] + r + s_.gap;
      placed = dx * dx + dy * dy + (p.z[i] - d.z) * (p.z[i] - d.z) >= reach * reach;
    }
  }
  return d;
}

void Feed::after_step(System& sys, double dt) {
  if (!active_) return;
  const double q = s_.feed_filtration ? sys.piston_area() * std::max(0.0, -sys.piston().velocity) : s_.feed_rate;
  at_.owed += s_.feed_concentration * q * dt;
  while (true) {
    bool placed = false;
    const Drawn d = draw(at_.fed, sys, placed);
    const double v = sphere_volume(d.radius);
    if (v > at_.owed) break;  // not paid for yet
    if (!placed) {
      if (at_.owed > kStuckVolumes * v)
        throw RuntimeError(fmt::format(
            "[feed] at t = {:.6g} s: no room for fed particle {} in the entry layer ({:g} m below z = {:.4g} m) after "
            "{} tries while {:.3g} m^3 of solids are due; the feed rate is too high for the layer: lower [feed] "
            "rate or concentration, or thicken the layer",
            sys.time(), at_.fed, s_.feed_layer, sys.has_piston() ? sys.piston().position : s_.height, kTries,
            at_.owed));
      break;  // room later, as the layer settles
    }
    Particles one;
    Particles::for_each_field([&](const char*, auto field, unsigned) { (one.*field).resize(1); });
    one.x[0] = d.x;
    one.y[0] = d.y;
    one.z[0] = d.z;
    one.vz[0] = sys.model().fluid.velocity_z();  // at rest in the liquid
    one.radius[0] = d.radius;
    one.species[0] = d.species;
    sys.add_particles(one);  // one at a time: the next candidate sees it
    at_.owed -= v;
    at_.volume += v;
    ++at_.fed;
  }
}

}  // namespace sedem::app
