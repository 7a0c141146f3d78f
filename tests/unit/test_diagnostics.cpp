// Diagnostics (PHYSICS.md §10) on hand-built configurations, against values worked out here independently: cap
// volumes, exact fractions of a sphere, a Monte-Carlo estimate and a quadrature of the sphere–box volume, the
// simple-cubic solid fraction pi/6, hand-made profiles and contact graphs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "analysis/diagnostics.hpp"
#include "core/particles.hpp"
#include "core/random.hpp"
#include "core/units.hpp"

namespace sedem::analysis {
namespace {

constexpr double kPi = units::pi;
constexpr double kR = 5e-5;  // reference radius [m]

double ball(double r) { return 4.0 / 3.0 * kPi * r * r * r; }
// Cap of height h of a sphere of radius r (closed form, independent of the code's slab formula).
double cap(double r, double h) { return kPi * h * h * (3 * r - h) / 3; }

void expect_rel(double actual, double expected, double tol) {
  EXPECT_NEAR(actual, expected, tol * std::abs(expected)) << "actual " << actual << " expected " << expected;
}

void add_particle(Particles& p, double x, double y, double z, double r, std::int32_t species = 0) {
  p.x.push_back(x);
  p.y.push_back(y);
  p.z.push_back(z);
  for (auto* v : {&p.vx, &p.vy, &p.vz, &p.fx, &p.fy, &p.fz, &p.mass, &p.inv_mass}) v->push_back(0.0);
  p.radius.push_back(r);
  p.id.push_back(static_cast<std::int64_t>(p.id.size()));
  p.species.push_back(species);
}

// Simple cubic packing of touching spheres of radius r: n x n per layer, `layers` layers starting at z = z_base,
// centres at ((i + 1/2) a + shift) wrapped into [0, n a) laterally, a = 2 r.
void add_lattice(Particles& p, int n, int layers, double r, double z_base = 0, double shift = 0,
                 std::int32_t species = 0) {
  const double a = 2 * r, w = n * a;
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double x = std::fmod((i + 0.5) * a + shift, w), y = std::fmod((j + 0.5) * a + shift, w);
        add_particle(p, x, y, z_base + (k + 0.5) * a, r, species);
      }
}

// ---- Reference sphere–box volume by quadrature (the textbook route, written independently of the code) ----

// Gauss–Legendre nodes and weights on [-1, 1] (Newton on the three-term recurrence).
std::pair<std::vector<double>, std::vector<double>> gauss_legendre(int n) {
  std::vector<double> x(n), w(n);
  for (int i = 0; i < n; ++i) {
    double t = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 1;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = t;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * t * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (t * p1 - p0) / (t * t - 1);
      const double step = p1 / dp;
      t -= step;
      if (std::abs(step) < 1e-16) break;
    }
    x[i] = t;
    w[i] = 2 / ((1 - t * t) * dp * dp);
  }
  return {x, w};
}

// Area of the disk of radius rho about the origin inside [u0,u1] x [v0,v1]: the integral over x of the clipped
// chord, piecewise between the x where the circle crosses y = v0 or v1, with F(x) = (x s + rho^2 asin(x/rho))/2 the
// primitive of s = sqrt(rho^2 - x^2).
double disk_rectangle_area(double rho, double u0, double u1, double v0, double v1) {
  const double xa = std::max(u0, -rho), xb = std::min(u1, rho);
  if (!(xb > xa)) return 0;
  auto primitive = [rho](double x) {
    const double s = std::sqrt(std::max(0.0, rho * rho - x * x));
    return 0.5 * (x * s + rho * rho * std::asin(std::clamp(x / rho, -1.0, 1.0)));
  };
  std::vector<double> cuts{xa, xb};
  for (double v : {v0, v1})
    if (std::abs(v) < rho)
      for (double x : {-std::sqrt(rho * rho - v * v), std::sqrt(rho * rho - v * v)})
        if (x > xa && x < xb) cuts.push_back(x);
  std::sort(cuts.begin(), cuts.end());
  double area = 0;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double p = cuts[k], q = cuts[k + 1], m = 0.5 * (p + q);
    const double s = std::sqrt(rho * rho - m * m);
    if (std::min(v1, s) <= std::max(v0, -s)) continue;
    const double arc = primitive(q) - primitive(p);
    area += (v1 < s ? v1 * (q - p) : arc) - (v0 > -s ? v0 * (q - p) : -arc);
  }
  return area;
}

