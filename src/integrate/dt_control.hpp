// The adaptive time step (PHYSICS.md §9): the collision, stiffness and drag criteria, a skin guard (or the seed
// paper's rule in their place), and the controller that takes their minimum and lets dt grow by at most max_growth.
#pragma once
#include "integrate/state.hpp"
#include "walls/piston.hpp"

namespace sedem {

struct DtConfig {
  bool adaptive = true;
  bool paper = false;                // the seed paper's rule instead of the collision and stiffness criteria
  double paper_factor = 0.1;         // k_t of the paper's rule [1]
  double fixed = 0;                  // dt of the fixed mode [s]
  double collision_fraction = 0.02;  // k_c
  double stiffness_fraction = 0.2;   // c_s
  double drag_fraction = 0.05;
  double max_growth = 0.02;
};

// Time-step criteria at a state [s]; infinite where a criterion does not apply. The paper mode has `paper` (the
// paper's rule at the largest speed) instead of `collision` and `stiffness`.
struct DtCriteria {
  double collision, stiffness, drag, motion, paper;
};

// The particle whose paper step dt = k_t r (25 pi^2 drho^2/(9 K^2 v))^(1/5) is the smallest: its radius [m],
// rho_p - rho_f [kg/m^3] and the paper's K = (2/3) E/(1 - nu^2) [Pa].
struct PaperStepParticle {
  double radius = 0, density_difference = 0, modulus = 0;
};

class DtController {
 public:
  DtController() = default;
  // m_eff_min: the smallest m* (half the lightest mass); k_hertz_max: the stiffest k_H.
  DtController(const DtConfig& config, double m_eff_min, double k_hertz_max, PaperStepParticle paper = {})
      : config_(config), m_eff_min_(m_eff_min), k_hertz_max_(k_hertz_max), paper_(paper) {}

  bool adaptive() const { return config_.adaptive; }
  // New particles joined: the lightest m* and the stiffest k_H again.
  void set_bounds(double m_eff_min, double k_hertz_max) {
    m_eff_min_ = m_eff_min;
    k_hertz_max_ = k_hertz_max;
  }
  double fixed_dt() const { return config_.fixed; }
  void set_fixed(double dt) {
    config_.adaptive = false;
    config_.fixed = dt;
  }
  // The criteria from the last step's bounds (state.step_*), the fluid's tau_min, the skin and a massive piston. In
  // the paper mode: the paper's rule at v_max = max|v - v_l| with the drag and skin bounds, which see no contact.
  DtCriteria criteria(const State& state, double tau_min, double skin, const walls::Piston& piston) const;
  // The next dt: the smallest criterion, at most (1 + max_growth) times the previous dt (when it is > 0).
  double next(const DtCriteria& c, double previous) const;

 private:
  DtConfig config_;
  double m_eff_min_ = 0, k_hertz_max_ = 0;
  PaperStepParticle paper_;
};

}  // namespace sedem
