// Shared helpers of the study tests (PHYSICS.md §14 V15, V17–V22): tests/validation/test_studies.cpp (fast, reduced)
// and tests/slow/test_studies_slow.cpp (fuller). A study builds a sedimentation scenario from the seed parameter set
// (validation::base_scenario), runs it with the adaptive dt to a time T (or until the bed is at rest) and returns the
// §10 diagnostics computed as the run loop does (src/app/runner.cpp: slab and bulk unit d = 2 r_max, profile up to
// the top of the particles + 2 r_max).
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "analysis/diagnostics.hpp"
#include "core/particles.hpp"
#include "integrate/system.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "scenario/scenario.hpp"
#include "validation/checks.hpp"

namespace sedem::studies {

inline constexpr double kRCoarse = 5e-5;  // seed radius r (S2) and the coarse radius r2 of S3 [m]
inline constexpr double kRFine = 2.5e-5;  // S3 fine radius r1 (erratum E7) [m]

// Capture-preserving adhesion of a softened run (PHYSICS §9): K_ad = K_paper (E_soft / 1e11)^(2/5).
inline double scaled_adhesion(double youngs_modulus, double k_paper = 100.0) {
  return k_paper * std::pow(youngs_modulus / 1e11, 0.4);
}

// Resolves the automatic fields after the species or the material changed (gap, skin, species materials, floor).
inline void resolve(Scenario& s) {
  double r_min = std::numeric_limits<double>::infinity(), r_max = 0;
  for (const auto& sp : s.species) {
    r_min = std::min(r_min, sp.distribution.radius);
    r_max = std::max(r_max, sp.distribution.radius);
  }
  s.gap = 1e-3 * r_min;
  s.skin = 0.4 * r_max;
  validation::sync_material(s);
}

// Material knobs of a study run.
struct MaterialSpec {
  double youngs_modulus = 1e6;  // E [Pa] (softened, §9)
  double friction = 0.1;        // k_fr [1]
  double adhesion = 0;          // K_ad [N/m]
  double restitution = 0.9;     // B [1]
};

// S2-like monodisperse suspension: r = 5e-5 m, solids fraction `volume_fraction` of W^2 L0 (the drag uses C_KD =
// 0.1 as in S2), side walls or periodic sides. chatter_guard = 5 because softened contacts need it (§4 note).
inline Scenario mono_scenario(double width, double height, double volume_fraction, const MaterialSpec& m,
                              std::uint64_t seed, bool periodic = false) {
  Scenario s = validation::base_scenario(kRCoarse);
  s.width = width;
  s.height = height;
  s.lateral = periodic ? "periodic" : "walls";
  s.seed = seed;
  s.insertion_mode = "random";
  s.fixed_concentration = 0.1;
  s.species[0].count = 0;
  s.species[0].volume_fraction = volume_fraction;
  s.material.youngs_modulus = m.youngs_modulus;
  s.material.friction = m.friction;
  s.material.adhesion = m.adhesion;
  s.material.restitution_energy = m.restitution;
  s.chatter_guard = 5;
  resolve(s);
  return s;
}

// S3-like bidisperse suspension: coarse r2 = 5e-5 m (species 0, inserted first) and fines r1 = 2.5e-5 m (species 1)
// with equal volume fractions each; the drag uses C_KD = 0.05 as in S3.
inline Scenario bidisperse_scenario(double width, double height, double fraction_each, const MaterialSpec& m,
                                    std::uint64_t seed, bool periodic = false) {
  Scenario s = mono_scenario(width, height, fraction_each, m, seed, periodic);
  s.fixed_concentration = 0.05;
  s.species[0].name = "coarse";
  Species fine = s.species[0];
  fine.name = "fine";
  fine.distribution.radius = kRFine;
  s.species.push_back(fine);
  resolve(s);
  return s;
}

inline double largest_radius(const Particles& p) {
  return p.size() ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0;
}
inline double top_of_particles(const Particles& p) {
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.z[i] + p.radius[i]);
  return top;
}

