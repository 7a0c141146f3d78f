// The fault checks of the run loop: the time step after each step, and the state at each output interval.
#include "app/fault_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <fmt/format.h>

#include "core/error.hpp"

namespace sedem::app {

void check_time_step(const System& sys) {
  if (!std::isfinite(sys.dt()) || sys.dt() <= 0)
    throw RuntimeError(fmt::format("numerical fault at step {}, t = {:g} s: the time step became {:g} s", sys.steps(),
                                   sys.time(), sys.dt()));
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

void FaultMonitor::check(const System& sys, const ContactSummary& c) const {
  const Particles& p = sys.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v[9] = {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.fx[i], p.fy[i], p.fz[i]};
    for (double x : v)
      if (!std::isfinite(x))
        fail(sys, fmt::format("particle id {} has a non-finite position, velocity or force", p.id[i]),
             "the time step is too large for the contact stiffness, or the input is inconsistent");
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

void FaultMonitor::fail(const System& sys, const std::string& what, const std::string& cause) {
  throw RuntimeError(
      fmt::format("numerical fault at step {}, t = {:.6g} s: {}; likely cause: {}. The last good "
                  "checkpoint is kept: fix the scenario and start again, or resume it",
                  sys.steps(), sys.time(), what, cause));
}

}  // namespace sedem::app
