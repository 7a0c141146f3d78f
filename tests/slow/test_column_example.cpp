// Slow: examples/column.toml at the paper's stiffness (E = 100 GPa) reproduces V4's static overlaps.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/units.hpp"
#include "integrate/system.hpp"
#include "physics/contact/effective.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

namespace sedem {
namespace {

TEST(SlowExamples, ColumnReproducesV4Overlaps) {
  const auto path = std::filesystem::path(SEDEM_SOURCE_DIR) / "examples" / "column.toml";
  const Scenario s = load_scenario(path.string()).scenario;
  System sys = build_system(s, build_particles(s));
  while (sys.time() < s.duration) sys.step();
  const auto& p = sys.particles();
  const Material& m = s.species[0].material;
  const double r = p.radius[0];
  const double w_b = (m.density - s.fluid_density) * (4.0 / 3.0) * units::pi * r * r * r * s.g;
  const double e_eff = physics::effective_youngs(m.youngs_modulus, m.poisson_ratio, m.youngs_modulus, m.poisson_ratio);
  const double k_wall = physics::hertz_stiffness(e_eff, r, false),
               k_pair = physics::hertz_stiffness(e_eff, r / 2, false);
  const int n = static_cast<int>(p.size());
  // §14 V4: floor 2.909e-11 m, contact 1-2 3.4166e-11 m, each within 0.5 %; floor force 10 w_b within 1e-6.
  EXPECT_NEAR(r - p.z[0], std::pow(n * w_b / k_wall, 2.0 / 3.0), 5e-3 * 2.909e-11);
  EXPECT_NEAR(r - p.z[0], 2.909e-11, 5e-3 * 2.909e-11);
  EXPECT_NEAR(2 * r - (p.z[1] - p.z[0]), 3.4166e-11, 5e-3 * 3.4166e-11);
  for (int k = 2; k < n; ++k) {
    const double ref = std::pow((n - k) * w_b / k_pair, 2.0 / 3.0);
    EXPECT_NEAR(2 * r - (p.z[k] - p.z[k - 1]), ref, 5e-3 * ref) << "contact " << k << "-" << k + 1;
  }
  EXPECT_NEAR(sys.contact_summary().floor_force, n * w_b, 1e-6 * n * w_b);
}

}  // namespace
}  // namespace sedem
