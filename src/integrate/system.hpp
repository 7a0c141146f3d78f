// The simulated system as a thin stepper: it owns the state (integrate/state.hpp) and the models (integrate/model.hpp)
// and advances them by velocity-Verlet steps (translation; with contact.rotation also the spins) with the adaptive time
// step (PHYSICS.md §2, §9; rotation: MODEL.md §16).
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "integrate/domain.hpp"
#include "integrate/dt_control.hpp"
#include "integrate/force_pass.hpp"
#include "integrate/model.hpp"
#include "integrate/plane_contacts.hpp"
#include "integrate/state.hpp"
#include "neighbor/pair_list.hpp"

namespace sedem {

// Everything a System is built from, as numbers and enums (scenario/build_system.hpp makes it from a Scenario).
struct SystemConfig {
  Box box;
  double height = 0;  // L0: the concentration's height without a piston [m]
  physics::MaterialConfig material;
  physics::FluidConfig fluid;
  std::optional<double> fixed_concentration;  // C in mu(C); empty: the domain average
  walls::PistonConfig piston;
  double g = 9.81, tilt = 0;  // gravity [m/s^2] and its tilt from -z towards +x [rad]
  bool exact_drag = false;
  double switch_band = 0;  // v_h / v_t of the L/U dead band; 0: the paper's literal switch
  bool regularized_friction = false;
  double regularization_velocity = 1e-3;  // [m/s]
  physics::FrictionCap friction_cap = physics::FrictionCap::kElastic;
  bool rotation = false;  // rotating spheres with rolling and twisting resistance (MODEL.md §16)
  physics::RollingModel rolling_model = physics::RollingModel::kEpsd;
  double rolling_damping = 0.3;  // eta_r [1]
  double skin = 0;               // [m]
  DtConfig dt;
  double settling_reference = 0;  // v_t of the dead band [m/s]; 0: from the particles (a resumed feed run's saved one)
};

class System {
 public:
  System(const SystemConfig& config, Particles particles);

  // One velocity-Verlet step with the current dt, then the next dt is chosen (adaptive mode).
  void step();
  // A run's last step: one step of t_end - time() (0 < t_end - time() <= dt()), after which time() is t_end exactly.
  // dt() stays the step the controller had chosen.
  void step_to(double t_end);

  double time() const { return st_.time; }
  std::int64_t steps() const { return st_.steps; }
  double dt() const { return st_.dt; }
  // The particles by slot, slot = id in a serial run (a distributed run: this process's, ascending id). Between
  // steps a serial run may keep them in a spatial order (see set_spatial_order); every accessor below puts them back
  // in id order first, so that nothing outside the stepper sees it.
  const Particles& particles() const {
    in_id_order();
    return st_.particles;
  }
  const Box& box() const { return model_.box; }
  const neighbor::PairList& pairs() const {
    in_id_order();
    return st_.pairs;
  }
  // One entry per pair (PairList::slot), as the pair's lower-id particle sees it.
  const physics::ContactHistory& pair_history() const {
    in_id_order();
    return st_.history;
  }
  // Each plane's history, kept for the particles near it (physics::PlaneHistory: slots in id order here).
  const physics::PlaneHistory& plane_history(Wall w) const {
    in_id_order();
    return st_.walls[w];
  }
  // The same as one entry per particle (zeros where a particle has none; a copy).
  physics::ContactHistory wall_history(Wall w) const {
    in_id_order();
    return st_.walls[w].dense(st_.particles.size());
  }
  // The last step's largest |v - v_l| and |a| over all processes (read every step: no reordering).
  double step_vmax() const { return st_.step_vmax; }
  double step_amax() const { return st_.step_amax; }
  std::int64_t neighbor_builds() const { return st_.neighbor_builds; }
  const PhaseTimes& phase_times() const { return times_; }
  const Model& model() const { return model_; }

