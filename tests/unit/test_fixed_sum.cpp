// The fixed-point sums of parallel/fixed_sum.hpp (the fluid column's reductions over ranks): independent of the order
// and the split of the terms, within a quantum of the true sum, carried exactly through the four limbs that MPI adds;
// and the column's slabs, bit for bit the same whatever the order of the particles' slots.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "integrate/fluid_column.hpp"
#include "parallel/fixed_sum.hpp"

namespace sedem {
namespace {

using parallel::Fixed;

std::vector<double> random_terms(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> t(n);
  for (double& v : t) v = u(rng) * std::pow(10.0, 8 * u(rng));  // magnitudes over 16 decades, both signs
  return t;
}

double largest(const std::vector<double>& t) {
  double m = 0;
  for (double v : t) m = std::max(m, std::abs(v));
  return m;
}

TEST(FixedSum, DoesNotDependOnTheOrderOrTheSplit) {
  // A double sum of these terms changes with their order (checked: the test would not show anything otherwise); the
  // fixed-point sum does not, nor when the terms are split into three partial sums added through the limbs.
  std::vector<double> t = random_terms(5000, 7);
  const int e = parallel::fixed_exponent(largest(t));
  auto fixed_sum = [&](const std::vector<double>& terms) {
    Fixed s = 0;
    for (double v : terms) s += parallel::to_fixed(v, e);
    return s;
  };
  const Fixed reference = fixed_sum(t);
  const double plain = std::accumulate(t.begin(), t.end(), 0.0);
  std::vector<double> shuffled = t;
  std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937_64(3));
  EXPECT_NE(std::accumulate(shuffled.begin(), shuffled.end(), 0.0), plain);
  EXPECT_TRUE(fixed_sum(shuffled) == reference);
  // Three "ranks": partial sums as limbs, added limb by limb as MPI_SUM on int64 does.
  std::array<std::int64_t, 4> total{0, 0, 0, 0};
  for (int r = 0; r < 3; ++r) {
    Fixed part = 0;
    for (std::size_t i = static_cast<std::size_t>(r); i < shuffled.size(); i += 3)
      part += parallel::to_fixed(shuffled[i], e);
    std::array<std::int64_t, 4> limbs{};
    parallel::to_limbs(part, limbs.data());
    for (int k = 0; k < 4; ++k) total[k] += limbs[k];
  }
  EXPECT_TRUE(parallel::from_limbs(total.data()) == reference);
  // Within the rounding of each term (half a quantum, 2^-71 of the bound) of the exact sum; long double is exact
  // enough here to see it.
  long double exact = 0;
  for (double v : t) exact += v;
  EXPECT_NEAR(static_cast<double>(exact), parallel::from_fixed(reference, e), 1e-12 * largest(t));
}

TEST(FixedSum, LimbsCarryNegativeAndLargeValuesExactly) {
  for (const Fixed v : {Fixed{0}, Fixed{-1}, Fixed{1} << 100, -(Fixed{1} << 110) + 12345, (Fixed{1} << 125) - 1}) {
    std::array<std::int64_t, 4> limbs{};
    parallel::to_limbs(v, limbs.data());
    EXPECT_TRUE(parallel::from_limbs(limbs.data()) == v);
  }
  // A sum whose parts' limbs carry: -1 + 1 over two ranks.
  std::array<std::int64_t, 4> a{}, b{};
  parallel::to_limbs(Fixed{-1}, a.data());
  parallel::to_limbs(Fixed{1}, b.data());
  for (int k = 0; k < 4; ++k) a[k] += b[k];
  EXPECT_TRUE(parallel::from_limbs(a.data()) == 0);
}

TEST(FixedSum, ScaleKeepsTheLargestTermToFullPrecisionAndFlagsNonFiniteBounds) {
  const double bound = 3.7e-13;  // a particle's volume [m^3]
  const int e = parallel::fixed_exponent(bound);
  EXPECT_EQ(parallel::from_fixed(parallel::to_fixed(bound, e), e), bound);  // 70 bits > 53: exact
  EXPECT_EQ(parallel::from_fixed(parallel::to_fixed(-bound / 3, e), e), -bound / 3);
  EXPECT_EQ(parallel::fixed_exponent(0.0), 0);
  EXPECT_TRUE(std::isnan(parallel::from_fixed(0, parallel::fixed_exponent(INFINITY))));
  EXPECT_TRUE(std::isnan(parallel::from_fixed(0, parallel::fixed_exponent(NAN))));
}

TEST(FixedSum, ColumnSlabsDoNotDependOnTheParticlesOrder) {
  // 200 random particles with random velocities; their column, and the column of the same particles in reversed
  // slots, agree bit for bit in every slab and in every particle's force (each particle's own arithmetic is the same,
  // the slab sums are exact); sums of doubles taken in another order may differ in their last bits.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::size_t n = 200;
  Particles p;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.id[i] = static_cast<std::int64_t>(i);
    p.radius[i] = 4e-5 + 2e-5 * u(rng);
    p.x[i] = 1e-3 * u(rng);
    p.y[i] = 1e-3 * u(rng);
    p.z[i] = 2e-3 * u(rng);
    p.vx[i] = 1e-3 * (u(rng) - 0.5);
    p.vy[i] = 1e-3 * (u(rng) - 0.5);
    p.vz[i] = 1e-2 * (u(rng) - 0.5);
    p.mass[i] = 2500 * 4.0 / 3.0 * 3.14159265358979 * std::pow(p.radius[i], 3);
  }
  Particles q;
  q.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = n - 1 - i;
    q.id[i] = p.id[j];
    q.radius[i] = p.radius[j];
    q.x[i] = p.x[j];
    q.y[i] = p.y[j];
    q.z[i] = p.z[j];
    q.vx[i] = p.vx[j];
    q.vy[i] = p.vy[j];
    q.vz[i] = p.vz[j];
    q.mass[i] = p.mass[j];
  }
  physics::ColumnConfig config;
  config.slab_height = 3e-4;
  config.viscosity = 1e-3;
  config.fluid_density = 1000;
  FluidColumn a(config), b(config);
  a.update(p, {}, 1e-6, 1e-4, nullptr);
  b.update(q, {}, 1e-6, 1e-4, nullptr);
  ASSERT_EQ(a.slabs(), b.slabs());
  ASSERT_GT(a.slabs(), 5u);
  for (std::size_t k = 0; k < a.slabs(); ++k) {
    EXPECT_EQ(a.solid_fraction()[k], b.solid_fraction()[k]) << k;
    EXPECT_EQ(a.solid_flux()[k], b.solid_flux()[k]) << k;
    EXPECT_EQ(a.pressure_gradient()[k], b.pressure_gradient()[k]) << k;
  }
  EXPECT_EQ(a.resistance(), b.resistance());
  EXPECT_EQ(a.total_force_z(), b.total_force_z());
  EXPECT_EQ(a.tau_min(), b.tau_min());
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(a.force_z()[i], b.force_z()[n - 1 - i]) << i;
  // Ghost slots take no part: marking the second half as ghosts leaves the first half's sums alone.
  std::vector<std::uint8_t> ghost(n, 0);
  std::fill(ghost.begin() + n / 2, ghost.end(), 1);
  FluidColumn c(config);
  c.update(p, ghost, 1e-6, 1e-4, nullptr);
  EXPECT_EQ(c.force_z()[n - 1], 0.0);
  EXPECT_LT(c.solid_fraction()[2], a.solid_fraction()[2]);
}

}  // namespace
}  // namespace sedem
