// The System's setup from its configuration and the velocity-Verlet step: half-kick -> drift -> piston ->
// contact detection -> forces -> half-kick -> next dt (PHYSICS.md §2), with the list build's history carry-over.
#include "integrate/system.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string_view>
#include <type_traits>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/units.hpp"
#include "integrate/drift.hpp"
#include "integrate/plane_contacts.hpp"
#include "parallel/for_each.hpp"
#include "physics/body/drag.hpp"

namespace sedem {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

System::System(const SystemConfig& c, Particles particles) : config_(c) {
  Particles& p = st_.particles;
  p = std::move(particles);
  const std::size_t n = p.size();
  model_.box = c.box;
  model_.rotation = st_.rotation = c.rotation;
  p.set_rotation(c.rotation);  // omega and the torques exist only in rotating runs (given omega is kept)
  const auto& species = c.material.species;

  // Masses from the species densities, then the pair and plane tables (§3).
  for (std::size_t i = 0; i < n; ++i) {
    const double r = p.radius[i];
    p.mass[i] = species[static_cast<std::size_t>(p.species[i])].density * (4.0 / 3.0) * units::pi * r * r * r;
    p.inv_mass[i] = 1.0 / p.mass[i];
  }
  model_.tables = physics::MaterialTables(c.material, p);
  const int ns = model_.tables.species_count();
  const bool piston = c.piston.mode != walls::PistonMode::kNone;
  model_.planes = walls::Planes(c.box, piston, c.material.wall_friction);
  for (int w = 0; w < kWallCount; ++w)
    st_.walls[w].assign(model_.planes.has(static_cast<Wall>(w)), model_.planes.friction[w] > 0, c.rotation);

  // Fluid (§7): domain-average concentration (below the piston, if any) unless fixed, Krieger–Dougherty viscosity.
  double solid_volume = 0, r2 = 0, r3 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    solid_volume += p.mass[i] / model_.tables.density(p.species[i]);
    r2 += p.radius[i] * p.radius[i];
    r3 += p.radius[i] * p.radius[i] * p.radius[i];
  }
  const double sauter_radius = r2 > 0 ? r3 / r2 : 0.0;  // r_s of Kozeny–Carman: r, or r32 for several sizes
  model_.piston = walls::Piston(c.piston, c.box, sauter_radius, model_.tables.min_restitution());
  st_.piston = model_.piston.initial_state();
  const double concentration = c.fixed_concentration
                                   ? *c.fixed_concentration
                                   : solid_volume / (c.box.width * c.box.width * (piston ? c.piston.start : c.height));
  double m_min = kInf;
  double tau_factor_min = kInf;  // min m / (6 pi r): tau_min = tau_factor_min / mu(C)
  for (std::size_t i = 0; i < n; ++i) {
    m_min = std::min(m_min, p.mass[i]);
    tau_factor_min = std::min(tau_factor_min, p.mass[i] / physics::stokes_coefficient(1.0, p.radius[i]));
  }
  model_.fluid = physics::Fluid(c.fluid, concentration, solid_volume, tau_factor_min);
  model_.exact_drag = c.exact_drag;
  if (model_.fluid.column_coupling()) {  // the scenario checks say so with the keys' locations; this guards the engine
    if (c.rotation || c.exact_drag || !c.material.buoyancy || !(c.fluid.column.slab_height > 0))
      throw InputError(
          "[fluid] coupling = \"column\": needs rotation off, exact_drag off, buoyancy on and a slab "
          "height > 0");
    column_ = FluidColumn(c.fluid.column);
    st_.fluid_column = true;
  }
  model_.gx = c.g * std::sin(c.tilt);
  model_.gz = -c.g * std::cos(c.tilt);

