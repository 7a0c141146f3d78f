// Domain decomposition over ranks (MPI processes or threads of one process: parallel/ranks/comm.hpp): recursive
// coordinate bisection of the box by particle
// count, ghosts within the pair cutoff of each region, migration at list builds with the contact history keyed by
// global id, and the reductions of a System in global-id order. A System attached to it on N processes follows the
// serial run bit for bit: each process keeps its particles and ghosts sorted by id, so every loop of the serial code
// (pair rows, sums) runs in the serial order, and a pair that straddles two regions is evaluated on both sides with
// the same operands. It sees the engine only as a State and moves its arrays through their field lists.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "integrate/domain.hpp"
#include "integrate/state.hpp"
#include "parallel/ranks/comm.hpp"

namespace sedem::parallel {

// A node of the bisection tree: a box of the domain and, below it, either two children or one rank.
struct RcbNode {
  std::array<double, 3> lo{}, hi{};
  int axis = -1;   // 0 x, 1 y, 2 z; -1 for a leaf
  double cut = 0;  // coordinates below go left
  int left = -1, right = -1;
  int first = 0, ranks = 1;  // the ranks [first, first + ranks) of this box
};

struct DomainStats {
  std::int64_t owned = 0, ghosts = 0;  // of this rank
  std::int64_t min_owned = 0, max_owned = 0;
  std::int64_t max_ghosts = 0;        // the most ghosts any rank holds
  std::array<double, 3> phase_max{};  // the slowest rank's neighbour, force and integration seconds
  int rebalances = 0;                 // trees built (the first included)
  std::int64_t migrated = 0;          // particles sent to another rank at list builds, all ranks, since attach
};

class RankDomain final : public Domain {
 public:
  // imbalance: rebuild the bisection at a list build when max/mean of the owned counts exceeds it (>= 1).
  RankDomain(Comm& comm, double imbalance);

  bool gather(const State& local, State& whole) override;
  // The gather as the ranks other than 0 take part in it.
  void gather(const State& local) {
    State none;
    gather(local, none);
  }

  // Run-control flags every rank takes together: set before a step, they come back OR-ed over the ranks after it
  // (carried by the step's last reduction, so they cost no message of their own).
  void set_control(int flags) { control_ = flags; }
  int control() const { return control_; }

  int rank() const { return rank_; }
  int size() const { return size_; }
  void barrier() { comm_.barrier(); }
  DomainStats stats(const State& state, const PhaseTimes& times);  // collective
  const std::vector<RcbNode>& tree() const { return tree_; }

  void attach(State& state, const Box& box, double halo, const State* whole) override;
  void max(double* values, int count) override;
  void step_maxima(double* values, int count) override;
  void migrate(State& state, bool rebalance) override { migrate(state, state.ghost, state, rebalance); }
  void fill_history(State& state) override;
  double shift_and_ghosts(Particles& particles, double max_shift2) override;
  void set_wall_layout(const std::array<physics::ContactHistory, kWallCount>& layout) override {
    wall_layout_ = layout;
  }
  std::array<double, 3> sum_by_id(std::vector<Contribution>& contributions) override;
  void sum_fixed(std::vector<parallel::Fixed>& sums) override;
  Particles all_particles(const Particles& particles, const std::vector<std::uint8_t>& ghost) override;

 private:
  // The bisection over the particles of `state` that `ghost` does not mark (all when it is empty).
  void build_tree(const State& state, const std::vector<std::uint8_t>& ghost);
  // Migration of the particles of `from` that `ghost` does not mark into `to` (which may be `from`).
  void migrate(const State& from, const std::vector<std::uint8_t>& ghost, State& to, bool rebalance);
  int owner(double x, double y, double z) const;
  // Ranks other than this one whose region lies within the halo of the point (minimum image laterally).
  void ranks_near(double x, double y, double z, std::vector<int>& out) const;

  Comm& comm_;
  int rank_ = 0, size_ = 1;
  double imbalance_ = 1.1;
  double width_ = 0, halo_ = 0;
  bool periodic_ = false;
  std::vector<RcbNode> tree_;
  // The plane history's layout (which planes and fields are present), the same on every rank: from attach.
  std::array<physics::ContactHistory, kWallCount> wall_layout_;
  bool rotation_ = false;  // the State's layout: omega, torques and rolling springs present (State::rotation)
  std::vector<std::vector<std::uint32_t>> send_, recv_;  // per rank: local slots whose state goes there / comes here
  std::vector<double> send_buffer_, recv_buffer_;
  std::vector<std::int64_t> limbs_;  // sum_fixed's four limbs per sum
  std::vector<std::size_t> send_at_, recv_at_;
  // Pair history carried through a migration, keyed by the global ids (a, b) of the row and its partner, sorted;
  // from migrate to fill_history only.
  std::vector<std::int64_t> carried_a_, carried_b_;
  physics::ContactHistory carried_;
  std::vector<std::uint32_t> carried_order_;
  int control_ = 0;
  int rebalances_ = 0;
  std::int64_t migrated_ = 0;
};

}  // namespace sedem::parallel
