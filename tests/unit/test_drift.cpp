// The kick and drift of a step (integrate/drift.hpp): its vectorized blocks give the bits of its loop with a branch
// per particle (the one ghosts and the exact drag take), on walls and periodic sides, a NaN shift counted as none.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "core/random.hpp"
#include "integrate/drift.hpp"

namespace sedem {
namespace {

Particles random_particles(std::size_t n, double width, std::uint64_t seed) {
  Particles p;
  p.resize(n);
  Rng rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] = width * rng.uniform();
    p.y[i] = width * rng.uniform();
    p.z[i] = 1e-3 * rng.uniform();
    p.x_built[i] = p.x[i] + 1e-6 * rng.normal();
    p.y_built[i] = p.y[i] + 1e-6 * rng.normal();
    p.z_built[i] = p.z[i] + 1e-6 * rng.normal();
    p.vx[i] = 0.3 * rng.normal();  // fast enough that some cross a periodic side within the step
    p.vy[i] = 0.3 * rng.normal();
    p.vz[i] = 0.3 * rng.normal();
    p.fx[i] = 1e-8 * rng.normal();
    p.fy[i] = 1e-8 * rng.normal();
    p.fz[i] = 1e-8 * rng.normal();
    p.radius[i] = 5e-5;
    p.mass[i] = 1.3e-9 * (1 + rng.uniform());
    p.inv_mass[i] = 1.0 / p.mass[i];
  }
  return p;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(Drift, BlocksGiveTheBitsOfTheLoopWithABranchPerParticle) {
  const double width = 1e-3, dt = 2e-5;
  for (const bool periodic : {false, true}) {
    const Box box{width, periodic};
    Particles fast = random_particles(1000, width, periodic ? 5 : 6);
    fast.vx[17] = std::numeric_limits<double>::quiet_NaN();  // a NaN shift: as if the particle had not moved
    Particles general = fast;
    const std::vector<std::uint8_t> none(fast.size(), 0);  // ghosts given, none a ghost: the per-particle loop
    const double shift_fast = kick_and_drift(fast, box, nullptr, dt, false, 1e-3, 0.0);
    const double shift_general = kick_and_drift(general, box, none.data(), dt, false, 1e-3, 0.0);
    EXPECT_EQ(std::memcmp(&shift_fast, &shift_general, sizeof(double)), 0) << shift_fast << " " << shift_general;
    EXPECT_TRUE(std::isfinite(shift_fast) && shift_fast > 0);
    for (auto field : {&Particles::x, &Particles::y, &Particles::z, &Particles::vx, &Particles::vy, &Particles::vz})
      EXPECT_TRUE(same_bits(fast.*field, general.*field)) << (periodic ? "periodic" : "walls");
    if (periodic) {  // every particle back in [0, W)
      for (std::size_t i = 0; i < fast.size(); ++i)
        if (i != 17) ASSERT_TRUE(fast.x[i] >= 0 && fast.x[i] < width && fast.y[i] >= 0 && fast.y[i] < width) << i;
    }
    // The kick and drift themselves, for one particle.
    const Particles start = random_particles(1000, width, periodic ? 5 : 6);
    const double a = 0.5 * dt * start.inv_mass[3];
    EXPECT_EQ(fast.vz[3], start.vz[3] + a * start.fz[3]);
    EXPECT_EQ(fast.z[3], start.z[3] + dt * (start.vz[3] + a * start.fz[3]));
  }
}

TEST(Drift, AGhostStaysWhereItIs) {
  const Box box{1e-3, false};
  Particles p = random_particles(10, 1e-3, 9);
  const Particles before = p;
  std::vector<std::uint8_t> ghost(10, 0);
  ghost[4] = 1;
  kick_and_drift(p, box, ghost.data(), 1e-6, false, 1e-3, 0.0);
  EXPECT_EQ(p.x[4], before.x[4]);
  EXPECT_EQ(p.vx[4], before.vx[4]);
  EXPECT_NE(p.x[5], before.x[5]);
}

}  // namespace
}  // namespace sedem
