// Everything of a System that evolves during a run, as one plain struct: a System built from the same configuration
// and particles and then given this state continues the run bit for bit (checkpoint and resume).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "core/box.hpp"
#include "core/particles.hpp"
#include "neighbor/pair_list.hpp"
#include "physics/contact/contact_history.hpp"
#include "physics/contact/plane_history.hpp"
#include "walls/piston.hpp"

namespace sedem {

struct State {
  Particles particles;              // positions, velocities, forces, build positions, radius, id, species
  neighbor::PairList pairs;         // the full pair list (topology; mirror and upper are derived)
  physics::ContactHistory history;  // one entry per pair-list entry
  // Per plane, one entry per particle near it (integrate/plane_contacts.hpp); present false: no such plane.
  std::array<physics::PlaneHistory, kWallCount> walls;
  double dt = 0, time = 0;
  std::int64_t steps = 0, neighbor_builds = 0;
  double step_vmax = 0, step_amax = 0, step_ratio_min = 0;  // the dt controller's inputs from the last step
  walls::PistonState piston;
  // Whether the particles rotate (contact.rotation): the layout of the arrays, fixed by the System at setup. Rotating
  // runs hold omega and the torques (Particles::kRotation) and the rolling and twisting springs; others hold none.
  bool rotation = false;
  // Whether the fluid is the column coupling's (fluid.coupling = "column"): a checkpoint then also holds the piston's
  // column_resistance and column_pressure. Fixed by the System at setup.
  bool fluid_column = false;
  // Distributed runs: 1 for a ghost (a copy of a particle another process owns); empty when every particle is
  // owned. Not part of a checkpoint (a checkpoint holds the serial state).
  std::vector<std::uint8_t> ghost;

  bool is_ghost(std::size_t i) const { return !ghost.empty() && ghost[i]; }
  // The clock, the counters and the dt controller's inputs of `from` (everything but the arrays and the piston).
  void copy_counters(const State& from) {
    dt = from.dt;
    time = from.time;
    steps = from.steps;
    neighbor_builds = from.neighbor_builds;
    step_vmax = from.step_vmax;
    step_amax = from.step_amax;
    step_ratio_min = from.step_ratio_min;
  }
};
using SystemState = State;

// Extra force per particle [N] (a test and analysis hook; empty = none).
struct ExternalLoads {
  std::vector<double> fx, fy, fz;
  bool empty() const { return fx.empty(); }
};

// Wall time spent per phase of the step [s].
struct PhaseTimes {
  double neighbors = 0, forces = 0, integration = 0;
};

}  // namespace sedem