  // Reference settling speed (largest particle) sets the switch dead band v_h = switch_band * v_t (§4).
  model_.max_radius = 0;
  std::vector<double> species_rmax(ns, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    species_rmax[p.species[i]] = std::max(species_rmax[p.species[i]], p.radius[i]);
    model_.max_radius = std::max(model_.max_radius, p.radius[i]);
  }
  const double viscosity = model_.fluid.viscosity();
  model_.v_settle = 0;
  for (int a = 0; a < ns; ++a) {
    if (species_rmax[a] <= 0 || viscosity <= 0) continue;
    const double density = species[static_cast<std::size_t>(a)].density;
    const double drho = c.material.buoyancy ? density - c.material.fluid_density : density;
    model_.v_settle = std::max(model_.v_settle, physics::stokes_velocity(species_rmax[a], drho, c.g, viscosity));
  }
  if (c.settling_reference > 0) model_.v_settle = c.settling_reference;
  model_.law.switch_velocity = c.switch_band * model_.v_settle;
  model_.law.regularized_friction = c.regularized_friction;
  model_.law.regularization_velocity = c.regularization_velocity;
  model_.law.friction_cap = c.friction_cap;
  model_.law.rolling_model = c.rolling_model;
  model_.law.rolling_damping = c.rolling_damping;
  model_.skin = c.skin;

  // The time-step criteria (§9): smallest m*, stiffest k_H over pair types and planes; for the paper's rule the
  // particle with the smallest r (drho/K)^(2/5), whose paper step is the smallest.
  PaperStepParticle paper;
  for (std::size_t i = 0; c.dt.paper && i < n; ++i) {
    const physics::SpeciesMaterial& sp = species[static_cast<std::size_t>(p.species[i])];
    const PaperStepParticle candidate{p.radius[i], sp.density - c.material.fluid_density,
                                      physics::paper_modulus(sp.youngs_modulus, sp.poisson_ratio)};
    auto step = [](const PaperStepParticle& q) {
      return physics::paper_time_step(1.0, q.radius, q.density_difference, q.modulus, 1.0);
    };
    if (i == 0 || step(candidate) < step(paper)) paper = candidate;
  }
  dt_control_ = DtController(c.dt, 0.5 * m_min, model_.tables.k_hertz_max(), paper);

  if (const char* spatial = std::getenv("SEDEM_SPATIAL_ORDER"))
    spatial_setting_ = std::string_view(spatial) == "0" ? 0 : 1;
  if (const char* storage = std::getenv("SEDEM_PAIR_STORAGE"))
    forces_.set_pair_storage(std::string_view(storage) == "dense"    ? PairStorage::kDense
                             : std::string_view(storage) == "sparse" ? PairStorage::kSparse
                                                                     : PairStorage::kAuto);
  rebuild();
  compute_forces(0.0);
  update_motion_bounds();
  if (piston) {
    update_cake();
    if (!(st_.piston.resistance > 0))
      throw InputError(
          fmt::format("[piston] filter_resistance = {:g}: with no cake yet (cake height {:g} m) the total "
                      "resistance R_tot is 0 and the piston speed is unbounded; expected R_m > 0 (1/m), "
                      "e.g. 4.4e11 for the paper case",
                      c.piston.filter_resistance, st_.piston.cake_height));
  }
  if (dt_control_.adaptive()) {
    st_.dt = 0;
    choose_dt();
  } else {
    st_.dt = c.dt.fixed;
  }
}

void System::rebuild(bool count) {
  const auto t0 = std::chrono::steady_clock::now();
  Particles& p = st_.particles;
  if (domain_) {
    // Migration and ghosts first: the list is over the new local particles, at their build positions; then the
    // history follows by global id.
    p.x_built = p.x;
    p.y_built = p.y;
    p.z_built = p.z;
    domain_->migrate(st_, count);
    distributed_list();
  } else {
    if (spatial_allowed())
      to_spatial_order();  // the slots in the order of the cells the list is built on
    else
      in_id_order();
    p.x_built = p.x;
    p.y_built = p.y;
    p.z_built = p.z;
    builder_.build(p, model_.box, model_.skin, model_.max_radius, st_.pairs);
    // Each surviving pair keeps its history; new pairs start from the initial state.
    std::swap(carried_, st_.history);
    st_.history.assign(st_.pairs.pair_count, true, st_.rotation);
    st_.history.carry(carried_, builder_.carried(), neighbor::PairListBuilder::kNone);
    carried_ = physics::ContactHistory{};  // neither the old history nor the map stays between builds (memory)
    builder_.release_carried();
  }
  refresh_planes();
  if (count) ++st_.neighbor_builds;
  times_.neighbors += seconds_since(t0);
}