// Volume of the sphere inside the box: the disk–rectangle area integrated over z, split where the disk's radius
// equals the distance to a face or a corner (kinks of the integrand), each piece mapped by t = smoothstep(u) (which
// removes the half-integer powers at the tangency kinks) and integrated by composite 20-point Gauss–Legendre.
double reference_box_volume(double xc, double yc, double zc, double r, const Region& b) {
  const double u0 = b.x0 - xc, u1 = b.x1 - xc, v0 = b.y0 - yc, v1 = b.y1 - yc;
  const double ta = std::max(b.z0 - zc, -r), tb = std::min(b.z1 - zc, r);
  if (!(tb > ta)) return 0;
  std::vector<double> cuts{ta, tb};
  for (double k : {u0, u1, v0, v1, std::hypot(u0, v0), std::hypot(u0, v1), std::hypot(u1, v0), std::hypot(u1, v1)})
    if (std::abs(k) < r)
      for (double t : {-std::sqrt(r * r - k * k), std::sqrt(r * r - k * k)})
        if (t > ta && t < tb) cuts.push_back(t);
  std::sort(cuts.begin(), cuts.end());
  static const auto rule = gauss_legendre(20);
  constexpr int kSub = 16;
  double volume = 0;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double lo = cuts[k], len = cuts[k + 1] - cuts[k];
    for (int s = 0; s < kSub; ++s)
      for (std::size_t g = 0; g < rule.first.size(); ++g) {
        const double u = (s + 0.5 * (rule.first[g] + 1)) / kSub, du = 0.5 * rule.second[g] / kSub;
        const double t = lo + len * u * u * (3 - 2 * u), dt = len * 6 * u * (1 - u);
        const double rho = std::sqrt(std::max(0.0, r * r - t * t));
        volume += du * dt * disk_rectangle_area(rho, u0, u1, v0, v1);
      }
  }
  return volume;
}

// ---- Volumes ----

TEST(DiagnosticsVolume, SlabCapsAgainstClosedForm) {
  // Unit sphere at the origin, so that the plane positions below are exact and a thin cap is not blurred by the
  // rounding of its own bounds.
  const double r = 1, zc = 0;
  EXPECT_EQ(sphere_slab_volume(zc, r, zc + r, zc + 5 * r), 0.0);          // above the sphere
  EXPECT_EQ(sphere_slab_volume(zc, r, -3, zc - r), 0.0);                  // below it
  EXPECT_EQ(sphere_slab_volume(zc, r, zc + 0.2 * r, zc - 0.2 * r), 0.0);  // inverted slab
  expect_rel(sphere_slab_volume(zc, r, -10, 10), ball(r), 1e-15);         // contains it
  for (double h : {0x1p-20, 0x1p-7, 0.3, 1.0, 1.7}) {
    // cut once, from above (the top cap) and from below (the bottom cap)
    expect_rel(sphere_slab_volume(zc, r, r - h, 3 * r), cap(r, h), 1e-14);
    expect_rel(sphere_slab_volume(zc, r, -4 * r, -r + h), cap(r, h), 1e-14);
  }
  // cut twice: the difference of two caps, e.g. the band between 0.2 r and 0.7 r above the centre
  expect_rel(sphere_slab_volume(zc, r, 0.2, 0.7), cap(r, 0.8) - cap(r, 0.3), 1e-13);
  expect_rel(sphere_slab_volume(zc, r, -0.5, 0.25), ball(r) - cap(r, 0.5) - cap(r, 0.75), 1e-13);
  // SI scale, off the origin.
  const double rs = kR, zs = 3 * kR;
  expect_rel(sphere_slab_volume(zs, rs, zs, zs + 2 * rs), ball(rs) / 2, 1e-14);
  expect_rel(sphere_slab_volume(zs, rs, zs + 0.4 * rs, 1), cap(rs, 0.6 * rs), 1e-13);
}

