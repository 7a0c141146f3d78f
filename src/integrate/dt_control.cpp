// The §9 time-step criteria (or the seed paper's rule) and the controller's growth limit.
#include "integrate/dt_control.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "physics/contact/effective.hpp"

namespace sedem {

DtCriteria DtController::criteria(const State& s, double tau_min, double skin, const walls::Piston& piston) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  DtCriteria c{kInf, kInf, kInf, kInf, kInf};
  if (std::isfinite(tau_min)) c.drag = config_.drag_fraction * tau_min;
  // Guard (not a physics criterion): no particle moves more than a tenth of the skin in one step.
  const double reach = 0.1 * skin;
  const double vmax = s.step_vmax, amax = s.step_amax;
  if (vmax > 0 || amax > 0) {
    const double by_speed = vmax > 0 ? reach / vmax : kInf;
    const double by_accel = amax > 0 ? std::sqrt(2 * reach / amax) : kInf;
    c.motion = std::min(by_speed, by_accel);
  }
  if (piston.mode() == walls::PistonMode::kMassive && s.piston.stiffness > 0)  // the massive piston is explicit
    c.stiffness = config_.stiffness_fraction * std::sqrt(piston.mass() / s.piston.stiffness);
  if (config_.paper) {  // the paper's rule alone: no contact stiffness, no approach speed beyond v_max (§9)
    c.paper =
        physics::paper_time_step(config_.paper_factor, paper_.radius, paper_.density_difference, paper_.modulus, vmax);
    return c;
  }
  // Stiffness: c_s sqrt(m_i / sum_c (k_n + k_t)), the smallest over particles (the bound of §9 per particle).
  if (std::isfinite(s.step_ratio_min))
    c.stiffness = std::min(c.stiffness, config_.stiffness_fraction * std::sqrt(s.step_ratio_min));
  // Collision: k_c t_c, t_c = 2.9432 delta_max / v_c, with the conservative v_c = 2 max|v - v_l| raised by
  // what the largest acceleration adds within the step (a particle at rest next to a contact still hits it).
  // v_c grows with dt, so dt is found by a short fixed-point iteration from above.
  if (k_hertz_max_ > 0 && (vmax > 0 || amax > 0)) {
    double dt = std::min({c.stiffness, c.drag, c.motion});
    if (!std::isfinite(dt)) dt = 1.0;
    for (int iteration = 0; iteration < 4; ++iteration) {
      const double v_c = 2 * (vmax + amax * dt);
      const double delta_max = physics::hertz_max_overlap(m_eff_min_, k_hertz_max_, v_c);
      c.collision = config_.collision_fraction * physics::kContactTimeFactor * delta_max / v_c;
      dt = std::min(dt, c.collision);
    }
  }
  return c;
}

double DtController::next(const DtCriteria& c, double previous) const {
  double dt = std::min({c.collision, c.stiffness, c.drag, c.motion, c.paper});
  if (!std::isfinite(dt)) dt = 1e-6;  // nothing moves and nothing acts: any step is exact
  if (previous > 0) dt = std::min(dt, (1 + config_.max_growth) * previous);
  return dt;
}

}  // namespace sedem
