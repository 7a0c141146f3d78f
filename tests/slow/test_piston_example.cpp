// Slow: V23 (PHYSICS.md §14) qualitatively on examples/piston-fast.toml: before contact the piston falls at the free
// speed P_press/(mu0 R_m); it meets the layer; then P_part rises, v_p -> 0 and the cake's concentration rises.
// The contact time (the paper: 3.5 +- 0.3 s = 2.9 t0) and the density ratio (the deposit's mean concentration when
// the piston meets it, against the cake's at the end; the paper: about 2x) are printed for the reproduction report.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "integrate/system.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

namespace sedem {
namespace {

TEST(SlowExamples, PistonFastFollowsV23) {
  const auto path = std::filesystem::path(SEDEM_SOURCE_DIR) / "examples" / "piston-fast.toml";
  const Scenario s = load_scenario(path.string()).scenario;
  System sys = build_system(s, build_particles(s));
  const double area = sys.piston_area();
  const double v_free = -(s.piston_pressure - s.outlet_pressure) / (s.viscosity * s.filter_resistance);
  double solids = 0;
  for (double r : sys.particles().radius) solids += 4.0 / 3.0 * 3.141592653589793 * r * r * r;
  double t_contact = -1, v_before = 0, cake_c_first = 0, p_part_max = 0;
  while (sys.time() < s.duration) {
    sys.step();
    const walls::PistonState& p = sys.piston();
    if (t_contact < 0 && p.contacts == 0) v_before = p.velocity;
    if (t_contact < 0 && p.contacts > 0) {  // the deposit's mean concentration when the piston meets it
      t_contact = sys.time();
      cake_c_first = solids / (area * p.position);
    }
    p_part_max = std::max(p_part_max, p.particle_force / area);
  }
  const walls::PistonState& p = sys.piston();
  const double t0 = 9 * s.viscosity * s.height / (2 * 5e-5 * 5e-5 * 1500 * s.g);
  std::printf(
      "V23 piston-fast: free speed %.4g m/s (expected %.4g), contact at t = %.4g s = %.3g t0 (paper 2.9 t0), "
      "P_part end %.4g Pa of %.4g, v_p end %.3g m/s, cake concentration first %.3f -> end %.3f (x%.2f)\n",
      v_before, v_free, t_contact, t_contact / t0, p.particle_force / area, s.piston_pressure, p.velocity, cake_c_first,
      1 - p.cake_porosity, (1 - p.cake_porosity) / cake_c_first);
  EXPECT_NEAR(v_before / v_free, 1.0, 0.05);  // before contact: the free speed (mu(C) does not enter Darcy's law)
  ASSERT_GT(t_contact, 0) << "the piston never met the layer";
  EXPECT_GT(p_part_max, 0.5 * s.piston_pressure);            // P_part rises towards P_press
  EXPECT_LT(std::abs(p.velocity), 0.05 * std::abs(v_free));  // and the piston slows to a near stop
  EXPECT_GT(1 - p.cake_porosity, cake_c_first);              // the cake is denser than when it formed
  EXPECT_LT(sys.contact_summary().max_overlap_ratio, 0.03);  // measured 2.0 % r (1.3 % r before the piston)
}

}  // namespace
}  // namespace sedem