TEST(DiagnosticsVolume, BoxLaterallyLargeIsTheSlab) {
  const double r = kR, xc = 0.4e-3, yc = 0.6e-3, zc = 0.2e-3;
  for (double z0 : {zc - 2 * r, zc - 0.9 * r, zc - 0.1 * r, zc + 0.5 * r}) {
    const double z1 = z0 + 0.8 * r;
    const Region box{0, 1e-3, 0, 1e-3, z0, z1};
    expect_rel(sphere_box_volume(xc, yc, zc, r, box), sphere_slab_volume(zc, r, z0, z1), 1e-13);
  }
  // The same slab along x and along y: only one axis cuts, a cap from the side.
  expect_rel(sphere_box_volume(xc, yc, zc, r, {xc + 0.3 * r, 1, -1, 1, -1, 1}), cap(r, 0.7 * r), 1e-12);
  expect_rel(sphere_box_volume(xc, yc, zc, r, {-1, 1, -1, yc - 0.6 * r, -1, 1}), cap(r, 0.4 * r), 1e-12);
}

TEST(DiagnosticsVolume, BoxFacesThroughTheCentreGiveExactFractions) {
  const double r = kR, xc = 1e-4, yc = 2e-4, zc = 3e-4, big = 1;
  const double v = ball(r);
  // Halves along each axis, both sides.
  expect_rel(sphere_box_volume(xc, yc, zc, r, {xc, big, -big, big, -big, big}), v / 2, 1e-14);
  expect_rel(sphere_box_volume(xc, yc, zc, r, {-big, big, -big, yc, -big, big}), v / 2, 1e-14);
  expect_rel(sphere_box_volume(xc, yc, zc, r, {-big, big, -big, big, zc, big}), v / 2, 1e-14);
  // Quarters: two faces through the centre.
  expect_rel(sphere_box_volume(xc, yc, zc, r, {xc, big, yc, big, -big, big}), v / 4, 1e-14);
  expect_rel(sphere_box_volume(xc, yc, zc, r, {-big, xc, -big, big, zc, big}), v / 4, 1e-14);
  expect_rel(sphere_box_volume(xc, yc, zc, r, {-big, big, -big, yc, -big, zc}), v / 4, 1e-14);
  // Octants: all eight.
  for (int m = 0; m < 8; ++m) {
    const Region octant{m & 1 ? xc : -big, m & 1 ? big : xc,  m & 2 ? yc : -big,
                        m & 2 ? big : yc,  m & 4 ? zc : -big, m & 4 ? big : zc};
    expect_rel(sphere_box_volume(xc, yc, zc, r, octant), v / 8, 1e-14);
  }
  // Faces tangent to the sphere from outside and from inside.
  EXPECT_EQ(sphere_box_volume(xc, yc, zc, r, {xc + r, big, -big, big, -big, big}), 0.0);
  expect_rel(sphere_box_volume(xc, yc, zc, r, {xc - r, xc + r, yc - r, yc + r, zc - r, zc + r}), v, 1e-14);
}

TEST(DiagnosticsVolume, BoxGenericCutAgainstMonteCarlo) {
  // Unit sphere at the origin, three faces cutting it (one pair of opposite faces in x) and two corners inside.
  const double r = 1;
  const Region box{-0.3, 0.8, 0.2, 5, -5, 0.45};
  const double v = sphere_box_volume(0, 0, 0, r, box);
  // Uniform points in box ∩ [-1, 1]^3.
  const Region sample{std::max(box.x0, -r), std::min(box.x1, r),  std::max(box.y0, -r),
                      std::min(box.y1, r),  std::max(box.z0, -r), std::min(box.z1, r)};
  Rng rng(20240611);
  constexpr int kPoints = 1000000;
  int inside = 0;
  for (int i = 0; i < kPoints; ++i) {
    const double x = rng.uniform(sample.x0, sample.x1), y = rng.uniform(sample.y0, sample.y1),
                 z = rng.uniform(sample.z0, sample.z1);
    if (x * x + y * y + z * z <= r * r) ++inside;
  }
  const double f = static_cast<double>(inside) / kPoints;
  const double estimate = f * sample.volume(), sigma = std::sqrt(f * (1 - f) / kPoints) * sample.volume();
  EXPECT_NEAR(v, estimate, 4 * sigma) << "sigma " << sigma;
  EXPECT_GT(v, 0.05);  // a real cut, not a sliver
}