  // A stage of a protocol: the parameters that may change during a run (the materials' friction and adhesion, the
  // planes' friction, gravity, the fluid's velocity, the piston: its mode, pressure with a ramp from the current one,
  // outlet pressure, filter, mass; its ramp as config.piston sets it) from `config`, whose box, species, law and time
  // step are those of this System.
  // The state continues: a piston that appears starts at rest at config.piston.start, one that stays keeps its
  // position and speed, one that goes leaves the fluid's C to the domain again. A plane whose friction starts or ends
  // gets a fresh history. Forces are those of the last evaluation until the next step. On every process of a
  // distributed run at the same step.
  void reconfigure(const SystemConfig& config);
  // A new run from another run's state (`sedem run --from`): the particles' evolving fields, the pair list and its
  // history, and the plane histories that fit this System's planes, from `state` of a System with the same
  // particles by slot (same count and radii; the caller checks the box); then the list and the forces again under
  // this System's models, and dt chosen afresh. The clock and the counters stay this System's (t = 0).
  void continue_from(const State& state);
  // A feed: `more` (positions, velocities, radii, species; ids continue the count) join the run between two steps.
  // Everything the System derives from its particles (masses, the material tables, C and mu(C), the Sauter radius of
  // the cake, tau_min, the lightest m* and the stiffest k_H of the time step, the largest radius) is derived again
  // over all of them, as a System built from them would; the pairs keep their history; forces of the newcomers
  // start at zero. Serial runs only (a distributed run would need the decomposition to take them).
  void add_particles(const Particles& more);
  // The highest particle top max(z + r) over all processes [m] (where a piston that a stage starts sits).
  double packing_top() const;
  // P_press now (its ramp included) [Pa]; 0 without a piston.
  double piston_pressure() const { return has_piston() ? model_.piston.pressure(st_.time) : 0.0; }
  double piston_start() const { return model_.piston.start(); }  // z_p where the piston started [m]

  // Model quantities: fixed at setup, except C and mu(C), which follow the piston.
  double concentration() const { return model_.fluid.concentration(); }  // C used in mu(C)
  double viscosity() const { return model_.fluid.viscosity(); }          // mu(C) [Pa s]
  bool has_piston() const { return model_.planes.has(kPiston); }
  bool rotation() const { return model_.rotation; }  // the spheres rotate: Particles holds omega and the torques
  const walls::PistonState& piston() const { return st_.piston; }
  double piston_area() const { return model_.piston.area(); }  // S = W^2 [m^2]
  // Permeability k_D(phi) of a packing of porosity phi (Kozeny–Carman on the Sauter radius) [m^2].
  double cake_permeability(double porosity) const { return model_.piston.cake_permeability(porosity); }
  double switch_velocity() const { return model_.law.switch_velocity; }   // v_h [m/s]
  double reference_settling_velocity() const { return model_.v_settle; }  // v_t of the largest particle [m/s]
  double skin() const { return model_.skin; }
  double max_radius() const { return model_.max_radius; }
  // The column coupling (fluid.coupling = "column"): the fluid column of the last force evaluation; null under the
  // paper's model.
  const FluidColumn* fluid_column() const { return model_.fluid.column_coupling() ? &column_ : nullptr; }
  // The slabs of `local`'s column (the same on every process of a distributed run), without its per-particle forces:
  // how rank 0's full copy for the outputs follows the distributed System after a gather.
  void take_fluid_column(const System& local) {
    if (model_.fluid.column_coupling()) column_.take_slabs(local.column_);
  }
  // Rank 0's full copy for the outputs, from `local`'s domain (collective): the whole state gathered straight into
  // this System's arrays (what restore() does with a copy).
  void gather_from(const System& local);
  // That copy between outputs: its evolving particle arrays, the pair list and the pair history freed (the next
  // gather_from fills them again); the constant fields (radius, mass, id, species), the planes and the counters
  // stay. particles().size() is 0 until then.
  void release_gathered();

  // Time-step criteria at the current state (§9) [s]; infinite where a criterion does not apply.
  DtCriteria dt_criteria() const;

  // The evolving state (a copy), and back: restore() takes a state saved from a System of the same configuration
  // and particle count; throws RuntimeError otherwise.
  State state() const;
  void restore(const State& state);
  // The state in place (for a checkpoint or a gather of the whole state).
  const State& live_state() const {
    in_id_order();
    return st_;
  }

  ContactSummary contact_summary() const {
    in_id_order();
    return sedem::contact_summary(st_, model_);
  }
  void for_each_contact(const std::function<void(const ContactRecord&)>& visit) const {
    in_id_order();
    sedem::for_each_contact(st_, model_, visit);
  }
  EnergyBudget energy() const {
    in_id_order();
    return sedem::energy(st_, model_);
  }
  double kinetic_energy() const { return energy().kinetic; }
  double max_speed() const;