void System::compute_forces(double dt, const HalfKick* kick) {
  const auto t0 = std::chrono::steady_clock::now();
  const FluidColumn* column = nullptr;
  if (model_.fluid.column_coupling()) {  // the column at the positions and (half-step) velocities the pass uses
    column_.update(st_.particles, st_.ghost, model_.box.width * model_.box.width, model_.fluid.velocity_z(), domain_);
    column = &column_;
    walls::PistonState& ps = st_.piston;
    ps.column_resistance = column_.resistance();
    ps.column_pressure = column_.pressure_offset();
    if (model_.piston.present()) ps.resistance = model_.piston.filter_resistance() + ps.column_resistance;
  }
  maxima_ = forces_.compute(st_, model_, loads_, domain_, dt, kick, column);
  // Over all processes it is reduced with the motion bounds (one reduction per step).
  if (!domain_) st_.step_ratio_min = maxima_.stiffness > 0 ? 1.0 / maxima_.stiffness : kInf;
  times_.forces += seconds_since(t0);
}

void System::update_cake() {
  // A distributed run computes the cake from all particles, gathered in id order (the serial order of the sums).
  if (domain_) {
    const Particles all = domain_->all_particles(st_.particles, st_.ghost);
    model_.piston.update_cake(st_.piston, all, model_.max_radius, model_.tables.species_count(), st_.steps);
  } else {
    model_.piston.update_cake(st_.piston, st_.particles, model_.max_radius, model_.tables.species_count(), st_.steps);
  }
  // The column coupling's R_tot is the filter's and the column's (from the particles' drag), not Kozeny–Carman's.
  if (model_.fluid.column_coupling())
    st_.piston.resistance = model_.piston.filter_resistance() + st_.piston.column_resistance;
}

walls::PistonLoad System::piston_load() const {
  const Particles& p = st_.particles;
  walls::PistonLoad load;
  std::vector<Domain::Contribution> parts;
  for (std::size_t i = 0; i < p.size(); ++i) {  // in index order: deterministic
    if (st_.is_ghost(i)) continue;
    const double delta = p.radius[i] - (st_.piston.position - p.z[i]);
    if (delta <= 0) continue;
    const walls::PistonLoad one = walls::piston_contact_load(
        model_.tables.wall(p, i, kPiston), delta, st_.walls[kPiston].value(&physics::ContactHistory::unloading, i));
    if (domain_) {
      parts.push_back({p.id[i], {one.force, one.stiffness, 0.0}});
      continue;
    }
    load.force += one.force;
    load.stiffness += one.stiffness;
  }
  if (domain_) {  // the same sums over all processes, in global-id order
    const auto sums = domain_->sum_by_id(parts);
    load.force = sums[0];
    load.stiffness = sums[1];
  }
  return load;
}

void System::move_piston(double dt) {
  const walls::PistonLoad load =
      model_.piston.mode() == walls::PistonMode::kDarcy ? piston_load() : walls::PistonLoad{};
  model_.piston.move(st_.piston, dt, st_.time, model_.fluid.base_viscosity(), load);
  model_.fluid.follow_piston(st_.piston.position, st_.piston.velocity, model_.piston.area());
}

void System::step_to(double t_end) {
  const double remaining = t_end - st_.time;
  if (!(remaining > 0 && remaining <= st_.dt))
    throw RuntimeError(
        fmt::format("step_to({:.17g}): expected a time after t = {:.17g} s and at most one step "
                    "(dt = {:.6g} s) ahead",
                    t_end, st_.time, st_.dt));
  const double dt = st_.dt;
  st_.dt = remaining;
  step();
  st_.time = t_end;
  st_.dt = dt;
}

