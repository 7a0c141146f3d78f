// Dense insertion: C >= 0.5 for one size and for a polydisperse set, with walls and periodic sides, and no overlap
// above 1e-6 r by a brute-force check over all pairs and walls (independent of the packing's cell list); the same
// seed gives the same particles; the key is validated.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "parallel/for_each.hpp"
#include "parallel/team.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

namespace sedem {
namespace {

Scenario dense(const std::string& species, const std::string& lateral, double fraction) {
  return load_scenario_string(fmt::format("[run]\nseed = 5\n[domain]\nwidth = 8e-4\nheight = 8e-4\nlateral = \"{}\"\n"
                                          "[insertion]\nmode = \"dense\"\n[[species]]\n{}\nvolume_fraction = {}\n",
                                          lateral, species, fraction),
                              "dense.toml")
      .scenario;
}

// Largest overlap of any pair (by the smaller radius) or any wall (by the radius), all pairs visited.
double brute_force_overlap(const Particles& p, const Scenario& s) {
  const bool periodic = s.lateral == "periodic";
  double worst = -1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i];
    worst = std::max({worst, (r - p.z[i]) / r, (p.z[i] + r - s.height) / r});
    if (!periodic)
      for (const double c : {p.x[i], p.y[i]}) worst = std::max({worst, (r - c) / r, (c + r - s.width) / r});
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
      if (periodic) dx -= s.width * std::round(dx / s.width), dy -= s.width * std::round(dy / s.width);
      const double dz = p.z[i] - p.z[j], d = std::sqrt(dx * dx + dy * dy + dz * dz);
      worst = std::max(worst, (r + p.radius[j] - d) / std::min(r, p.radius[j]));
    }
  }
  return worst;
}

double concentration(const Particles& p, const Scenario& s) {
  double v = 0;
  for (double r : p.radius) v += 4.0 / 3.0 * 3.14159265358979 * r * r * r;
  return v / (s.width * s.width * s.height);
}

TEST(DensePacking, ReachesHalfWithoutOverlapForOneSizeAndForManySizes) {
  const std::string mono = "radius = 4e-5";
  const std::string poly = "distribution = { kind = \"lognormal\", median = 3.5e-5, sigma_ln = 0.25 }";
  for (const auto& [species, lateral, fraction] :
       {std::tuple{mono, "walls", 0.52}, std::tuple{mono, "periodic", 0.55}, std::tuple{poly, "walls", 0.53}}) {
    SCOPED_TRACE(fmt::format("{} {} C = {}", species, lateral, fraction));
    const Scenario s = dense(species, lateral, fraction);
    std::string report;
    const Particles p = build_particles(s, &report);
    EXPECT_GE(concentration(p, s), 0.5);
    EXPECT_NEAR(concentration(p, s), fraction, 0.01);
    EXPECT_LE(brute_force_overlap(p, s), 1e-6);
    EXPECT_NE(report.find("seed 5"), std::string::npos) << report;
    EXPECT_NE(report.find("largest overlap 0 r"), std::string::npos) << report;
  }
}

TEST(DensePacking, SameSeedSameParticlesOnAnyThreadCount) {
  const Scenario s = dense("radius = 4e-5", "walls", 0.5);
  parallel::set_threads(1);
  const Particles a = build_particles(s);
  parallel::set_threads(2);
  const std::size_t serial_below = parallel::serial_below();
  parallel::set_serial_below(1);  // the ~1000 particles run on both threads too
  const Particles b = build_particles(s);
  parallel::set_serial_below(serial_below);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  Scenario other = s;
  other.seed = 6;
  EXPECT_NE(build_particles(other).x, a.x);
}

TEST(DensePacking, InfeasibleConcentrationIsAnInputError) {
  for (const double fraction : {0.61, 0.63}) {
    try {
      dense("radius = 4e-5", "walls", fraction);
      ADD_FAILURE() << "no InputError at C = " << fraction;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("dense.toml:11:19: [species] volume_fraction: total solids fraction"),
                std::string::npos)
          << e.what();
    }
  }
  // Too few sweeps: the relaxation's failure names the key to raise.
  Scenario s = dense("radius = 4e-5", "walls", 0.5);
  s.max_sweeps = 3;
  try {
    build_particles(s);
    ADD_FAILURE() << "no InputError with max_sweeps = 3";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("raise [insertion] max_sweeps"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sedem
