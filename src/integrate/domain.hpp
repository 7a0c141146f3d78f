// What a System needs from a decomposition of its particles over several ranks (MPI processes, or threads with
// `--ranks`). A serial System has none. Each rank holds the particles it owns and ghost copies of the others'
// particles near its region, ordered by global id, so that every loop of the serial code visits them in the serial
// order (results are bitwise those of a serial run). The implementation is parallel::RankDomain
// (src/parallel/ranks/); it works on the State and its field lists only.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "core/box.hpp"
#include "core/particles.hpp"
#include "integrate/state.hpp"
#include "parallel/fixed_sum.hpp"

namespace sedem {

class Domain {
 public:
  virtual ~Domain() = default;
  // Takes this process's share of `state`, which holds every particle (the same on every process, e.g. built from the
  // scenario or restored from a checkpoint) with ids 0..N-1 at their slots; halo: the largest pair cutoff. The
  // System then builds the list at the build positions and calls fill_history. With `whole` (ranks that share
  // memory), the particles are read from it, read-only and the same for every rank, and `state` gets the share.
  virtual void attach(State& state, const Box& box, double halo, const State* whole) = 0;
  // Replaces each value by its maximum over all processes (exact: a maximum does not depend on the order).
  virtual void max(double* values, int count) = 0;
  // The same for the maxima of the end of a step (the dt controller's inputs), the one reduction where a domain
  // may carry other per-step data along (RankDomain: the run loop's control flags).
  virtual void step_maxima(double* values, int count) { max(values, count); }
  // At a list build, before the list: particles migrate to the owners of their regions (rebalanced when needed, if
  // `rebalance`) with their plane history and their pair history (kept by global id), and the new ghosts arrive.
  // Afterwards state.particles holds the owned particles and the ghosts sorted by id, with state.ghost.
  virtual void migrate(State& state, bool rebalance) = 0;
  // After the list over the new local particles is built (history all initial): the pair history by global id.
  virtual void fill_history(State& state) = 0;
  // After a stage changed which planes exist or carry springs: the plane histories' layout (one entry each, the
  // fields a plane has) that migration and gathers move from now on.
  virtual void set_wall_layout(const std::array<physics::ContactHistory, kWallCount>& layout) = 0;
  // At the start of every step, in one message: the largest squared shift since the list build over all processes
  // (returned: all rebuild at the same steps, those of a serial run), and the ghosts' positions and velocities from
  // their owners (needed unless that shift calls for a build, which brings new ghosts anyway).
  virtual double shift_and_ghosts(Particles& particles, double max_shift2) = 0;
  // Sums of per-particle contributions (id, values) over all processes, added in global-id order: bitwise the
  // serial loop over particles (which adds zeros for the particles that do not contribute).
  using Contribution = std::pair<std::int64_t, std::array<double, 3>>;
  virtual std::array<double, 3> sum_by_id(std::vector<Contribution>& contributions) = 0;
  // Replaces each fixed-point sum (parallel/fixed_sum.hpp; every process's own terms, at scales every process
  // agrees on) by its sum over all processes: exact integers, so bitwise the serial sum whatever the split.
  virtual void sum_fixed(std::vector<parallel::Fixed>& sums) = 0;
  // The whole state in id order (collective), into `whole` on rank 0, where it returns true: the fields that evolve,
  // the ids, the pair list and history, the planes' history, the counters and the piston; the other particle fields
  // (radii, masses) stay as `whole` has them when it holds all N particles already. Other ranks: false, `whole` as
  // it was.
  virtual bool gather(const State& local, State& whole) = 0;
  // Positions, radii, ids and species of every owned particle of every process, in id order.
  virtual Particles all_particles(const Particles& particles, const std::vector<std::uint8_t>& ghost) = 0;
};

}  // namespace sedem