void System::step() {
  // Back to the last spatial order some steps after an output put the arrays in id order (not at once: a caller
  // that reads the particles at every step, like a feed, keeps them in id order until the next list build).
  if (!spatial_ && !spatial_ids_.empty() && ++steps_in_id_order_ >= 64 && spatial_ids_.size() == st_.particles.size() &&
      spatial_allowed()) {
    permute(spatial_ids_);  // in id order, slot = id: new slot r is the slot of id spatial_ids_[r]
    spatial_ = true;
  }
  Particles& p = st_.particles;
  const std::size_t n = p.size();
  const double dt = st_.dt, half = 0.5 * dt;
  const Box& box = model_.box;
  auto t0 = std::chrono::steady_clock::now();

  // Exact split drag (optional) around each half-kick.
  const bool exact_drag = model_.exact_drag;
  const double viscosity = model_.fluid.viscosity(), fluid_vz = model_.fluid.velocity_z();

  // Half-kick and drift; track the largest displacement since the last list build.
  const double trigger = 0.25 * model_.skin * model_.skin;                     // (skin/2)^2
  const std::uint8_t* ghost = st_.ghost.empty() ? nullptr : st_.ghost.data();  // ghosts move with their owners
  double max_shift2 = frozen_ ? 0.0 : kick_and_drift(p, box, ghost, dt, exact_drag, viscosity, fluid_vz);
  if (model_.rotation && !frozen_)  // the spins' opening half-kick (spheres: no orientation to drift)
    parallel::for_each(n, [&](std::size_t i) {
      if (ghost && ghost[i]) return;
      if (exact_drag) spin_drag_decay(p, i, half, viscosity);
      spin_kick(p, i, half);
    });
  if (model_.piston.present()) {  // the piston moves with the forces at the start of the step, like the particles
    if (model_.piston.cake_due(st_.piston, st_.steps)) update_cake();
    move_piston(dt);
  }
  times_.integration += seconds_since(t0);

  if (domain_) max_shift2 = domain_->shift_and_ghosts(st_.particles, max_shift2);  // the same on every process
  if (max_shift2 > trigger) rebuild();
  if (model_.piston.present() && !(std::abs(st_.piston.position - piston_refreshed_at_) <= piston_travel(model_.skin)))
    refresh_planes(1u << kPiston);  // the piston's near particles, before it can reach others
  // The forces, then the closing half-kick of each particle as soon as its force is complete (the same pass).
  const HalfKick kick{half};
  compute_forces(dt, frozen_ ? nullptr : &kick);

  t0 = std::chrono::steady_clock::now();
  update_motion_bounds();
  st_.time += dt;
  ++st_.steps;
  if (dt_control_.adaptive()) choose_dt();
  times_.integration += seconds_since(t0);
}

void System::update_motion_bounds() {
  double v2 = maxima_.v2, a2 = maxima_.a2;  // found by the force pass, after its half-kick
  if (domain_) {
    double values[3] = {v2, a2, maxima_.stiffness};
    domain_->step_maxima(values, 3);
    v2 = values[0];
    a2 = values[1];
    st_.step_ratio_min = values[2] > 0 ? 1.0 / values[2] : kInf;
  }
  st_.step_vmax = std::sqrt(v2);
  st_.step_amax = std::sqrt(a2);
}

DtCriteria System::dt_criteria() const {
  const double tau_min = model_.fluid.column_coupling() ? column_.tau_min() : model_.fluid.tau_min();
  return dt_control_.criteria(st_, tau_min, model_.skin, model_.piston);
}

void System::choose_dt() { st_.dt = dt_control_.next(dt_criteria(), st_.dt); }

void System::set_fixed_dt(double dt) {
  dt_control_.set_fixed(dt);
  st_.dt = dt;
}

void System::refresh() {
  rebuild();
  compute_forces(0.0);
  update_motion_bounds();
}

void System::attach(Domain& domain, const State* whole) {
  in_id_order();  // a distributed run keeps each process's particles in id order
  if (!loads_.empty()) throw RuntimeError("distributed run: external forces are a serial test hook");
  domain_ = &domain;
  domain.attach(st_, model_.box, 2 * model_.max_radius + model_.skin, whole);  // halo: the largest pair cutoff
  // The list over this process's share at the build positions, as kept: the run continues as the serial one would.
  distributed_list();
  refresh_planes();
}

void System::gather_from(const System& local) {
  in_id_order();
  if (!local.domain_ || !local.domain_->gather(local.st_, st_)) return;
  if (model_.piston.present())
    model_.fluid.follow_piston(st_.piston.position, st_.piston.velocity, model_.piston.area());
  refresh_planes();  // a gathered plane holds its set entries only
}