TEST(DiagnosticsVolume, BoxAgainstQuadratureAndAdditivity) {
  const double r = kR, xc = 2e-4, yc = 3e-4, zc = 1e-4, v = ball(r);
  const std::vector<Region> boxes{
      {xc - 0.35 * r, xc + 0.6 * r, yc - 2 * r, yc + 0.45 * r, zc - 0.7 * r, zc + 2 * r},       // 4 faces, 2 in x
      {xc + 0.3 * r, xc + 2 * r, yc + 0.25 * r, yc + 2 * r, zc + 0.4 * r, zc + 2 * r},          // corner in the sphere
      {xc - 0.5 * r, xc + 0.55 * r, yc - 0.6 * r, yc + 0.4 * r, zc - 0.45 * r, zc + 0.65 * r},  // six faces
      {xc + 0.6 * r, xc + 2 * r, yc + 0.6 * r, yc + 2 * r, zc - 2 * r, zc + 2 * r},             // edge, corner outside
      {xc - 0.7 * r, xc + 2 * r, yc - 0.8 * r, yc + 2 * r, zc - 0.75 * r, zc + 2 * r},          // three near the rim
  };
  for (const Region& b : boxes) {
    const double reference = reference_box_volume(xc, yc, zc, r, b);
    EXPECT_NEAR(sphere_box_volume(xc, yc, zc, r, b), reference, 1e-12 * v) << "reference " << reference;
  }
  // The eight boxes meeting at a generic point inside the sphere tile it; so do the two halves of a cut box.
  const double px = xc + 0.23 * r, py = yc - 0.41 * r, pz = zc + 0.17 * r, big = 1;
  double sum = 0;
  for (int m = 0; m < 8; ++m)
    sum += sphere_box_volume(xc, yc, zc, r,
                             {m & 1 ? px : -big, m & 1 ? big : px, m & 2 ? py : -big, m & 2 ? big : py,
                              m & 4 ? pz : -big, m & 4 ? big : pz});
  EXPECT_NEAR(sum, v, 1e-14 * v);
  const Region& b = boxes[2];
  const double split = zc + 0.1 * r;
  EXPECT_NEAR(sphere_box_volume(xc, yc, zc, r, {b.x0, b.x1, b.y0, b.y1, b.z0, split}) +
                  sphere_box_volume(xc, yc, zc, r, {b.x0, b.x1, b.y0, b.y1, split, b.z1}),
              sphere_box_volume(xc, yc, zc, r, b), 1e-14 * v);
}

TEST(DiagnosticsVolume, BoxInsideOrOutsideTheSphere) {
  const double r = kR;
  const Region inner{-0.3 * r, 0.2 * r, -0.1 * r, 0.4 * r, -0.25 * r, 0.3 * r};  // farthest corner at 0.6 r
  expect_rel(sphere_box_volume(0, 0, 0, r, inner), inner.volume(), 1e-14);
  EXPECT_EQ(sphere_box_volume(0, 0, 0, r, {0.8 * r, 2 * r, 0.8 * r, 2 * r, -r, r}), 0.0);  // corner beyond the rim
  EXPECT_EQ(sphere_box_volume(0, 0, 0, r, {-r, r, 2 * r, 3 * r, -r, r}), 0.0);
  EXPECT_EQ(sphere_box_volume(0, 0, 0, r, {r, -r, -r, r, -r, r}), 0.0);  // inverted
  EXPECT_EQ((Region{0, 1, 0, 1, 2, 1}.volume()), 0.0);
  EXPECT_EQ((Region{0, 1, 0, 2, 0, 3}.volume()), 6.0);
}

// ---- Porosity of a simple cubic packing: solid fraction pi/6 in any box whose sides are whole multiples of the
// lattice spacing (the indicator is a-periodic in each coordinate), wherever the faces cut the spheres. The piece a
// face cuts from one sphere is completed by the opposite face's piece of the sphere a whole number of cells away, so
// these check the bookkeeping of cut spheres; the volume tests above check the cut volumes themselves ----

