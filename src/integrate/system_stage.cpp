// A stage of a protocol on a running System (System::reconfigure): the changeable parameters from a new
// configuration, the state carried on; a new run from another's state (continue_from); particles a feed adds
// (add_particles); and the top of the packing, where a piston that a stage starts is placed.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/units.hpp"
#include "integrate/system.hpp"
#include "physics/body/drag.hpp"

namespace sedem {

void System::reconfigure(const SystemConfig& c) {
  in_id_order();
  config_ = c;
  const Particles& p = st_.particles;
  const double time = st_.time;
  const bool had_piston = model_.planes.has(kPiston);
  const bool piston = c.piston.mode != walls::PistonMode::kNone;

  // Materials and planes. The tables' masses and stiffnesses do not change (density, E, nu and B are fixed).
  model_.tables = physics::MaterialTables(c.material, p);
  const walls::Planes before = model_.planes;
  model_.planes = walls::Planes(c.box, piston, c.material.wall_friction);
  for (int w = 0; w < kWallCount; ++w) {
    const Wall wall = static_cast<Wall>(w);
    const bool spring = model_.planes.friction[w] > 0;
    if (!model_.planes.has(wall) || !before.has(wall) || (before.friction[w] > 0) != spring)
      st_.walls[w].assign(model_.planes.has(wall), spring, st_.rotation);
  }
  if (domain_) {
    std::array<physics::ContactHistory, kWallCount> layout;
    for (int w = 0; w < kWallCount; ++w)
      if (model_.planes.has(static_cast<Wall>(w))) layout[w].assign(1, model_.planes.friction[w] > 0, st_.rotation);
    domain_->set_wall_layout(layout);
  }

  // The piston: its new law (its ramp as configured); the state kept while it stays.
  model_.piston = walls::Piston(c.piston, c.box, model_.piston.sauter_radius(), model_.tables.min_restitution());
  if (!piston || !had_piston) {
    st_.piston = model_.piston.initial_state();
    st_.piston.column_resistance = column_.resistance();  // the column of the last force evaluation (0: paper model)
    st_.piston.column_pressure = column_.pressure_offset();
  }

  // The fluid: the same solids; C below the piston, or the domain's (or the fixed one) without it.
  const double domain_concentration = c.fixed_concentration
                                          ? *c.fixed_concentration
                                          : model_.fluid.solid_volume() / (c.box.width * c.box.width * c.height);
  model_.fluid = model_.fluid.with_config(c.fluid, domain_concentration);
  if (piston) {
    if (!had_piston) {
      update_cake();
      if (!(st_.piston.resistance > 0))
        throw RuntimeError(
            fmt::format("stage at t = {:g} s: a piston with R_m = {:g} and no cake has no resistance "
                        "(its speed is unbounded); expected [piston] filter_resistance > 0 (1/m)",
                        time, c.piston.filter_resistance));
    }
    model_.fluid.follow_piston(st_.piston.position, st_.piston.velocity, model_.piston.area());
  }
  model_.gx = c.g * std::sin(c.tilt);
  model_.gz = -c.g * std::cos(c.tilt);
  refresh_planes();  // every plane's near particles: a new plane, a new box, the piston where it now starts
}

void System::continue_from(const State& s) {
  in_id_order();
  const std::size_t n = st_.particles.size();
  physics::ContactHistory layout;  // this System's pair-history layout (with or without rotation)
  layout.assign(1, true, st_.rotation);
  if (s.particles.size() != n || s.pairs.offsets.size() != n + 1 || s.rotation != st_.rotation ||
      !s.history.fits(layout, s.pairs.neighbors.size() / 2))  // a full list: every pair in two rows
    throw RuntimeError(fmt::format("continue_from: a state of {} particles{} for a System of {}", s.particles.size(),
                                   s.rotation != st_.rotation ? " (rotation differs)" : "", n));
  take_arrays(s);
  for (int w = 0; w < kWallCount; ++w)
    if (s.walls[w].fits(st_.walls[w], n)) st_.walls[w].take_entries(s.walls[w]);
  refresh();  // the list and every plane's near particles
  if (dt_control_.adaptive()) {
    st_.dt = 0;
    choose_dt();
  }
}

void System::add_particles(const Particles& more) {
  in_id_order();
  if (domain_) throw RuntimeError("a feed adds particles during the run: not available in distributed (MPI) runs");
  if (more.size() == 0) return;
  Particles& p = st_.particles;
  const std::size_t n0 = p.size(), n = n0 + more.size();
  Particles::for_each_field([&](const char*, auto field, unsigned roles) {
    (p.*field).resize(Particles::present(roles, st_.rotation) ? n : 0);  // spins zero, present when rotating
  });
  const auto& species = config_.material.species;
  for (std::size_t k = 0; k < more.size(); ++k) {
    const std::size_t i = n0 + k;
    p.x[i] = p.x_built[i] = more.x[k];
    p.y[i] = p.y_built[i] = more.y[k];
    p.z[i] = p.z_built[i] = more.z[k];
    p.vx[i] = more.vx[k];
    p.vy[i] = more.vy[k];
    p.vz[i] = more.vz[k];
    p.radius[i] = more.radius[k];
    p.species[i] = more.species[k];
    p.id[i] = static_cast<std::int64_t>(i);
    const double r = p.radius[i];
    p.mass[i] = species[static_cast<std::size_t>(p.species[i])].density * (4.0 / 3.0) * units::pi * r * r * r;
    p.inv_mass[i] = 1.0 / p.mass[i];
  }
  // The old list gets empty rows for the newcomers, so that the build carries every pair's history.
  st_.pairs.offsets.resize(n + 1, st_.pairs.offsets.back());

  // What the constructor derives from the particles, over all of them in the same order.
  model_.tables = physics::MaterialTables(config_.material, p);
  double solid_volume = 0, r2 = 0, r3 = 0, m_min = std::numeric_limits<double>::infinity(),
         tau_factor_min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    solid_volume += p.mass[i] / model_.tables.density(p.species[i]);
    r2 += p.radius[i] * p.radius[i];
    r3 += p.radius[i] * p.radius[i] * p.radius[i];
  }
  for (std::size_t i = 0; i < n; ++i) {
    m_min = std::min(m_min, p.mass[i]);
    tau_factor_min = std::min(tau_factor_min, p.mass[i] / physics::stokes_coefficient(1.0, p.radius[i]));
    model_.max_radius = std::max(model_.max_radius, p.radius[i]);
  }
  model_.piston = walls::Piston(config_.piston, config_.box, r2 > 0 ? r3 / r2 : 0.0, model_.tables.min_restitution());
  const bool piston = model_.piston.present();
  const double concentration =
      config_.fixed_concentration
          ? *config_.fixed_concentration
          : solid_volume / (config_.box.width * config_.box.width * (piston ? config_.piston.start : config_.height));
  model_.fluid = physics::Fluid(config_.fluid, concentration, solid_volume, tau_factor_min);
  if (piston) model_.fluid.follow_piston(st_.piston.position, st_.piston.velocity, model_.piston.area());
  dt_control_.set_bounds(0.5 * m_min, model_.tables.k_hertz_max());
  rebuild();  // the list, and the planes' near particles among the newcomers
}

double System::packing_top() const {
  const Particles& p = st_.particles;
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!st_.is_ghost(i)) top = std::max(top, p.z[i] + p.radius[i]);
  if (domain_) domain_->max(&top, 1);
  return top;
}

}  // namespace sedem