void System::release_gathered() {
  Particles::for_each_field([&](const char*, auto field, unsigned roles) {
    if (roles & Particles::kEvolving)
      std::remove_reference_t<decltype(st_.particles.*field)>().swap(st_.particles.*field);
  });
  st_.pairs = neighbor::PairList{};
  st_.history = physics::ContactHistory{};
  plane_scratch_ = PlaneScratch{};
}

State System::take_state() {
  in_id_order();
  State whole = std::move(st_);
  st_ = without_arrays(whole);
  return whole;
}

void System::release_state() { st_ = without_arrays(st_); }

State System::without_arrays(const State& s) {
  State kept;
  kept.copy_counters(s);
  kept.piston = s.piston;
  kept.rotation = s.rotation;
  kept.fluid_column = s.fluid_column;
  return kept;
}

void System::put_state(State&& state) { st_ = std::move(state); }

void System::release_buffers() {
  forces_.release_buffers();
  builder_.release_scratch();
  carried_ = physics::ContactHistory{};
  plane_scratch_ = PlaneScratch{};
}

void System::refresh_planes(unsigned planes) {
  refresh_plane_histories(st_, model_, plane_margin(model_.skin), plane_scratch_, planes);
  piston_refreshed_at_ = st_.piston.position;
}

void System::distributed_list() {
  const Particles& p = st_.particles;
  Particles at;
  at.x = p.x_built;
  at.y = p.y_built;
  at.z = p.z_built;
  at.radius = p.radius;
  st_.pairs = neighbor::PairList{};  // no carry-over by slot: slots changed
  builder_.build(at, model_.box, model_.skin, model_.max_radius, st_.pairs);
  st_.history.assign(st_.pairs.pair_count, true, st_.rotation);
  domain_->fill_history(st_);
}

State System::state() const {
  in_id_order();
  State s = st_;
  s.ghost.clear();
  return s;
}

void System::take_arrays(const State& s) {
  Particles::for_each_field([&](const char*, auto field, unsigned roles) {
    if (roles & Particles::kEvolving) st_.particles.*field = s.particles.*field;
  });
  st_.pairs = s.pairs;
  neighbor::link_pairs(st_.pairs);
  st_.history = s.history;
}

void System::restore(const State& s) {
  in_id_order();
  const Particles& p = st_.particles;
  const std::size_t n = p.size();
  const std::size_t entries = s.pairs.neighbors.size();
  physics::ContactHistory layout;  // the pair history of this System's layout (with or without rotation)
  layout.assign(1, true, st_.rotation);
  const bool pairs_ok = s.pairs.offsets.size() == n + 1 && entries == s.pairs.offsets.back() &&
                        s.history.fits(layout, entries / 2);  // a full list: every pair in two rows
  bool walls_ok = true;
  for (int w = 0; w < kWallCount; ++w) walls_ok = walls_ok && s.walls[w].fits(st_.walls[w], n);
  bool particles_ok = s.particles.size() == n;
  Particles::for_each_field([&](const char*, auto field, unsigned roles) {
    const std::size_t expected = Particles::present(roles, st_.rotation) ? n : 0;
    if (roles & Particles::kEvolving) particles_ok = particles_ok && (s.particles.*field).size() == expected;
  });
  if (!particles_ok || !pairs_ok || !walls_ok)
    throw RuntimeError(fmt::format("checkpoint state does not match the scenario ({} particles saved, {} built)",
                                   s.particles.size(), n));
  take_arrays(s);
  for (int w = 0; w < kWallCount; ++w) st_.walls[w].take_entries(s.walls[w]);
  st_.copy_counters(s);
  if (model_.piston.present()) {
    st_.piston = s.piston;
    model_.fluid.follow_piston(st_.piston.position, st_.piston.velocity, model_.piston.area());
  }
  refresh_planes();  // a saved plane keeps its set entries only
}

double System::max_speed() const {
  const Particles& p = st_.particles;
  double v2 = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    v2 = std::max(v2, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
  return std::sqrt(v2);
}

}  // namespace sedem
