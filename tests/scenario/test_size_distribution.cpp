// Size distributions: each kind and basis draws its target (tolerances from the sample size: 5 standard errors of
// the estimator, with the standard error computed from the sample itself), the defaults keep the random stream of
// the code before the basis key, diameter keys equal the radius keys, and the realised distribution's table.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/random.hpp"
#include "scenario/loader.hpp"
#include "scenario/size_distribution.hpp"

namespace sedem {
namespace {

Scenario load(const std::string& distribution, std::int64_t count, std::uint64_t seed = 7) {
  return load_scenario_string(fmt::format("[run]\nseed = {}\n[domain]\nwidth = 2e-3\nheight = 2e-2\n[[species]]\n"
                                          "distribution = {}\ncount = {}\n",
                                          seed, distribution, count),
                              "psd.toml")
      .scenario;
}

std::vector<double> draw(const Scenario& s) {
  Rng rng(s.seed);
  return species_radii(s, 0, rng);
}

// Share of the basis below radius x: by volume Q3 = sum r^3 [r < x] / sum r^3, by number Q0; and its standard error
// (delta method for the ratio estimator: sqrt(sum (w_i ([r_i < x] - Q))^2) / sum w_i).
struct Share {
  double value, error;
};
Share below(const std::vector<double>& radii, double x, bool by_volume) {
  double total = 0, under = 0;
  for (double r : radii) {
    const double w = by_volume ? r * r * r : 1.0;
    total += w;
    if (r < x) under += w;
  }
  const double q = under / total;
  double var = 0;
  for (double r : radii) {
    const double w = by_volume ? r * r * r : 1.0, e = w * ((r < x ? 1.0 : 0.0) - q);
    var += e * e;
  }
  return {q, std::sqrt(var) / total};
}

// Median of ln r weighted by number or by volume, with the standard error of a median of a normal sample,
// sqrt(pi/2) sigma / sqrt(n_eff), n_eff = (sum w)^2 / sum w^2 (Kish's effective sample size).
struct Median {
  double value, error;
};
Median median_radius(std::vector<double> radii, bool by_volume, double sigma_ln) {
  std::sort(radii.begin(), radii.end());
  double total = 0, squares = 0;
  for (double r : radii) {
    const double w = by_volume ? r * r * r : 1.0;
    total += w, squares += w * w;
  }
  double acc = 0, m = radii.back();
  for (double r : radii) {
    acc += by_volume ? r * r * r : 1.0;
    if (acc >= 0.5 * total) {
      m = r;
      break;
    }
  }
  return {m, std::sqrt(3.14159265358979 / 2) * sigma_ln / std::sqrt(total * total / squares)};
}

TEST(SizeDistribution, TableReproducesItsCumulativeByVolumeAndByNumber) {
  // Diameters 10, 20, 40, 80 um; Q linear in d between them. 200 000 particles: the standard error of Q3 at each
  // size is about 2e-3 (asserted below), so 5 SE is a test that a wrong density (q3 read as q0) fails by far.
  const std::vector<double> d{10e-6, 20e-6, 40e-6, 80e-6}, q{0, 0.2, 0.7, 1.0};
  for (const char* basis : {"volume", "number"}) {
    SCOPED_TRACE(basis);
    const Scenario s = load(fmt::format("{{ kind = \"table\", basis = \"{}\", diameters = [1e-5, 2e-5, 4e-5, 8e-5], "
                                        "cumulative = [0, 0.2, 0.7, 1] }}",
                                        basis),
                            200000);
    const bool by_volume = std::string(basis) == "volume";
    const std::vector<double> radii = draw(s);
    ASSERT_EQ(radii.size(), 200000u);
    EXPECT_GE(*std::min_element(radii.begin(), radii.end()), 5e-6);
    EXPECT_LE(*std::max_element(radii.begin(), radii.end()), 40e-6);
    for (std::size_t k = 1; k + 1 < d.size(); ++k) {
      const Share got = below(radii, d[k] / 2, by_volume);
      EXPECT_LT(got.error, 0.005);
      EXPECT_NEAR(got.value, q[k], 5 * got.error) << "at d = " << d[k];
    }
    // Inside a bin Q is linear in d: the middle of the third bin holds the mean of its ends.
    const Share mid = below(radii, 30e-6, by_volume);
    EXPECT_NEAR(mid.value, 0.5 * (q[2] + q[3]), 5 * mid.error);
    // The other basis agrees with the written target of size_bins (quadrature of the number density).
    Particles p;
    p.resize(radii.size());
    for (std::size_t i = 0; i < radii.size(); ++i) p.radius[i] = radii[i], p.species[i] = 0;
    const std::vector<SizeBin> bins = size_bins(s, 0, p);
    ASSERT_EQ(bins.size(), 3u);
    double count = 0;
    for (const SizeBin& b : bins) {
      count += static_cast<double>(b.count);
      EXPECT_NEAR(by_volume ? b.volume : b.number, by_volume ? b.target_volume : b.target_number, 0.01);
      const double other = by_volume ? b.number : b.volume, target = by_volume ? b.target_number : b.target_volume;
      EXPECT_NEAR(other, target, 0.03 * std::max(target, 0.1)) << "bin from d = " << 2 * b.lo;
    }
    EXPECT_EQ(count, 200000);
    EXPECT_NEAR(bins[0].target_volume + bins[1].target_volume + bins[2].target_volume, 1.0, 1e-12);
  }
}

TEST(SizeDistribution, LognormalMediansFollowHatchChoate) {
  // sigma_ln = 0.4: the volume median is exp(3 sigma^2) = 1.62 x the number median (Hatch & Choate 1929). A wide
  // truncation keeps the analytic medians; 100 000 draws give a standard error of 0.2 % (number) and ~0.4 % (volume).
  const double sigma = 0.4, median = 2e-5, shift = std::exp(3 * sigma * sigma);
  for (const char* basis : {"number", "volume"}) {
    SCOPED_TRACE(basis);
    const Scenario s = load(fmt::format("{{ kind = \"lognormal\", basis = \"{}\", median = 2e-5, sigma_ln = 0.4, "
                                        "min_factor = 0.02, max_factor = 20 }}",
                                        basis),
                            100000);
    const std::vector<double> radii = draw(s);
    const bool by_volume = std::string(basis) == "volume";
    const double number_expected = by_volume ? median / shift : median;
    const double volume_expected = by_volume ? median : median * shift;
    EXPECT_DOUBLE_EQ(number_median(s.species[0].distribution), number_expected);
    const Median n = median_radius(radii, false, sigma), v = median_radius(radii, true, sigma);
    EXPECT_NEAR(std::log(n.value / number_expected), 0.0, 5 * n.error);
    EXPECT_NEAR(std::log(v.value / volume_expected), 0.0, 5 * v.error);
    EXPECT_LT(5 * v.error, 0.1 * std::log(shift)) << "the test must tell the two medians apart";
  }
}

TEST(SizeDistribution, RosinRammlerReproducesItsD63) {
  // Q(d63) = 1 - 1/e within the truncation [0.05, 4] d63 (renormalised); n = 2.5 (envelope maximum at the lower
  // end) and n = 5 (at the stationary point x* = (2/5)^(1/5)).
  for (const double n : {2.5, 5.0})
    for (const char* basis : {"volume", "number"}) {
      SCOPED_TRACE(fmt::format("n = {}, basis {}", n, basis));
      const Scenario s = load(fmt::format("{{ kind = \"rosin-rammler\", basis = \"{}\", d63 = 4e-5, n = {}, "
                                          "min_factor = 0.05, max_factor = 4 }}",
                                          basis, n),
                              100000);
      const std::vector<double> radii = draw(s);
      const bool by_volume = std::string(basis) == "volume";
      const auto q = [n](double x) { return -std::expm1(-std::pow(x, n)); };
      for (const double x : {0.5, 1.0, 1.5}) {
        const double target = (q(x) - q(0.05)) / (q(4) - q(0.05));
        const Share got = below(radii, 0.5 * x * 4e-5, by_volume);
        EXPECT_LT(got.error, 0.01);
        EXPECT_NEAR(got.value, target, 5 * got.error) << "at d = " << x << " d63";
      }
    }
}

TEST(SizeDistribution, RosinRammlerTruncationCuttingTheTailsIsWarned) {
  const auto warnings = [](const std::string& distribution) {
    return load_scenario_string("[[species]]\ndistribution = " + distribution + "\ncount = 10\n", "rr.toml").warnings;
  };
  // The default truncation [0.5, 2] d63 with n = 2 keeps Q(2) - Q(0.5) = exp(-0.25) - exp(-4) = 0.76.
  const auto cut = warnings("{ kind = \"rosin-rammler\", d63 = 4e-5, n = 2 }");
  ASSERT_EQ(cut.size(), 1u);
  EXPECT_NE(cut[0].find("rr.toml:2:16: [species.0.distribution]: the truncation [min_factor, max_factor] = [0.5, 2] x "
                        "d63 keeps 0.76 of the rosin-rammler distribution (by volume)"),
            std::string::npos)
      << cut[0];
  EXPECT_TRUE(warnings("{ kind = \"rosin-rammler\", d63 = 4e-5, n = 2, min_factor = 0.1, max_factor = 2.5 }").empty());
}

TEST(SizeDistribution, DefaultsKeepTheStreamOfTheCodeBefore) {
  // The lognormal without basis is the number lognormal, drawn exactly as before the key existed.
  const Scenario s = load("{ kind = \"lognormal\", median = 3e-5, sigma_ln = 0.3 }", 5000, 11);
  EXPECT_EQ(s.species[0].distribution.basis, "number");
  Rng rng(11);
  std::vector<double> before;
  while (before.size() < 5000) {
    const double r = 3e-5 * std::exp(0.3 * rng.normal());
    if (r < 0.5 * 3e-5 || r > 2.0 * 3e-5) continue;
    before.push_back(r);
  }
  EXPECT_EQ(draw(s), before);
  // Discrete fractions without basis are volume fractions: counts follow f_k / V_k.
  const Scenario d = load("{ kind = \"discrete\", radii = [1e-5, 2e-5], fractions = [0.5, 0.5] }", 900);
  EXPECT_EQ(d.species[0].distribution.basis, "volume");
  const std::vector<double> radii = draw(d);
  EXPECT_EQ(std::count(radii.begin(), radii.end(), 1e-5), 800);  // 8 : 1 by number for 1 : 1 by volume
  const Scenario by_number = load("{ kind = \"discrete\", basis = \"number\", radii = [1e-5, 2e-5], fractions = [0.5, "
                                  "0.5] }",
                                  900);
  const std::vector<double> half = draw(by_number);
  EXPECT_EQ(std::count(half.begin(), half.end(), 1e-5), 450);
}

TEST(SizeDistribution, DiameterKeysAreTwiceTheRadiusKeys) {
  const auto same = [](const std::string& a, const std::string& b) {
    const Scenario x = load(a, 100), y = load(b, 100);
    EXPECT_EQ(x.species[0].distribution.radius, y.species[0].distribution.radius);
    EXPECT_EQ(x.species[0].distribution.radii, y.species[0].distribution.radii);
    EXPECT_EQ(x.species[0].distribution.median, y.species[0].distribution.median);
    EXPECT_EQ(draw(x), draw(y));
  };
  same("{ kind = \"mono\", diameter = 1e-4 }", "{ kind = \"mono\", radius = 5e-5 }");
  same("{ kind = \"discrete\", diameters = [2e-5, 6e-5], fractions = [0.3, 0.7] }",
       "{ kind = \"discrete\", radii = [1e-5, 3e-5], fractions = [0.3, 0.7] }");
  same("{ kind = \"lognormal\", median_diameter = 6e-5 }", "{ kind = \"lognormal\", median = 3e-5 }");
  const std::string both = [] {
    try {
      load("{ kind = \"mono\", radius = 5e-5, diameter = 1e-4 }", 10);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("<no InputError>");
  }();
  EXPECT_NE(both.find("psd.toml:7:"), std::string::npos) << both;
  EXPECT_NE(both.find("[species.0.distribution] diameter = 1e-4: contradicts radius"), std::string::npos) << both;
}

TEST(SizeDistribution, RealisedTableIsWrittenWithUnits) {
  const Scenario s = load("{ kind = \"discrete\", radii = [1e-5, 2e-5], fractions = [0.5, 0.5] }", 900);
  Particles p;
  const std::vector<double> radii = draw(s);
  p.resize(radii.size());
  for (std::size_t i = 0; i < radii.size(); ++i) p.radius[i] = radii[i], p.species[i] = 0;
  const std::string csv = size_distribution_csv(s, p);
  EXPECT_EQ(csv,
            "species[text],kind[text],basis[text],d_lo[m],d_hi[m],count[1],number_fraction[1],volume_fraction[1],"
            "target_number_fraction[1],target_volume_fraction[1]\n"
            "species0,discrete,volume,2e-05,2e-05,800,0.8888888889,0.5,0.8888888889,0.5\n"
            "species0,discrete,volume,4e-05,4e-05,100,0.1111111111,0.5,0.1111111111,0.5\n");
}

}  // namespace
}  // namespace sedem