TEST(DiagnosticsPorosity, SimpleCubicWholeCells) {
  const double r = kR, a = 2 * r;
  Particles p;
  add_lattice(p, 6, 6, r);
  const double phi = 1 - kPi / 6;
  const Region cells{a, 5 * a, 2 * a, 4 * a, a, 4 * a};
  expect_rel(1 - solid_volume(p, cells, false) / cells.volume(), phi, 1e-12);
  const Region layers{0, 6 * a, 0, 6 * a, 2 * a, 5 * a};
  expect_rel(1 - solid_volume(p, layers, true) / layers.volume(), phi, 1e-12);
  expect_rel(1 - solid_volume(p, layers, false) / layers.volume(), phi, 1e-12);
  // Boundaries through the sphere centres: each unit of the shifted lattice holds eight octants.
  const Region centred{0.5 * a, 4.5 * a, 1.5 * a, 3.5 * a, 0.5 * a, 5.5 * a};
  expect_rel(1 - solid_volume(p, centred, false) / centred.volume(), phi, 1e-12);
}

TEST(DiagnosticsPorosity, SimpleCubicRegionCuttingSpheres) {
  const double r = kR, a = 2 * r;
  Particles p;
  add_lattice(p, 6, 6, r);
  const double phi = 1 - kPi / 6;
  // Faces at generic offsets: spheres cut by one, two and three planes.
  const Region cut{0.3 * a, 3.3 * a, 0.7 * a, 2.7 * a, 1.1 * a, 5.1 * a};
  expect_rel(1 - solid_volume(p, cut, false) / cut.volume(), phi, 1e-12);
  const Region thin{1.37 * a, 2.37 * a, 2.81 * a, 3.81 * a, 0.93 * a, 1.93 * a};  // one cell, 8 spheres cut
  expect_rel(1 - solid_volume(p, thin, false) / thin.volume(), phi, 1e-12);
  // Full width: a slab at a generic height spanning three layers.
  const Region slab{0, 6 * a, 0, 6 * a, 1.21 * a, 4.21 * a};
  expect_rel(1 - solid_volume(p, slab, true) / slab.volume(), phi, 1e-12);
  // Not whole cells: a box around one sphere's top only, against the cap.
  const Region top{0, a, 0, a, 0.5 * a + 0.5 * r, a};
  expect_rel(solid_volume(p, top, false), cap(r, 0.5 * r), 1e-12);
}

// ---- Profile and sediment height ----

TEST(DiagnosticsProfile, UniformLattice) {
  const double r = kR, a = 2 * r;
  const int n = 5, layers = 4;
  Particles p;
  add_lattice(p, n, 2, r, 0, 0, 1);      // species 1 below
  add_lattice(p, n, 2, r, 2 * a, 0, 0);  // species 0 above
  const double w = n * a;
  for (double bin : {a, a / 2}) {
    const auto bins = static_cast<std::size_t>(std::lround(6 * a / bin));
    const Profile prof = concentration_profile(p, w, bin, bins, 2);
    ASSERT_EQ(prof.z.size(), bins);
    ASSERT_EQ(prof.by_species.size(), 2u);
    EXPECT_EQ(prof.bin, bin);
    for (std::size_t k = 0; k < bins; ++k) {
      expect_rel(prof.z[k], (k + 0.5) * bin, 1e-15);
      const bool in_lattice = prof.z[k] < layers * a;
      const bool lower = prof.z[k] < 2 * a;
      EXPECT_NEAR(prof.concentration[k], in_lattice ? kPi / 6 : 0.0, 1e-13) << k;
      EXPECT_NEAR(prof.by_species[1][k], in_lattice && lower ? kPi / 6 : 0.0, 1e-13) << k;
      EXPECT_NEAR(prof.by_species[0][k], in_lattice && !lower ? kPi / 6 : 0.0, 1e-13) << k;
    }
  }
}

TEST(DiagnosticsProfile, SlabsCuttingOneSphere) {
  // One sphere, slabs of 0.8 r: slab k holds the part of the sphere in [0.8 k r, 0.8 (k+1) r).
  const double r = kR, zc = 1.3 * r, bin = 0.8 * r, w = 4 * r;
  Particles p;
  add_particle(p, 2 * r, 2 * r, zc, r);
  const Profile prof = concentration_profile(p, w, bin, 4, 1);
  // Slab bounds relative to the bottom of the sphere (0.3 r): the sphere fills [0.3 r, 2.3 r).
  const double s = w * w * bin;
  expect_rel(prof.concentration[0] * s, cap(r, 0.5 * r), 1e-12);                    // [0, 0.8 r)
  expect_rel(prof.concentration[1] * s, cap(r, 1.3 * r) - cap(r, 0.5 * r), 1e-12);  // [0.8 r, 1.6 r)
  expect_rel(prof.concentration[2] * s, ball(r) - cap(r, 1.3 * r), 1e-12);          // [1.6 r, 2.4 r)
  EXPECT_EQ(prof.concentration[3], 0.0);
  expect_rel(prof.by_species[0][1], prof.concentration[1], 1e-15);
  // A profile that stops inside the sphere counts only the part below its top.
  const Profile cut = concentration_profile(p, w, bin, 2, 0);
  EXPECT_TRUE(cut.by_species.empty());
  expect_rel(cut.concentration[1] * s, cap(r, 1.3 * r) - cap(r, 0.5 * r), 1e-12);
}