// §10 diagnostics as the run loop computes them (src/app/runner.cpp, diagnostics()).
inline analysis::Diagnostics diagnose(const System& sys, const ContactSummary& c) {
  const Particles& p = sys.particles();
  const double r_max = largest_radius(p);
  const analysis::DiagnosticSettings settings{.width = sys.box().width,
                                              .periodic = sys.box().periodic,
                                              .diameter = 2 * r_max,
                                              .c_star = 0.3,
                                              .z_max = top_of_particles(p) + 2 * r_max};
  return analysis::compute_diagnostics(p, c.contacts, c.pairs, settings);
}

// Sum of the particle volumes [m^3].
inline double solid_volume_total(const Particles& p) {
  double v = 0;
  for (double r : p.radius) v += validation::volume(r);
  return v;
}

// Largest speed over the particles [m/s].
inline double max_speed(const Particles& p) {
  double v2 = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    v2 = std::max(v2, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
  return std::sqrt(v2);
}

struct RunOptions {
  double duration = 1.0;          // T [s]: the run stops here at the latest
  double min_time = 0;            // the rest criterion is checked only after this time [s]
  double rest_speed = 0;          // stop once max |v| < rest_speed * v_t (0 = run to T) [1]
  double sample_interval = 0;     // call `sample` every this much simulated time [s] (0 = never)
  std::int64_t sample_steps = 0;  // ... or every this many steps (0 = never)
  // Called at every sample with the system (contact_summary etc. are the caller's business).
  std::function<void(const System&)> sample;
  // Checked after every sample: the run stops when it returns true.
  std::function<bool(const System&)> done;
};

struct Outcome {
  analysis::Diagnostics d;  // at the end
  ContactSummary contacts;  // at the end
  Particles particles;      // at the end
  double time = 0;          // simulated time reached [s]
  std::int64_t steps = 0;
  double v_t = 0;                // reference settling velocity of the largest particle [m/s]
  double max_overlap_ratio = 0;  // largest delta / r_min at the end (callers track it during the run) [1]
  double solid_volume = 0;       // sum of particle volumes [m^3]
  double wall_seconds = 0;       // wall-clock time of the run [s]
  double min_dt = std::numeric_limits<double>::infinity(), max_dt = 0;
};

// Builds the particles (random larger-first insertion), runs with the adaptive dt and returns the diagnostics.
inline Outcome run_study(const Scenario& s, const RunOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  System sys = build_system(s, build_particles(s));
  Outcome out;
  out.v_t = sys.reference_settling_velocity();
  double next_sample = o.sample_interval > 0 ? o.sample_interval : std::numeric_limits<double>::infinity();
  // The rest test costs a pass over the particles; do it every 200 steps.
  while (sys.time() < o.duration) {
    sys.step();
    out.min_dt = std::min(out.min_dt, sys.dt());
    out.max_dt = std::max(out.max_dt, sys.dt());
    const bool by_steps = o.sample_steps > 0 && sys.steps() % o.sample_steps == 0;
    const bool by_time = sys.time() >= next_sample;
    if ((by_steps || by_time) && o.sample) {
      o.sample(sys);
      while (next_sample <= sys.time()) next_sample += o.sample_interval;
      if (o.done && o.done(sys)) break;
    } else if (by_time) {
      while (next_sample <= sys.time()) next_sample += o.sample_interval;
    }
    if (o.rest_speed > 0 && sys.time() >= o.min_time && sys.steps() % 200 == 0 &&
        max_speed(sys.particles()) < o.rest_speed * out.v_t)
      break;
  }
  out.contacts = sys.contact_summary();
  out.d = diagnose(sys, out.contacts);
  out.particles = sys.particles();
  out.time = sys.time();
  out.steps = sys.steps();
  out.max_overlap_ratio = out.contacts.max_overlap_ratio;
  out.solid_volume = solid_volume_total(out.particles);
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

// Which particles have ever touched the floor, or touched a particle that had (the sediment), propagated through the
// contact graph at each sample; also which ever touched a side wall. V15 and V20 call sample() every few steps: a
// contact lasts >= 1/k_c = 50 steps (the collision criterion of §9), so a sample every <= 20 steps sees every one.
struct GroundTracker {
  std::vector<std::uint8_t> grounded, walled;                  // ever, per particle
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;  // touching pairs of the last sample
  std::int64_t suspended_contacts = 0;  // pair contacts seen between two never-grounded particles (summed over samples)
  std::int64_t samples = 0;

  void sample(const System& sys) {
    const std::size_t n = sys.particles().size();
    if (grounded.size() != n) grounded.assign(n, 0), walled.assign(n, 0);
    pairs.clear();
    sys.for_each_contact([&](const ContactRecord& c) {
      if (c.j >= 0)
        pairs.emplace_back(c.i, static_cast<std::uint32_t>(c.j));
      else if (c.wall == kBottom)
        grounded[c.i] = 1;
      else
        walled[c.i] = 1;
    });
    // Propagate through the current contacts until nothing changes (a breadth-first search from the grounded set).
    std::vector<std::vector<std::uint32_t>> adj(n);
    for (const auto& [i, j] : pairs) adj[i].push_back(j), adj[j].push_back(i);
    std::vector<std::uint32_t> queue;
    for (std::uint32_t i = 0; i < n; ++i)
      if (grounded[i]) queue.push_back(i);
    while (!queue.empty()) {
      const std::uint32_t i = queue.back();
      queue.pop_back();
      for (std::uint32_t j : adj[i])
        if (!grounded[j]) grounded[j] = 1, queue.push_back(j);
    }
    for (const auto& [i, j] : pairs)
      if (!grounded[i] && !grounded[j]) ++suspended_contacts;
    ++samples;
  }
  std::size_t suspended_count() const {
    return static_cast<std::size_t>(std::count(grounded.begin(), grounded.end(), std::uint8_t{0}));
  }
  // Flakes (components of >= 2 particles) among the never-grounded particles, over the last sample's contacts.
  analysis::Clusters suspended_clusters() const {
    std::vector<std::uint8_t> selected(grounded.size());
    for (std::size_t i = 0; i < grounded.size(); ++i) selected[i] = !grounded[i];
    return analysis::find_clusters(grounded.size(), selected, pairs);
  }
};

// Adhesion of a softened run that keeps the adhesive overlap delta_eq / r of the fast examples
// (examples/*-adhesive-fast.toml: E = 5e8 Pa, K_ad = 12.01 N/m, delta_eq ≈ 1 % r for a coarse pair): F_ad / k_H is
// then independent of E, so K_ad ∝ E. K_ad / K_ad,crit(E) falls as E^0.6 (K_ad,crit ∝ E^0.4, §5/§9): ≈ 16 at 1e7 Pa,
// ≈ 4 (equal spheres) and ≈ 9 (coarse–fine) at 1e6 Pa, against ≈ 170 at 100 N/m and 1e11 Pa.
inline double overlap_scaled_adhesion(double youngs_modulus) { return 12.01 * youngs_modulus / 5e8; }

// Top of a deposit: the mean over a grid of lateral columns (about 2 d wide) of the highest particle top z + r in
// each column, over the selected particles (all if `selected` is empty). 0 if a column is empty.
inline double deposit_height(const Particles& p, double width, const std::vector<std::uint8_t>& selected = {}) {
  const double d = 2 * largest_radius(p);
  const int g = std::max(2, static_cast<int>(width / (2 * d)));
  std::vector<double> top(static_cast<std::size_t>(g * g), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!selected.empty() && !selected[i]) continue;
    const int cx = std::clamp(static_cast<int>(p.x[i] / width * g), 0, g - 1);
    const int cy = std::clamp(static_cast<int>(p.y[i] / width * g), 0, g - 1);
    double& t = top[static_cast<std::size_t>(cy * g + cx)];
    t = std::max(t, p.z[i] + p.radius[i]);
  }
  return std::accumulate(top.begin(), top.end(), 0.0) / static_cast<double>(top.size());
}

// Porosity of the deposit interior: 1 - solid fraction of [m, W-m]^2 x [3 d, h - 3 d], m = 2 d with side walls and 0
// with periodic sides (the bulk of §10 with the deposit top h in place of H_sed). NaN if the region is empty.
inline double interior_porosity(const Particles& p, double width, bool periodic, double h) {
  const double d = 2 * largest_radius(p), m = periodic ? 0.0 : 2 * d;
  const analysis::Region region{m, width - m, m, width - m, 3 * d, h - 3 * d};
  if (region.volume() <= 0) return std::numeric_limits<double>::quiet_NaN();
  return 1 - analysis::solid_volume(p, region, periodic) / region.volume();
}

// A run that follows the deposit: GroundTracker samples every `sample_interval`, H_dep(t) of the grounded particles,
// the flakes among the never-grounded particles, and the time by which every particle is down; it stops
// `extra` seconds after that (or at t_max).
struct DepositRun {
  Outcome r;
  double t_down = -1;                // first sample with every particle grounded [s]; -1 if never
  double h_dep = 0;                  // final deposit top, deposit_height over all particles [m]
  double porosity_interior = 0;      // interior_porosity below h_dep [1]
  double h_down = 0, h_peak = 0;     // H_dep of the grounded particles at t_down, and its largest value [m]
  double zcm_down = 0, zcm_end = 0;  // mean centre height of all particles at t_down and at the end [m]
  double max_overlap = 0;            // largest delta / r_min over the samples (contact_summary) [1]
  std::vector<double> t, h;          // H_dep(t) of the grounded particles
  std::vector<double> zcm;           // mean centre height of all particles
  std::vector<double> cluster_mean;  // mean size of the flakes among the never-grounded particles (0: none)
  std::vector<std::int64_t> cluster_count;
  std::vector<std::size_t> suspended;  // never-grounded particles at each sample
};

inline double mean_height(const Particles& p) {
  double z = 0;
  for (double v : p.z) z += v;
  return p.size() ? z / static_cast<double>(p.size()) : 0.0;
}

inline DepositRun run_deposit(const Scenario& s, double extra, double sample_interval, double t_max) {
  GroundTracker ground;
  DepositRun out;
  RunOptions o;
  o.duration = t_max;
  o.sample_interval = sample_interval;
  o.sample = [&](const System& sys) {
    ground.sample(sys);
    const double h = deposit_height(sys.particles(), s.width, ground.grounded);
    out.t.push_back(sys.time());
    out.h.push_back(h);
    out.zcm.push_back(mean_height(sys.particles()));
    out.h_peak = std::max(out.h_peak, h);
    const analysis::Clusters c = ground.suspended_clusters();
    out.cluster_mean.push_back(c.mean_size);
    out.cluster_count.push_back(c.count);
    out.suspended.push_back(ground.suspended_count());
    if (out.t.size() % 10 == 0) out.max_overlap = std::max(out.max_overlap, sys.contact_summary().max_overlap_ratio);
    if (out.t_down < 0 && ground.suspended_count() == 0) {
      out.t_down = sys.time();
      out.h_down = h;
      out.zcm_down = mean_height(sys.particles());
    }
  };
  o.done = [&](const System& sys) { return out.t_down >= 0 && sys.time() >= out.t_down + extra; };
  out.r = run_study(s, o);
  out.h_dep = deposit_height(out.r.particles, s.width);
  out.porosity_interior = interior_porosity(out.r.particles, s.width, s.lateral == "periodic", out.h_dep);
  out.zcm_end = mean_height(out.r.particles);
  out.max_overlap = std::max(out.max_overlap, out.r.max_overlap_ratio);
  return out;
}

// Mean and standard error of the mean.
struct MeanSe {
  double mean = 0, se = 0;
};
inline MeanSe mean_se(const std::vector<double>& v) {
  MeanSe m;
  if (v.empty()) return m;
  m.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  if (v.size() < 2) return m;
  double ss = 0;
  for (double x : v) ss += (x - m.mean) * (x - m.mean);
  m.se = std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
  return m;
}

// Coarse fraction (solid volume of species 0 over all) of the particles with centres in [z0, z1).
inline double coarse_fraction(const Particles& p, double z0, double z1) {
  return analysis::coarse_fraction(p, analysis::coarse_threshold(p), z0, z1);
}

// Largest componentwise velocity difference among the particles that never touched the floor, the sediment or a
// side wall (V15) [m/s], with their count; the spread is 0 below two such particles.
inline double suspended_velocity_spread(const Particles& p, const GroundTracker& ground, std::size_t& count) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  count = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (ground.grounded[i] || ground.walled[i]) continue;
    ++count;
    const double v[3] = {p.vx[i], p.vy[i], p.vz[i]};
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], v[k]), hi[k] = std::max(hi[k], v[k]);
  }
  double spread = 0;
  if (count >= 2)
    for (int k = 0; k < 3; ++k) spread = std::max(spread, hi[k] - lo[k]);
  return spread;
}

}  // namespace sedem::studies
