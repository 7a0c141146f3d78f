// The fault checks of the run loop: motion and time step after each step, the state at outputs and checkpoints.
#include "app/fault_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include <fmt/format.h>

#include "core/error.hpp"

namespace sedem::app {
namespace {

constexpr const char* kBlowUpCause =
    "the time step is too large for the contact stiffness, or the input is inconsistent";

[[noreturn]] void fail(const System& sys, const std::string& what, const std::string& cause) {
  throw RuntimeError(fmt::format("numerical fault at step {}, t = {:.6g} s: {}; likely cause: {}", sys.steps(),
                                 sys.time(), what, cause));
}

// The first particle (not a ghost) with a non-finite position, velocity or force; -1 when none.
std::int64_t first_non_finite(const System& sys) {
  const Particles& p = sys.particles();
  const State& st = sys.live_state();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (st.is_ghost(i)) continue;
    const double v[9] = {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.fx[i], p.fy[i], p.fz[i]};
    for (double x : v)
      if (!std::isfinite(x)) return p.id[i];
  }
  return -1;
}

// The particle (not a ghost) with the largest |v| or |a| component, and that value; {-1, 0} when there is none.
std::pair<std::int64_t, double> fastest(const System& sys) {
  const Particles& p = sys.particles();
  const State& st = sys.live_state();
  std::pair<std::int64_t, double> worst{-1, 0.0};
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (st.is_ghost(i)) continue;
    const double m[6] = {std::abs(p.vx[i]),
                         std::abs(p.vy[i]),
                         std::abs(p.vz[i]),
                         std::abs(p.fx[i] * p.inv_mass[i]),
                         std::abs(p.fy[i] * p.inv_mass[i]),
                         std::abs(p.fz[i] * p.inv_mass[i])};
    for (double x : m)
      if (x > worst.second) worst = {p.id[i], x};
  }
  return worst;
}

}  // namespace

void check_step(const System& sys) {
  // The step's maxima of |v|^2 and |a|^2 are infinite when a value is NaN or infinite, or its square overflows.
  if (!std::isfinite(sys.step_vmax()) || !std::isfinite(sys.step_amax())) {
    if (const std::int64_t id = first_non_finite(sys); id >= 0)
      fail(sys, fmt::format("particle id {} has a non-finite position, velocity or force", id), kBlowUpCause);
    const auto [id, value] = fastest(sys);
    if (id < 0 || !(value > 1e100))
      throw RemoteFault(
          fmt::format("numerical fault at step {}, t = {:.6g} s: a particle of another rank has a "
                      "non-finite or runaway velocity or acceleration; likely cause: {}",
                      sys.steps(), sys.time(), kBlowUpCause));
    fail(sys, fmt::format("particle id {} has a runaway velocity or acceleration ({:.3g} in SI units)", id, value),
         kBlowUpCause);
  }
  if (!std::isfinite(sys.dt()) || sys.dt() <= 0)
    throw RuntimeError(fmt::format("numerical fault at step {}, t = {:g} s: the time step became {:g} s", sys.steps(),
                                   sys.time(), sys.dt()));
}

void check_finite(const System& sys) {
  if (const std::int64_t id = first_non_finite(sys); id >= 0)
    fail(sys, fmt::format("particle id {} has a non-finite position, velocity or force", id), kBlowUpCause);
}

FaultMonitor::FaultMonitor(const Scenario& s, const System& sys)
    : max_overlap_(s.max_overlap), has_input_(s.fluid_velocity_z != 0 || s.piston_mode != "none") {
  const Particles& p = sys.particles();
  double r_max = 0, f_ad = 0;
  for (const auto& sp : s.species) f_ad = std::max(f_ad, sp.material.adhesion);
  const EnergyBudget e = sys.energy();
  for (std::size_t i = 0; i < p.size(); ++i) r_max = std::max(r_max, p.radius[i]);
  // Energy scale: the potential energy of gravity above the floor plus the kinetic energy and a generous bound
  // on the adhesive binding energy (6 contacts per particle, overlaps of 1 % r).
  double potential = 0;
  for (std::size_t i = 0; i < p.size(); ++i) potential += std::abs(p.fz[i]) * std::max(p.z[i], 0.0);
  energy_bound_ = 10 * (std::abs(e.gravitational) + potential + e.kinetic +
                        6.0 * static_cast<double>(p.size()) * f_ad * 2 * r_max * 0.01 * r_max) +
                  1e-30;
}

void FaultMonitor::check(const System& sys, const ContactSummary& c) {
  const Particles& p = sys.particles();
  check_finite(sys);
  if (!warned_overlap_ && c.max_overlap_ratio > kOverlapBound && c.max_overlap_ratio <= max_overlap_) {
    warned_overlap_ = true;
    fmt::print(stderr,
               "sedem: warning: at t = {:.6g} s (step {}) the largest overlap reached {:.3g} of the radius, above the "
               "{:g} % the model assumes (the softening bound, `sedem check`): E is soft for these loads and the "
               "results may depend on it (this warning is given once)\n",
               sys.time(), sys.steps(), c.max_overlap_ratio, 100 * kOverlapBound);
  }
  if (c.max_overlap_ratio > max_overlap_) {
    std::int64_t a = -1, b = -1;
    double worst = 0;
    sys.for_each_contact([&](const ContactRecord& r) {
      const double ratio = r.overlap / (r.j >= 0 ? std::min(p.radius[r.i], p.radius[r.j]) : p.radius[r.i]);
      if (ratio > worst) {
        worst = ratio;
        a = p.id[r.i];
        b = r.j >= 0 ? p.id[r.j] : -1;
      }
    });
    fail(sys,
         fmt::format("overlap {:.3g} of the radius between particle id {} and {} (limit [output] max_overlap = {:g})",
                     worst, a, b >= 0 ? fmt::format("particle id {}", b) : std::string("a wall"), max_overlap_),
         "E too soft for the loads (adhesion, piston): raise youngs_modulus within PHYSICS §9's bound, or the time "
         "step is too large");
  }
  if (!has_input_) {
    const double ke = sys.kinetic_energy();
    if (ke > energy_bound_)
      fail(sys,
           fmt::format("kinetic energy {:.3g} J exceeds 10x what gravity and adhesion can supply ({:.3g} J)", ke,
                       energy_bound_ / 10),
           "numerical instability: the time step is too large (lower collision_fraction or stiffness_fraction)");
  }
}

}  // namespace sedem::app