  // Test and analysis hooks.
  void set_fixed_dt(double dt);
  Particles& mutable_particles() {  // callers must call refresh() after moving particles
    in_id_order();
    return st_.particles;
  }
  void refresh();                                       // rebuild the list and recompute forces at the current state
  void set_simd_law(bool on) { model_.simd_law = on; }  // the scalar reference of the vectorized pair law
  void set_frozen(bool frozen) { frozen_ = frozen; }    // particles keep their positions (the piston still moves)
  ExternalLoads& external_loads() {                     // extra force per particle by slot (id) [N] (empty = none)
    in_id_order();
    return loads_;
  }
  // Whether a serial run keeps its particles in a spatial order (Morton order of the cells of the pair list, set at
  // every list build) while it steps: neighbours then sit close in memory and each thread's block of slots is a
  // region of space. Results are the same either way (rows and pair orientation go by id); the default is on from
  // kSpatialOrderFrom particles, without a piston or the fluid column (whose sums run in slot order). A test hook.
  void set_spatial_order(bool on);
  static constexpr std::size_t kSpatialOrderFrom = 1024;
  bool spatially_ordered() const { return spatial_; }  // whether the arrays are in the spatial order now
  // How the force pass stores pair forces between its sweeps (ForcePass's PairStorage): by default sparse when under
  // a quarter of the pairs touch. Results are the same either way. A test hook; SEDEM_PAIR_STORAGE=dense|sparse sets
  // it at construction.
  void set_pair_storage(PairStorage storage) { forces_.set_pair_storage(storage); }

  // Distributed runs: hands this System's particles over to `domain` (which keeps this process's share) and runs on
  // it from then on. Null domain(): serial.
  // With `whole` (ranks on threads), the particles are read from that state (read-only; the same for every rank),
  // and this System, emptied by take_state, gets its share.
  void attach(Domain& domain, const State* whole = nullptr);
  // The whole state, in id order, moved out: the System keeps everything else (a copy of it is small), and its time,
  // counters and piston. put_state(take_state()) leaves the System as it was.
  State take_state();
  void put_state(State&& state);
  // The arrays freed as they are (no reordering), the rest as take_state leaves it: a distributed run's share after
  // its last step.
  void release_state();
  // Frees the buffers that the next step sizes anew (the force pass's per-pair forces, the scratch of list builds and
  // plane refreshes, the cell grid): before the System is copied for the ranks, whose copies need none of them, and
  // before a checkpoint is written. Results unchanged.
  void release_buffers();
  Domain* domain() const { return domain_; }
  const std::vector<std::uint8_t>& ghosts() const {
    in_id_order();
    return st_.ghost;
  }

 private:
  static State without_arrays(const State& s);  // its counters, piston and layout flags
  void compute_forces(double dt, const HalfKick* kick = nullptr);
  // The spatial order: whether this run may use it; the particles (with their plane histories, marks, loads, pair
  // rows and pair history) moved so that new slot r is old slot from[r]; back to id order (const: the logical state
  // does not change, only where it is stored); the Morton order of the current positions, applied.
  bool spatial_allowed() const;
  void permute(const std::vector<std::uint32_t>& from);
  void in_id_order() const;
  void to_spatial_order();
  // The evolving particle fields, the pair list and its history of `s` (restore and continue_from).
  void take_arrays(const State& s);
  void rebuild(bool count = true);
  // The planes in `planes` (bit w) keep their near particles (integrate/plane_contacts.hpp): at every list build, a
  // restore, a stage; the piston's also when it has moved piston_travel(skin) since.
  void refresh_planes(unsigned planes = ~0u);
  // Distributed runs: the list over this process's particles at their build positions, then the history by id.
  void distributed_list();
  void choose_dt();
  void update_motion_bounds();            // largest |v - v_l| and |a| for the dt criteria (over all processes)
  void update_cake();                     // h_L, phi_L and R_tot from the current particles
  void move_piston(double dt);            // the piston's step, then C and mu(C)
  walls::PistonLoad piston_load() const;  // F_part and k_p at the current positions

  Model model_;
  SystemConfig config_;  // as built, or as the last stage set it
  State st_;
  ForcePass forces_;
  FluidColumn column_;  // the column coupling's slabs and per-particle fluid forces (unused otherwise)
  DtController dt_control_;
  neighbor::PairListBuilder builder_;
  physics::ContactHistory carried_;  // scratch of the history carry-over at a list build
  ExternalLoads loads_;
  Domain* domain_ = nullptr;
  bool frozen_ = false;
  double piston_refreshed_at_ = 0;          // the piston's position at its plane's last refresh [m]
  PlaneScratch plane_scratch_;              // the arrays the planes' refreshes reuse
  int spatial_setting_ = -1;                // set_spatial_order: -1 default, 0 off, 1 on
  bool spatial_ = false;                    // the arrays are in spatial_ids_'s order (else slot = id)
  std::vector<std::uint32_t> spatial_ids_;  // the id in each slot of the last spatial order
  std::int64_t steps_in_id_order_ = 0;      // steps since in_id_order() last moved the arrays back
  PassMaxima maxima_;                       // of this process's particles at the last force evaluation
  PhaseTimes times_;
};

}  // namespace sedem