TEST(DiagnosticsSedimentHeight, HandBuiltProfiles) {
  auto make = [](std::vector<double> c) {
    Profile prof;
    prof.bin = 1;
    for (std::size_t k = 0; k < c.size(); ++k) prof.z.push_back(k + 0.5);
    prof.concentration = std::move(c);
    return prof;
  };
  // Crossing between slab 1 (0.5) and 2 (0.1): halfway from 1.5 to 2.5.
  EXPECT_DOUBLE_EQ(sediment_height(make({0.6, 0.5, 0.1, 0.0}), 0.3), 2.0);
  // Not monotone: the highest slab reaching C* counts (2.5, a third of the way to 3.5).
  EXPECT_DOUBLE_EQ(sediment_height(make({0.6, 0.2, 0.4, 0.1}), 0.3), 2.5 + 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(sediment_height(make({0.6, 0.3, 0.1}), 0.3), 1.5);  // exactly C*: the centre itself
  EXPECT_DOUBLE_EQ(sediment_height(make({0.6, 0.5}), 0.3), 1.5);       // top slab: its centre
  EXPECT_EQ(sediment_height(make({0.1, 0.2, 0.05}), 0.3), 0.0);        // never reached
  EXPECT_EQ(sediment_height(make({}), 0.3), 0.0);
}

// ---- Flakes ----

TEST(DiagnosticsClusters, JoinedClustersCountOnceAndSinglesNotAtAll) {
  const std::size_t n = 13;
  std::vector<std::uint8_t> selected(n, 1);
  selected[7] = 0;
  selected[9] = 0;
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> contacts{
      {0, 1},   {1, 2},   {2, 0},  // cluster A (a triangle)
      {3, 4},                      // cluster B
      {2, 3},                      // one contact joins A and B: one flake of 5
      {7, 0},                      // unselected end: ignored
      {8, 9},                      // 9 unselected: 8 stays single
      {10, 11}, {11, 10},          // a pair, listed twice
      {12, 12},                    // a self-contact is not a flake
  };
  const Clusters c = find_clusters(n, selected, contacts);  // 5 and 6 are isolated
  EXPECT_EQ(c.count, 2);
  EXPECT_EQ(c.largest, 5);
  EXPECT_DOUBLE_EQ(c.mean_size, 3.5);
  const Clusters none = find_clusters(4, std::vector<std::uint8_t>(4, 1), {});
  EXPECT_EQ(none.count, 0);
  EXPECT_EQ(none.largest, 0);
  EXPECT_EQ(none.mean_size, 0.0);
}

// ---- Segregation ----

TEST(DiagnosticsSegregation, CoarseThresholdAndFraction) {
  Particles bi;
  add_particle(bi, 0, 0, 1, 2.5e-5);
  add_particle(bi, 0, 0, 2, 5e-5);
  add_particle(bi, 0, 0, 3, 2.5e-5);
  EXPECT_DOUBLE_EQ(coarse_threshold(bi), 3.75e-5);  // discrete sizes: the mean of the two
  // Coarse fraction by solid volume: one coarse (8 units) and two fine (1 each) in [0, 4): 8/10.
  EXPECT_DOUBLE_EQ(coarse_fraction(bi, 3.75e-5, 0, 4), 0.8);
  EXPECT_DOUBLE_EQ(coarse_fraction(bi, 3.75e-5, 2, 3), 1.0);  // [2, 3): the coarse one only
  EXPECT_EQ(coarse_fraction(bi, 3.75e-5, 3, 3.5), 0.0);
  EXPECT_TRUE(std::isnan(coarse_fraction(bi, 3.75e-5, 4, 5)));  // nobody there

  Particles mono;
  for (int i = 0; i < 5; ++i) add_particle(mono, 0, 0, i, kR * (1 + 1e-12 * i));
  EXPECT_TRUE(std::isinf(coarse_threshold(mono)));
  EXPECT_TRUE(std::isinf(coarse_threshold(Particles{})));

  // Continuous: eleven radii 1.000 .. 1.010 (x kR) of nearly equal volume, increasing; half the volume is reached at
  // the sixth, 1.005 kR.
  Particles poly;
  for (int i = 0; i < 11; ++i) add_particle(poly, 0, 0, i, kR * (1 + 0.001 * i));
  EXPECT_DOUBLE_EQ(coarse_threshold(poly), kR * 1.005);
}

// Two layers of equal thickness (3 coarse layers of d = 2e-4 m below or above 6 fine layers of 1e-4 m), W = 1 mm.
Particles column(bool coarse_below) {
  Particles p;
  const double rc = 5e-5, rf = 2.5e-5, h = 3e-4;
  if (coarse_below) {
    add_lattice(p, 10, 3, rc, 0, 0, 1);
    add_lattice(p, 20, 6, rf, h, 0, 0);
  } else {
    add_lattice(p, 20, 6, rf, 0, 0, 0);
    add_lattice(p, 10, 3, rc, h, 0, 1);
  }
  return p;
}

// z_max above the top keeps an empty slab above the column, so H_sed = 5.93e-4 m (C* = 0.3) and H/2 lies between
// the layers' centres (at most 2.75e-4 m below, at least 3.125e-4 m above).
DiagnosticSettings column_settings() { return {.width = 1e-3, .periodic = false, .diameter = 1e-4, .z_max = 6.5e-4}; }

TEST(DiagnosticsSegregation, SegregatedColumns) {
  for (bool coarse_below : {true, false}) {
    const Particles p = column(coarse_below);
    const Diagnostics d = compute_diagnostics(p, std::vector<std::int32_t>(p.size(), 4), {}, column_settings());
    // Both layers fill pi/6 of their slabs: H_sed = 5.5e-4 + (1 - 0.3/(pi/6)) 1e-4 m.
    expect_rel(d.sediment_height, 5.5e-4 + (1 - 0.3 / (kPi / 6)) * 1e-4, 1e-12);
    EXPECT_DOUBLE_EQ(d.segregation_index, coarse_below ? 1.0 : -1.0);
  }
  // One size: no coarse fraction.
  Particles mono;
  add_lattice(mono, 10, 6, 5e-5);
  const Diagnostics d = compute_diagnostics(mono, std::vector<std::int32_t>(mono.size(), 4), {}, column_settings());
  EXPECT_TRUE(std::isnan(d.segregation_index));
}

// ---- Everything together ----

TEST(DiagnosticsCompute, SimpleCubicSedimentWithSuspension) {
  const double r = kR, a = 2 * r;
  const int n = 8, layers = 10;
  for (bool periodic : {false, true}) {
    Particles p;
    // With periodic sides the lattice is shifted by a/3 and wrapped, so spheres straddle x = W and y = W.
    add_lattice(p, n, layers, r, 0, periodic ? a / 3 : 0);
    const std::size_t sediment = p.size();
    // 100 suspended particles on a vertical line far above, half a diameter apart (C < 0.1 in each slab).
    const double base = (layers + 10) * a;
    for (int k = 0; k < 100; ++k) add_particle(p, 2.5 * a, 3.5 * a, base + 0.5 * k * a, r);
    std::vector<std::int32_t> contacts(p.size(), 4);
    for (std::size_t i = 0; i < static_cast<std::size_t>(n * n * (layers - 2)); ++i) contacts[i] = 6;
    const auto s = [&](std::uint32_t k) { return static_cast<std::uint32_t>(sediment + k); };
    const std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs{
        {0, 1}, {s(0), s(1)}, {s(1), s(2)}, {s(5), s(6)}, {s(9), 3}};  // two flakes above H_sed
    DiagnosticSettings set{
        .width = n * a, .periodic = periodic, .diameter = a, .c_star = kPi / 12, .z_max = base + 50 * a};
    // C* = pi/12 is half of the lattice's pi/6: the crossing lies halfway to the empty slab above, at L a, so both
    // porosity regions span whole cells.
    Diagnostics d = compute_diagnostics(p, contacts, pairs, set);
    expect_rel(d.sediment_height, layers * a, 1e-12);
    expect_rel(d.porosity_full, 1 - kPi / 6, 1e-12);
    expect_rel(d.porosity_bulk, 1 - kPi / 6, 1e-12);
    expect_rel(d.paper_layer_height, (layers - 2) * a, 1e-14);       // the top of layer L-3
    expect_rel(d.suspension_interface, base + 0.5 * 98 * a, 1e-14);  // nearest rank: the 99th of 100
    EXPECT_EQ(d.clusters.count, 2);
    EXPECT_EQ(d.clusters.largest, 3);
    EXPECT_DOUBLE_EQ(d.clusters.mean_size, 2.5);
    EXPECT_TRUE(std::isnan(d.segregation_index));

    // C* = 0.3: H = (L - 1/2) a + (1 - 0.3/(pi/6)) a; the top layer contributes the cap below H.
    set.c_star = 0.3;
    d = compute_diagnostics(p, contacts, pairs, set);
    const double h = (layers - 0.5) * a + (1 - 0.3 / (kPi / 6)) * a;
    expect_rel(d.sediment_height, h, 1e-12);
    const double solids = n * n * ((layers - 1) * ball(r) + cap(r, h - (layers - 1) * a));
    expect_rel(d.porosity_full, 1 - solids / (n * a * n * a * h), 1e-12);
  }
}

TEST(DiagnosticsCompute, EmptyRegionsGiveNaN) {
  const double r = kR, a = 2 * r;
  Particles p;
  add_lattice(p, 6, 4, r);  // H_sed = 4a < 6d: no bulk
  DiagnosticSettings set{.width = 6 * a, .diameter = a, .c_star = kPi / 12, .z_max = 4.5 * a};
  Diagnostics d = compute_diagnostics(p, std::vector<std::int32_t>(p.size(), 0), {}, set);
  expect_rel(d.sediment_height, 4 * a, 1e-12);
  expect_rel(d.porosity_full, 1 - kPi / 6, 1e-12);
  EXPECT_TRUE(std::isnan(d.porosity_bulk));
  EXPECT_EQ(d.paper_layer_height, 0.0);
  EXPECT_EQ(d.suspension_interface, 0.0);
  EXPECT_EQ(d.clusters.count, 0);

  // Dilute: no slab reaches C*, so H = 0, every particle is suspended and both porosities are undefined.
  Particles dilute;
  for (int k = 0; k < 10; ++k) add_particle(dilute, 3 * a, 3 * a, (k + 0.5) * 4 * a, r);
  set.z_max = 40 * a;
  d = compute_diagnostics(dilute, std::vector<std::int32_t>(dilute.size(), 0), {{2, 3}}, set);
  EXPECT_EQ(d.sediment_height, 0.0);
  EXPECT_TRUE(std::isnan(d.porosity_full));
  EXPECT_TRUE(std::isnan(d.porosity_bulk));
  expect_rel(d.suspension_interface, 9.5 * 4 * a, 1e-14);  // ceil(0.99 * 10) = 10th of 10: the highest
  EXPECT_EQ(d.clusters.count, 1);
  EXPECT_EQ(d.clusters.largest, 2);

  const Diagnostics none = compute_diagnostics(Particles{}, {}, {}, set);
  EXPECT_EQ(none.sediment_height, 0.0);
  EXPECT_TRUE(std::isnan(none.porosity_full));
  EXPECT_TRUE(std::isnan(none.segregation_index));
}

// ---- Pressure ----

TEST(DiagnosticsPressure, KnownForce) {
  Particles p;
  add_particle(p, 0, 0, 0, 5e-5);
  add_particle(p, 0, 0, 1, 2.5e-5);
  const std::vector<double> pr = particle_pressure(p, {1e-3, 0.0});
  ASSERT_EQ(pr.size(), 2u);
  expect_rel(pr[0], 31830.988618379067, 1e-12);  // 1 mN over 4 pi (50 um)^2 = 3.1416e-8 m^2
  EXPECT_EQ(pr[1], 0.0);
}

}  // namespace
}  // namespace sedem::analysis
