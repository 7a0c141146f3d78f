// Analytic checks of rotating spheres (contact.rotation, MODEL.md §16): rolling and sliding on an incline, the
// transition from sliding to rolling, and rolling resistance (constant torque and EPSD), for `sedem validate` and
// tests.
#include <cmath>

#include <fmt/format.h>

#include "core/units.hpp"
#include "integrate/system.hpp"
#include "physics/contact/effective.hpp"
#include "scenario/build_system.hpp"
#include "validation/checks.hpp"

namespace sedem::validation {
namespace {

constexpr double kPi = units::pi;
constexpr double kRadius = 5e-5;

// One sphere resting on the floor at its static overlap under the normal load w_b cos(tilt), no fluid drag (mu = 0:
// every acceleration is the contacts' and gravity's), no adhesion, rotation on; dt fixed at 2e-8 s (the V7 step, about
// 150 steps per period of the stiffest mode, the tangential spring through the spin).
struct FloorSphere {
  Scenario s;
  double g_eff = 0, w_b = 0, delta = 0;
};
FloorSphere floor_sphere(double tilt, double friction, bool rotation) {
  FloorSphere f;
  Scenario& s = f.s;
  s = base_scenario(kRadius);
  s.viscosity = 0;
  s.tilt = tilt;
  s.material.adhesion = 0;
  s.material.friction = friction;
  s.rotation = rotation;
  sync_material(s);
  f.w_b = buoyant_weight(s, kRadius);
  f.g_eff = s.g * (s.material.density - s.fluid_density) / s.material.density;
  f.delta = std::pow(f.w_b * std::cos(tilt) / wall_k_hertz(s, kRadius), 2.0 / 3.0);
  return f;
}
System build(const FloorSphere& f, double vx = 0, double wy = 0) {
  Particles p = make_particles({{{0.5 * f.s.width, 0.5 * f.s.width, kRadius - f.delta}}}, kRadius);
  p.vx[0] = vx;
  if (f.s.rotation) {
    p.set_rotation(true);
    p.wy[0] = wy;
  }
  System sys = build_system(f.s, std::move(p));
  sys.set_fixed_dt(2e-8);
  return sys;
}
void run_until(System& sys, double t) {
  while (sys.time() < t) sys.step();
}

}  // namespace

std::vector<CheckResult> check_incline_rolling(double tilt_deg, double friction, bool rotation) {
  const double tilt = tilt_deg * kPi / 180;
  const FloorSphere f = floor_sphere(tilt, friction, rotation);
  System sys = build(f);
  const bool rolls = rotation && friction >= (2.0 / 7.0) * std::tan(tilt);
  run_until(sys, 1e-3);  // the tangential spring loads up, its oscillation decays
  const double t1 = sys.time(), v1 = sys.particles().vx[0], w1 = rotation ? sys.particles().wy[0] : 0.0;
  run_until(sys, 3e-3);
  const Particles& p = sys.particles();
  const double dt = sys.time() - t1;
  const double a = (p.vx[0] - v1) / dt;
  const double sin = std::sin(tilt), cos = std::cos(tilt);
  const std::string label = fmt::format("{} deg, k_fr = {:g}{}", tilt_deg, friction, rotation ? "" : ", no rotation");
  std::vector<CheckResult> out;
  if (rolls) {
    out.push_back({"V24 rolling on an incline, " + label, "a [m/s^2]", (5.0 / 7.0) * f.g_eff * sin, a, 5e-3});
    out.push_back(
        {"V24 rolling without slipping, " + label, "v / (omega r) [1]", 1.0, p.vx[0] / (p.wy[0] * kRadius), 5e-3});
    return out;
  }
  out.push_back({"V24 sliding on an incline, " + label, "a [m/s^2]", f.g_eff * (sin - friction * cos), a, 5e-3});
  if (rotation)
    out.push_back({"V24 spin-up while sliding, " + label, "d omega/dt [rad/s^2]",
                   2.5 * friction * f.g_eff * cos / kRadius, (p.wy[0] - w1) / dt, 5e-3});
  return out;
}

CheckResult check_sliding_to_rolling(double friction) {
  const FloorSphere f = floor_sphere(0.0, friction, true);
  const double v0 = 1e-2;  // [m/s]
  System sys = build(f, v0, 0.0);
  // Sliding ends at t = 2 v0 / (7 k_fr g'); run well past it.
  run_until(sys, 3 * 2 * v0 / (7 * friction * f.g_eff) + 1e-3);
  return {fmt::format("V25 sliding to rolling, k_fr = {:g}", friction), "v / v0 [1]", 5.0 / 7.0,
          sys.particles().vx[0] / v0, 5e-3};
}

CheckResult check_rolling_deceleration(double rolling_friction) {
  FloorSphere f = floor_sphere(0.0, 0.5, true);
  f.s.rolling_model = "cdt";
  f.s.material.rolling_friction = rolling_friction;
  sync_material(f.s);
  const double v0 = 1e-2;
  System sys = build(f, v0, v0 / (kRadius - f.delta));  // rolling from the start
  run_until(sys, 1e-3);
  const double t1 = sys.time(), v1 = sys.particles().vx[0];
  run_until(sys, 5e-3);
  const double a = (sys.particles().vx[0] - v1) / (sys.time() - t1);
  return {fmt::format("V26 constant-torque rolling resistance, mu_r = {:g}", rolling_friction), "deceleration [m/s^2]",
          (5.0 / 7.0) * rolling_friction * f.g_eff, -a, 5e-3};
}

std::vector<CheckResult> check_rolling_static(double rolling_friction) {
  const double tilt = std::atan(0.5 * rolling_friction);
  FloorSphere f = floor_sphere(tilt, 0.5, true);
  f.s.rolling_model = "epsd";
  f.s.material.rolling_friction = rolling_friction;
  sync_material(f.s);
  System sys = build(f);
  run_until(sys, 2e-3);  // the springs load up and the dashpots bring it to rest
  const double x1 = sys.particles().x[0];
  run_until(sys, 4e-3);
  const Particles& p = sys.particles();
  // The rolling spring's torque M = k_r |psi|, k_r = 2.25 k_n mu_r^2 R*^2 with R* = r and k_n = (3/2) k_H delta^1/2.
  const double delta = kRadius - p.z[0];
  const double k_n = 1.5 * wall_k_hertz(f.s, kRadius) * std::sqrt(delta);
  const double k_r = 2.25 * k_n * rolling_friction * rolling_friction * kRadius * kRadius;
  const auto h = sys.wall_history(kBottom);
  const double torque =
      k_r * std::sqrt(h.roll_x[0] * h.roll_x[0] + h.roll_y[0] * h.roll_y[0] + h.roll_z[0] * h.roll_z[0]);
  const double load = f.w_b * std::sin(tilt) * (kRadius - delta);  // gravity's torque about the contact point
  const std::string label = fmt::format("mu_r = {:g}, tan(theta) = mu_r/2", rolling_friction);
  CheckResult held{"V26 EPSD holds a sphere on an incline, " + label, "displacement over 2 ms [m]", 0.0, p.x[0] - x1,
                   1e-9};
  held.absolute = true;
  return {held,
          {"V26 EPSD static rolling torque, " + label, "M_r [N m]", load, torque, 1e-2},
          {"V26 EPSD torque below the cap, " + label, "M_r / (mu_r r N) [1]", 0.5,
           torque / (rolling_friction * kRadius * f.w_b * std::cos(tilt)), 1e-2}};
}

CheckResult check_twisting_deceleration(double twisting_friction) {
  FloorSphere f = floor_sphere(0.0, 0.5, true);
  f.s.material.twisting_friction = twisting_friction;
  sync_material(f.s);
  System sys = build(f);
  sys.mutable_particles().wz[0] = 100;  // [rad/s]: the spring reaches its cap within microseconds
  run_until(sys, 1e-4);
  const double t1 = sys.time(), w1 = sys.particles().wz[0];
  run_until(sys, 5e-4);
  const double rate = (sys.particles().wz[0] - w1) / (sys.time() - t1);
  return {fmt::format("V27 twisting resistance, mu_tw = {:g}", twisting_friction), "-d omega_z/dt [rad/s^2]",
          2.5 * twisting_friction * f.g_eff / kRadius, -rate, 5e-3};
}

CheckResult check_spin_drag(bool exact_drag) {
  Scenario s = base_scenario(kRadius);
  s.g = 0;
  s.rotation = true;
  s.exact_drag = exact_drag;
  Particles p = make_particles({{{0.5 * s.width, 0.5 * s.width, 0.5 * s.height}}}, kRadius);
  p.set_rotation(true);
  p.wx[0] = 300;  // [rad/s]
  p.wz[0] = -200;
  const double mass = s.material.density * volume(kRadius);
  const double tau = physics::sphere_inertia(mass, kRadius) / (8 * kPi * s.viscosity * kRadius * kRadius * kRadius);
  System sys = build_system(s, std::move(p));
  sys.set_fixed_dt(tau / 200);
  for (int k = 0; k < 400; ++k) sys.step();
  // The drag torque at the half-step spin serves both kicks of a step (as the translational drag), an explicit Euler
  // step in the drag: relative error dt/tau_r = 5e-3 at 2 tau_r (measured 4.998e-3), tolerance 1.5 dt/tau_r. The
  // exact split decay is exact (1e-4; measured 3e-14).
  return {fmt::format("V28 spin decay in the fluid{}", exact_drag ? " (exact drag)" : ""), "omega_x(2 tau_r) [rad/s]",
          300 * std::exp(-2.0), sys.particles().wx[0], exact_drag ? 1e-4 : 1.5 / 200};
}

}  // namespace sedem::validation
