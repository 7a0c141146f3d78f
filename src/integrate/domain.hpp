// What a System needs from a decomposition of its particles over several processes (MPI runs). A serial System has
// none. Each process holds the particles it owns and ghost copies of the others' particles near its region, ordered
// by global id, so that every loop of the serial code visits them in the serial order (results are bitwise those of
// a serial run). The implementation is parallel::MpiDomain (src/parallel/mpi/, built with SEDEM_MPI=ON).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "core/particles.hpp"

namespace sedem {

class System;

class Domain {
 public:
  virtual ~Domain() = default;
  // Replaces each value by its maximum over all processes (exact: a maximum does not depend on the order).
  virtual void max(double* values, int count) = 0;
  // The same for the maxima of the end of a step (the dt controller's inputs), the one reduction where a domain
  // may carry other per-step data along (MpiDomain: the run loop's control flags).
  virtual void step_maxima(double* values, int count) { max(values, count); }
  // At a list build: migration of particles to the owners of their regions (rebalanced when needed), the new ghost
  // set and the local pair list with the contact history carried by global id. Positions are the x_built ones.
  virtual void rebuild(System& system) = 0;
  // Between builds: the ghosts' positions and velocities from their owners.
  virtual void update_ghosts(System& system) = 0;
  // Sums of per-particle contributions (id, values) over all processes, added in global-id order: bitwise the
  // serial loop over particles (which adds zeros for the particles that do not contribute).
  using Contribution = std::pair<std::int64_t, std::array<double, 3>>;
  virtual std::array<double, 3> sum_by_id(std::vector<Contribution>& contributions) = 0;
  // Positions, radii, ids and species of every owned particle of every process, in id order.
  virtual Particles all_particles(const System& system) = 0;
};

}  // namespace sedem
