// The adaptive time step (PHYSICS.md §9): the collision, stiffness and drag criteria, a skin guard, and the
// controller that takes their minimum and lets dt grow by at most max_growth per step.
#pragma once
#include "integrate/state.hpp"
#include "walls/piston.hpp"

namespace sedem {

struct DtConfig {
  bool adaptive = true;
  double fixed = 0;                  // dt of the fixed mode [s]
  double collision_fraction = 0.02;  // k_c
  double stiffness_fraction = 0.2;   // c_s
  double drag_fraction = 0.05;
  double max_growth = 0.02;
};

// Time-step criteria at a state [s]; infinite where a criterion does not apply.
struct DtCriteria {
  double collision, stiffness, drag, motion;
};

class DtController {
 public:
  DtController() = default;
  // m_eff_min: the smallest m* (half the lightest mass); k_hertz_max: the stiffest k_H.
  DtController(const DtConfig& config, double m_eff_min, double k_hertz_max)
      : config_(config), m_eff_min_(m_eff_min), k_hertz_max_(k_hertz_max) {}

  bool adaptive() const { return config_.adaptive; }
  double fixed_dt() const { return config_.fixed; }
  void set_fixed(double dt) {
    config_.adaptive = false;
    config_.fixed = dt;
  }
  // The criteria from the last step's bounds (state.step_*), the fluid's tau_min, the skin and a massive piston.
  DtCriteria criteria(const State& state, double tau_min, double skin, const walls::Piston& piston) const;
  // The next dt: the smallest criterion, at most (1 + max_growth) times the previous dt (when it is > 0).
  double next(const DtCriteria& c, double previous) const;

 private:
  DtConfig config_;
  double m_eff_min_ = 0, k_hertz_max_ = 0;
};

}  // namespace sedem
