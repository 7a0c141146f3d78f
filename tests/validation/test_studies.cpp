// Study validation, fast reduced versions (PHYSICS.md §14 V15, V17–V22). The fuller versions are
// tests/slow/test_studies_slow.cpp (suite StudiesSlow). Every run here is reduced so that the whole suite takes
// about 3 minutes on one loaded core: softened E (§9, with the overlap bound <= 1 % r of the adhesive contacts),
// small boxes, and for monodisperse beds a denser initial suspension. Each test says what it reduces and what it
// keeps. Seeds are fixed, so every run is deterministic.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "study_helpers.hpp"

namespace sedem::studies {
namespace {

// ---------------------------------------------------------------------------------------------------------------
// V15 (§14): no monodisperse coagulation with K_ad > 0. Particles that never touched the floor or the sediment never
// touch each other, and their relative velocities stay < 1e-12 v_t.
// Reduced: W = 0.6 mm with side walls, L0 = 1.5 mm, C = 0.1 (N = 103), E = 1e7 Pa, K_ad = 0.24 N/m; the run stops
// when every particle has landed (≈ 0.14 s). K_ad follows the fast examples' overlap-preserving scaling (12.01 N/m
// at 5e8 Pa, K_ad ∝ E: delta_eq ≈ 1 % r, the §9 bound; the capture-preserving 100 (E/1e11)^0.4 = 2.5 N/m would
// give 4.7 % r); it is still 16x the capture threshold K_ad,crit(E) = 0.6 (E/1e11)^0.4 N/m of a collision at v_t,
// so every landing sticks, as at 100 N/m.
// Contacts are sampled every 20 steps (a contact lasts >= 50 steps); particles that touched a side wall would be
// left out of the velocity check, but none does (they fall straight down).
// Preserved: r, rho, B, k_fr, the drag law with C_KD = 0.1, frictionless side walls, the adhesive floor, the
// insertion rule, and the absence of hydrodynamic interaction that makes the claim exact.
// What breaks it: any force between non-touching particles, a contact or drag that depends on the neighbourhood, or
// differential settling (a size spread: see the hand mutations at the end of the file).
TEST(Studies, V15NoMonodisperseCoagulation) {
  const MaterialSpec m{.youngs_modulus = 1e7, .friction = 0.1, .adhesion = overlap_scaled_adhesion(1e7)};
  const Scenario s = mono_scenario(6e-4, 1.5e-3, 0.1, m, 15);
  GroundTracker ground;
  double spread = 0;  // max over samples of max_(i,j suspended) |v_i - v_j| (componentwise) [m/s]
  std::size_t suspended_early = 0;
  double max_overlap = 0;
  RunOptions o;
  o.duration = 0.3;  // at the latest (the top particle would fall 1.5 mm at 6.2 mm/s in 0.24 s)
  o.sample_steps = 20;
  o.done = [&](const System&) { return ground.suspended_count() == 0; };
  o.sample = [&](const System& sys) {
    ground.sample(sys);
    std::size_t count = 0;
    spread = std::max(spread, suspended_velocity_spread(sys.particles(), ground, count));
    if (sys.time() < 0.06) suspended_early = count;
    if (ground.samples % 50 == 0) max_overlap = std::max(max_overlap, sys.contact_summary().max_overlap_ratio);
  };
  const Outcome r = run_study(s, o);
  const std::size_t n = r.particles.size();
  std::size_t walled = std::count(ground.walled.begin(), ground.walled.end(), std::uint8_t{1});
  std::printf(
      "[V15] N = %zu, %lld samples, suspended at t = %.2f s: %zu, at the end %zu; side-wall contacts %zu; "
      "suspended contacts %lld; velocity spread %.3g v_t; transient max overlap %.3g r; %.1f s wall\n",
      n, static_cast<long long>(ground.samples), 0.06, suspended_early, ground.suspended_count(), walled,
      static_cast<long long>(ground.suspended_contacts), spread / r.v_t, max_overlap, r.wall_seconds);
  std::fflush(stdout);
  std::printf("[V15] resting max overlap %.3g r, t_end = %.3f s\n", r.max_overlap_ratio, r.time);
  std::fflush(stdout);
  EXPECT_EQ(ground.suspended_contacts, 0) << "two never-grounded particles touched (coagulation in suspension)";
  EXPECT_LE(spread, 1e-12 * r.v_t) << "suspended particles do not settle identically";
  // The run exercised the claim: at 0.06 s a good part was still suspended, and at the end the sediment holds all.
  EXPECT_GE(suspended_early, n / 4);
  EXPECT_EQ(ground.suspended_count(), 0u) << "the run ended before every particle had landed";
  // Overlaps: at rest the floor contact sits at (F_ad,wall/k_H,wall)^(2/3) = 1.26 % r (1.35 % on the unloading
  // branch); an adhesive landing overshoots to (5/2)^(2/3) = 1.84x that, transiently.
  EXPECT_LT(r.max_overlap_ratio, 0.015) << "resting adhesive overlap beyond the softening bound";
  EXPECT_LT(max_overlap, 0.025) << "transient adhesive overlap beyond (5/2)^(2/3) delta_eq";
}

// ---------------------------------------------------------------------------------------------------------------
// V17 (§14): bulk porosity of the K_ad = 0 sediment: frictionless 0.36 +- 0.015, k_fr = 0.1 without rotation
// 0.37–0.42 (5 seeds). V18: H_sed/L0 = C_actual/(1 - phi) within 2 %.
// Reduced: one seed per friction; periodic sides W = 0.5 mm (5 d) instead of walls at 1 mm, so that the bulk (which
// excludes the walls anyway) spans the whole width; N = 286 inserted at C = 0.3 in L0 = 2 mm (H_sed ≈ 1 mm = 10 d
// instead of 17 d), drag still with C_KD = 0.1; E = 1e6 Pa (overlap ≈ 0.4 % r). The denser start only shortens
// the fall: without hydrodynamic interaction every particle settles alone, and the bed rises by ≈ 0.3 d (0.1 d at
// C = 0.1) in the ≈ 10 ms a landed particle takes to come to rest; a run started at C = 0.1 in a 3x taller box gave
// 0.408, inside the scatter of the C = 0.3 runs (0.406, 0.414, 0.422; W = 0.6 mm, seeds 1–3).
// Preserved: r, rho, B, the drag law, the floor, the insertion rule, the bulk definition of §10 (3 d from the floor
// and from H_sed).
// Bands: the bulk here holds ≈ 110 particles instead of ≈ 450 per S2 bed, and a single run instead of 5 seeds, so
// one run scatters by ≈ 0.01 (the seeds above); the bands are the §14 bands widened by ±0.02 (2 sd), and the friction
// effect itself is required: phi(k_fr = 0.1) - phi(0) >= 0.02 (measured 0.043). A frictionless run in place of the
// frictional one fails that (hand mutation, end of file).
// V18: the consistent porosity is the full-width one over [0, H_sed] (phi_full): then H_sed W^2 (1 - phi_full) is
// exactly the solid volume below H_sed, and the relation holds up to the solid above H_sed (the rough top, ≈ d/H of
// it) and any particle still in suspension. The bulk porosity would leave out the looser floor and wall layers.
// The fast bed is 10 d high instead of 17 d, so the tolerance is 2 % x 17/10 ≈ 3.5 %; the slow test keeps 2 %.
TEST(Studies, V17PorosityAndV18HeightConsistency) {
  const double width = 5e-4, height = 2e-3;
  double phi[2] = {0, 0};
  const double friction[2] = {0.0, 0.1};
  for (int k = 0; k < 2; ++k) {
    const Scenario s = mono_scenario(width, height, 0.3, {.youngs_modulus = 1e6, .friction = friction[k]}, 17,
                                     /*periodic=*/true);
    RunOptions o;
    o.duration = 0.6;  // the top particle lands at ≈ 0.17 s
    o.min_time = 0.15;
    o.rest_speed = 1e-2;  // at rest: every particle slower than 1 % of v_t
    const Outcome r = run_study(s, o);
    const double c_actual = r.solid_volume / (width * width * height);
    const double h_ratio = r.d.sediment_height / height, predicted = c_actual / (1 - r.d.porosity_full);
    phi[k] = r.d.porosity_bulk;
    std::printf(
        "[V17/V18] k_fr = %.1f: N = %zu, t = %.3f s, H_sed = %.4g mm, phi_bulk = %.4f, phi_full = %.4f, "
        "H_sed/L0 = %.5f, C/(1-phi_full) = %.5f (%+.2f %%), max overlap %.3g r, %.1f s wall\n",
        friction[k], r.particles.size(), r.time, 1e3 * r.d.sediment_height, r.d.porosity_bulk, r.d.porosity_full,
        h_ratio, predicted, 100 * (h_ratio / predicted - 1), r.max_overlap_ratio, r.wall_seconds);
    std::fflush(stdout);
    EXPECT_LT(r.time, o.duration) << "the bed did not come to rest";
    EXPECT_NEAR(h_ratio / predicted, 1.0, 0.035) << "V18 at k_fr = " << friction[k];
    EXPECT_LT(r.max_overlap_ratio, 0.01);
  }
  EXPECT_NEAR(phi[0], 0.36, 0.015 + 0.02) << "V17 frictionless";
  EXPECT_GE(phi[1], 0.37 - 0.02) << "V17 k_fr = 0.1";
  EXPECT_LE(phi[1], 0.42 + 0.02) << "V17 k_fr = 0.1";
  EXPECT_GE(phi[1] - phi[0], 0.02) << "V17: friction must loosen the packing";
}

// ---------------------------------------------------------------------------------------------------------------
// V22 (§14): softening and dt sensitivity. The bulk porosity of the K_ad = 0 sediment must agree within 2 standard
// errors across E in {1e9, 1e8, 1e7} Pa, dt halved and zeta_t in {0.02, 0.1, 0.3}; the largest overlap stays < 1 % r.
// Reduced: one seed, the fast tests' softened E = 1e6 Pa as the reference against E = 1e7 Pa (the stiffer runs are in
// the slow test); dt halved through k_c and c_s (0.01, 0.1); zeta_t 0.02 and 0.3. Bed as in V17 (k_fr = 0.1,
// periodic sides, C = 0.3 start) with W = 0.4 mm: N = 183, H_sed ≈ 1 mm.
// Tolerance: runs of the same seed diverge (the packing is chaotic), so two runs differ by the scatter of a single
// bed, ≈ 0.012 here (bulk ≈ 70 particle volumes), i.e. ≈ 0.017 for a difference: |delta phi| <= 0.035 (2 sd).
// What breaks it: a porosity that depends on the stiffness (overlaps, or a dt too large to resolve contacts) or on
// the numerical tangential damping; over-softening is also caught by the overlap bound.
TEST(Studies, V22SofteningAndTimeStepSensitivity) {
  struct Variant {
    const char* name;
    double youngs_modulus, zeta, dt_scale;
  };
  const Variant variants[] = {{"reference E=1e6 zeta=0.1", 1e6, 0.1, 1.0},
                              {"E=1e7", 1e7, 0.1, 1.0},
                              {"dt halved", 1e6, 0.1, 0.5},
                              {"zeta_t=0.02", 1e6, 0.02, 1.0},
                              {"zeta_t=0.3", 1e6, 0.3, 1.0}};
  double reference = 0;
  for (const Variant& v : variants) {
    Scenario s = mono_scenario(4e-4, 2e-3, 0.3, {.youngs_modulus = v.youngs_modulus, .friction = 0.1}, 22, true);
    s.tangential_damping = v.zeta;
    s.collision_fraction *= v.dt_scale;
    s.stiffness_fraction *= v.dt_scale;
    RunOptions o;
    o.duration = 0.6;
    o.min_time = 0.15;
    o.rest_speed = 1e-2;
    const Outcome r = run_study(s, o);
    if (&v == &variants[0]) reference = r.d.porosity_bulk;
    std::printf(
        "[V22] %-26s N = %zu, t = %.3f s, dt %.3g..%.3g s, phi_bulk = %.4f (%+.4f), phi_full = %.4f, "
        "max overlap %.3g r, %.1f s wall\n",
        v.name, r.particles.size(), r.time, r.min_dt, r.max_dt, r.d.porosity_bulk, r.d.porosity_bulk - reference,
        r.d.porosity_full, r.max_overlap_ratio, r.wall_seconds);
    std::fflush(stdout);
    EXPECT_LT(r.time, o.duration) << v.name << ": the bed did not come to rest";
    EXPECT_NEAR(r.d.porosity_bulk, reference, 0.035) << v.name;
    EXPECT_LT(r.max_overlap_ratio, 0.01) << v.name;
  }
}

// ---------------------------------------------------------------------------------------------------------------
// V19 (§14): bidisperse S3 without adhesion segregates: coarse fraction >= 0.65 in the bottom 30 % of the sediment
// and <= 0.15 in the top 25 % (kinematic prediction: a lower layer 80 % coarse, an upper layer of fines).
// Reduced: periodic sides W = 0.3 mm (6 coarse d) instead of walls at 1 mm; C1 = C2 = 0.1 instead of 0.025 in
// L0 = 1.5 mm, so that the sediment is still ≈ 5 coarse d high (S3: 8); drag with C_KD = 0.05 as in S3; E = 2.5e5 Pa
// (§9: overlaps ≈ 0.6 % of the fine radius in this thin bed). The run lasts until the fines are down and the bed
// is at rest (t ≈ 0.6 s; the fines need L0/v_fine = 0.84 s from the top of the box).
// Preserved: r1 = 25 µm, r2 = 50 µm, C1 = C2, rho, B, k_fr, the drag law, coarse-first insertion.
// Bottom band: this bed has only 26 coarse particles, ≈ 10 of them in the bottom 30 %, which is 1.5 coarse diameters
// (mostly the floor layer, where fines land between the first coarse particles); fines that the falling coarse
// particles push ahead of them dilute the kinematic 0.8 further. Five runs of this setup (seeds, W = 0.3 and
// 0.4 mm, C = 0.05 and 0.1) gave 0.60–0.69, against 0.74 at the S3 concentration in the slow test. The fast
// bound is therefore 0.55; the top band (<= 0.15) and a segregation index (lower minus upper half) >= 0.15 are kept
// sharp: without segregation (e.g. with adhesion, V20) the top 25 % is ≈ 0.5 coarse and the index ≈ 0.
TEST(Studies, V19BidisperseSegregates) {
  const double width = 3e-4, height = 1.5e-3;
  const Scenario s = bidisperse_scenario(width, height, 0.1, {.youngs_modulus = 2.5e5, .friction = 0.1}, 19, true);
  RunOptions o;
  o.duration = 1.2;
  o.min_time = 0.5;     // past the coarse landing; the fines then set the pace
  o.rest_speed = 1e-2;  // 1 % of the coarse v_t = 4 % of the fines' v_t
  const Outcome r = run_study(s, o);
  const Particles& p = r.particles;
  const double h = r.d.sediment_height;
  const double bottom = coarse_fraction(p, 0, 0.3 * h), top = coarse_fraction(p, 0.75 * h, h);
  std::size_t above = 0, coarse = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    above += p.z[i] > h + p.radius[i];
    coarse += p.species[i] == 0;
  }
  std::printf(
      "[V19] N = %zu (%zu coarse), t = %.3f s, H_sed = %.4g mm, coarse fraction: bottom 30 %% %.3f, top 25 %% "
      "%.3f, thirds %.3f %.3f %.3f, segregation index %.3f, phi_full %.4f, above H_sed %zu, max overlap %.3g "
      "r_min, %.1f s wall\n",
      p.size(), coarse, r.time, 1e3 * h, bottom, top, coarse_fraction(p, 0, h / 3),
      coarse_fraction(p, h / 3, 2 * h / 3), coarse_fraction(p, 2 * h / 3, h), r.d.segregation_index, r.d.porosity_full,
      above, r.max_overlap_ratio, r.wall_seconds);
  std::fflush(stdout);
  EXPECT_LT(r.time, o.duration) << "the bed did not come to rest";
  EXPECT_LE(above, 2u) << "fines still in suspension";
  EXPECT_GE(bottom, 0.55);
  EXPECT_LE(top, 0.15);
  EXPECT_GE(r.d.segregation_index, 0.15);
  EXPECT_LT(r.max_overlap_ratio, 0.01);
}

// ---------------------------------------------------------------------------------------------------------------
// V20 (§14): bidisperse S3 with K_ad = 100 N/m: the mean suspended cluster size exceeds 2 before the fines finish
// settling, and |coarse fraction - 0.5| <= 0.2 in each third of the sediment (the coarse particles sweep up the
// fines, so the sediment does not segregate).
// Reduced: the V19 box (periodic W = 0.3 mm, C1 = C2 = 0.1, L0 = 1.5 mm, C_KD = 0.05), E = 1e6 Pa and K_ad =
// 0.024 N/m, the overlap-preserving scaling of the fast examples (12.01 N/m at 5e8 Pa: delta_eq ≈ 1 % r for a coarse
// pair, ≈ 2 % r1 for a fine on the floor). K_ad is 9x the coarse–fine capture threshold at this E (0.28 N/m x
// (1e6/1e11)^0.4 = 0.0028 N/m), so a coarse particle keeps what it hits, as at 100 N/m; F_ad = 160 buoyant weights
// of a coarse particle. The run stops 20 ms after the last particle has landed.
// Suspended clusters: flakes among the particles that have never touched the floor or the sediment (GroundTracker);
// "before the fines finish settling" = before L0/v_fine (0.84 s). Thirds: of the deposit top H_dep (mean of the
// column maxima of z + r), because the loose adhesive deposit sits near C* = 0.3 and the §10 H_sed (also printed)
// can drop to the dense lower part. Extra, because the reduced K_ad = 0 bed (V19) has a top third ≈ 0.2–0.3 coarse,
// only just outside 0.5 +- 0.2: the top 25 % must hold >= 0.3 coarse (V19: <= 0.1).
// Note: the cluster criterion alone does not need adhesion in this model. Without hydrodynamic interaction the drag
// difference presses the fines that a coarse particle meets onto its front, so at K_ad = 0 the same run also has
// suspended flakes (mean size 4.1 at 0.1 s, 22 % of the suspended particles; with adhesion 12.0 and 56 %). The
// composition checks are the ones that fail without adhesion (top third 0.21, top 25 % 0.00).
TEST(Studies, V20AdhesiveBidisperseDoesNotSegregate) {
  const double width = 3e-4, height = 1.5e-3, k_ad = overlap_scaled_adhesion(1e6);
  const Scenario s =
      bidisperse_scenario(width, height, 0.1, {.youngs_modulus = 1e6, .friction = 0.1, .adhesion = k_ad}, 20, true);
  const DepositRun run = run_deposit(s, 0.02, 2e-3, 0.84);
  const Particles& p = run.r.particles;
  const double v_fine = run.r.v_t / 4, t_fines = height / v_fine;  // v ∝ r^2 at the same C_KD
  double max_mean = 0, t_max_mean = 0, mean_at_01 = 0, in_flakes_01 = 0;
  for (std::size_t k = 0; k < run.t.size(); ++k) {
    if (run.t[k] >= t_fines) break;
    if (run.cluster_mean[k] > max_mean) max_mean = run.cluster_mean[k], t_max_mean = run.t[k];
    if (run.t[k] <= 0.1) {
      mean_at_01 = run.cluster_mean[k];
      in_flakes_01 = run.cluster_mean[k] * static_cast<double>(run.cluster_count[k]) /
                     static_cast<double>(std::max<std::size_t>(run.suspended[k], 1));
    }
  }
  const double h = run.h_dep;
  const double thirds[3] = {coarse_fraction(p, 0, h / 3), coarse_fraction(p, h / 3, 2 * h / 3),
                            coarse_fraction(p, 2 * h / 3, h)};
  const double top = coarse_fraction(p, 0.75 * h, h);
  std::printf(
      "[V20] K_ad = %.4g N/m, N = %zu, all down at %.3f s (fines alone: %.3f s); suspended flakes: mean size "
      "%.2f at 0.1 s (%.0f %% of the suspended particles in flakes), max %.2f at %.3f s; H_dep = %.4g mm (H_sed %.4g mm), coarse fraction thirds %.3f %.3f "
      "%.3f, top 25 %% %.3f, segregation index %.3f, phi_interior %.4f, max overlap %.3g r_min, %.1f s wall\n",
      k_ad, p.size(), run.t_down, t_fines, mean_at_01, 100 * in_flakes_01, max_mean, t_max_mean, 1e3 * h,
      1e3 * run.r.d.sediment_height, thirds[0], thirds[1], thirds[2], top, run.r.d.segregation_index,
      run.porosity_interior, run.max_overlap, run.r.wall_seconds);
  std::fflush(stdout);
  ASSERT_GT(run.t_down, 0) << "not every particle landed before L0/v_fine";
  EXPECT_GT(max_mean, 2.0);
  for (double c : thirds) EXPECT_NEAR(c, 0.5, 0.2);
  EXPECT_GE(top, 0.3);
  EXPECT_LT(run.max_overlap, 0.03) << "beyond the fast examples' adhesive overlaps";
}

// ---------------------------------------------------------------------------------------------------------------
// V21 (§14, qualitative): S2 adhesion sweep. Claims: phi rises monotonically with K_ad from phi(0) ≈ 0.40; H_sed(t)
// is non-monotonic (it shrinks after deposition) at strong adhesion and monotonic at weak adhesion.
// Reduced: periodic W = 0.5 mm, L0 = 4 mm, C = 0.1 (N = 191; C stays below the deposit's solid fraction, which
// hit-and-stick deposition needs), E = 1e6 Pa, K_ad in {0, 0.003, 0.024} N/m = {0, 0.5, 4} x K_ad,crit(1e6)
// (0.6 N/m x (1e6/1e11)^0.4 = 0.006 N/m, equal spheres at v_t); 0.024 N/m keeps delta_eq ≈ 1 % r (fast examples'
// scaling), the strongest adhesion this E allows. Plus the strongest case at E = 1e7 Pa, K_ad = 0.24 N/m
// (16 K_ad,crit, F_ad = 1600 w_b). Each run lasts until every particle has landed, plus 0.05 s (0.15 s at 1e7).
// Porosity: of the deposit interior (the §10 bulk with the deposit top H_dep in place of H_sed), because the
// adhesive deposit is looser than C* = 0.3: the §10 H_sed misses most of it (printed).
// Findings: phi rises steeply and monotonically (0.41 -> 0.61 -> 0.75; 0.78 at 1e7), far beyond the paper's
// ≈ 0.46–0.49 at 100 N/m. At E = 1e6 the deposit compacts by ≈ 2–5 % of its mean height in the first <= 0.3 s after
// the last landing and then freezes, by amounts that differ between numerically equivalent runs (slow test); at
// E = 1e7 it does not move (E16: the contacts freeze). The claimed shrinkage is thus a softening effect here, not
// reproduced at strong adhesion. The test asserts what holds: the monotonic rise with margins, phi(0) in the
// (widened) V17 band, and at E = 1e7 a deposit frozen from the last landing on (mean height < 0.2 %, H_dep < 0.5 %).
TEST(Studies, V21AdhesionSweepQualitative) {
  const double width = 5e-4, height = 4e-3;
  struct Point {
    double youngs_modulus, adhesion, extra;
  };
  const Point points[4] = {{1e6, 0.0, 0.05},
                           {1e6, 0.003, 0.05},
                           {1e6, overlap_scaled_adhesion(1e6), 0.05},
                           {1e7, overlap_scaled_adhesion(1e7), 0.15}};
  double phi[4] = {0, 0, 0, 0}, post_z = 0, post_h = 0;
  for (int k = 0; k < 4; ++k) {
    const Point& q = points[k];
    const Scenario s = mono_scenario(
        width, height, 0.1, {.youngs_modulus = q.youngs_modulus, .friction = 0.1, .adhesion = q.adhesion}, 21, true);
    const DepositRun run = run_deposit(s, q.extra, 2e-3, 1.5);
    ASSERT_GT(run.t_down, 0) << "not every particle landed";
    phi[k] = run.porosity_interior;
    post_z = (run.zcm_down - run.zcm_end) / run.zcm_down;
    post_h = (run.h_down - run.h.back()) / run.h_down;
    std::printf(
        "[V21] E = %.0e K_ad = %.4g N/m: N = %zu, all down at %.3f s, end %.3f s; H_dep %.4g mm (at landing "
        "%.4g, peak %.4g), mean height %.4g mm; after the last landing: mean height %+.2f %%, H_dep %+.2f %%; "
        "H_sed %.4g mm; phi_interior %.4f, phi_bulk(H_sed) %.4f; max overlap %.3g r; %.1f s wall\n",
        q.youngs_modulus, q.adhesion, run.r.particles.size(), run.t_down, run.r.time, 1e3 * run.h_dep, 1e3 * run.h_down,
        1e3 * run.h_peak, 1e3 * run.zcm_end, -100 * post_z, -100 * post_h, 1e3 * run.r.d.sediment_height, phi[k],
        run.r.d.porosity_bulk, run.max_overlap, run.r.wall_seconds);
    std::fflush(stdout);
    EXPECT_LT(run.max_overlap, 0.02);
  }
  EXPECT_NEAR(phi[0], 0.395, 0.025 + 0.02) << "phi(0): the V17 band 0.37–0.42, widened as in V17";
  EXPECT_GE(phi[1] - phi[0], 0.05) << "phi must rise with K_ad";
  EXPECT_GE(phi[2] - phi[1], 0.05) << "phi must rise with K_ad";
  EXPECT_GE(phi[3], phi[2] - 0.03) << "stronger relative adhesion must not densify";
  // post_z, post_h: of the last point (E = 1e7).
  EXPECT_LT(std::abs(post_z), 2e-3) << "strong adhesion: the deposit compacts after the last landing";
  EXPECT_LT(std::abs(post_h), 5e-3) << "strong adhesion: the deposit height changes after the last landing";
}

}  // namespace
}  // namespace sedem::studies

// Hand mutations (test-local copies of this file, not kept), each of which makes its test fail:
// * V15 with log-normal radii, sigma_ln = 0.01 truncated to +-2 %: 2870 suspended contacts, velocity spread 10.8 v_t.
// * V17 with k_fr = 0 in the frictional run: phi(0.1) - phi(0) = 0 < 0.02.
// * V19 with adhesion (K_ad = 0.006 N/m at E = 2.5e5): coarse fraction bottom 0.48, top 0.47, index 0.07, fines
//   still in suspension.
// * V20 without adhesion: top third 0.21 coarse, top 25 % 0.00 (the flake criterion alone still passes, see V20).
