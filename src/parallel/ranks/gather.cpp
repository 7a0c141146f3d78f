// Reductions and gathers: the piston sums in global-id order, the fluid column's fixed-point sums (exact integers), all
// particles for the cake height, the whole state on rank 0 for outputs and checkpoints (each array through its field
// list), and the decomposition's statistics.
#include <algorithm>
#include <numeric>
#include <type_traits>

#include <fmt/format.h>

#include "core/error.hpp"
#include "parallel/ranks/domain.hpp"

namespace sedem::parallel {

using History = physics::ContactHistory;

namespace {

template <class V>
using value_of = typename std::remove_reference_t<V>::value_type;

std::vector<double> gathered_to_all(Comm& comm, const std::vector<double>& mine) {
  std::vector<double> all;
  gather(comm, mine, all, true);
  return all;
}

}  // namespace

std::array<double, 3> RankDomain::sum_by_id(std::vector<Contribution>& contributions) {
  std::vector<double> mine;
  mine.reserve(4 * contributions.size());
  for (const auto& [id, v] : contributions) {
    mine.push_back(static_cast<double>(id));  // ids < 2^53: exact
    mine.insert(mine.end(), v.begin(), v.end());
  }
  const std::vector<double> all = gathered_to_all(comm_, mine);
  std::vector<std::size_t> order(all.size() / 4);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t u, std::size_t v) { return all[4 * u] < all[4 * v]; });
  std::array<double, 3> sums{0, 0, 0};
  for (std::size_t u : order)
    for (int k = 0; k < 3; ++k) sums[k] += all[4 * u + 1 + k];
  return sums;
}

void RankDomain::sum_fixed(std::vector<Fixed>& sums) {
  limbs_.resize(4 * sums.size());
  for (std::size_t k = 0; k < sums.size(); ++k) to_limbs(sums[k], limbs_.data() + 4 * k);
  comm_.sum(limbs_.data(), limbs_.size());
  for (std::size_t k = 0; k < sums.size(); ++k) sums[k] = from_limbs(limbs_.data() + 4 * k);
}

Particles RankDomain::all_particles(const Particles& p, const std::vector<std::uint8_t>& ghost) {
  std::vector<double> mine;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!ghost.empty() && ghost[i]) continue;
    mine.insert(mine.end(),
                {static_cast<double>(p.id[i]), p.x[i], p.y[i], p.z[i], p.radius[i], static_cast<double>(p.species[i])});
  }
  const std::vector<double> all = gathered_to_all(comm_, mine);
  const std::size_t n = all.size() / 6;
  Particles out;
  out.resize(n);
  for (std::size_t u = 0; u < n; ++u) {
    const auto k = static_cast<std::size_t>(all[6 * u]);  // ids 0..N-1: the serial slot
    out.id[k] = static_cast<std::int64_t>(k);
    out.x[k] = all[6 * u + 1];
    out.y[k] = all[6 * u + 2];
    out.z[k] = all[6 * u + 3];
    out.radius[k] = all[6 * u + 4];
    out.species[k] = static_cast<std::int32_t>(all[6 * u + 5]);
  }
  return out;
}

bool RankDomain::gather(const State& s, State& st) {
  // Field by field, so that no more than one field of every particle (or pair) is in transit at a time: first the
  // ids, row lengths and partners' ids (the topology), then each evolving particle field, each pair history field
  // (the pairs whose lower id is the owned particle, as it sees them) and each plane history field.
  const Particles& p = s.particles;
  std::vector<std::size_t> owned;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!s.is_ghost(i)) owned.push_back(i);
  std::vector<std::int64_t> ids, all_ids, partners, all_partners;
  std::vector<std::uint32_t> lengths, all_lengths;
  for (std::size_t i : owned) {
    ids.push_back(p.id[i]);
    lengths.push_back(s.pairs.offsets[i + 1] - s.pairs.offsets[i]);
    for (std::uint32_t k = s.pairs.offsets[i]; k < s.pairs.offsets[i + 1]; ++k)
      partners.push_back(p.id[s.pairs.neighbors[k]]);
  }
  parallel::gather(comm_, ids, all_ids, false);
  parallel::gather(comm_, lengths, all_lengths, false);
  parallel::gather(comm_, partners, all_partners, false);
  const bool root = rank_ == 0;
  const std::size_t n = all_ids.size();
  std::vector<std::uint32_t> pair_of;  // rank 0: the pair slot of each gathered history entry, in arrival order
  if (root) {
    std::vector<std::uint8_t> seen(n, 0);
    for (std::int64_t id : all_ids) {
      if (id < 0 || static_cast<std::size_t>(id) >= n || seen[id])
        throw RuntimeError(fmt::format("distributed gather: id {} lost, duplicated or out of 0..{}", id, n - 1));
      seen[id] = 1;
    }
    if (st.particles.id.size() != n) st.particles.resize(n, rotation_);
    st.rotation = rotation_;
    for (std::size_t u = 0; u < n; ++u) st.particles.id[all_ids[u]] = all_ids[u];
    neighbor::PairList& list = st.pairs;
    list.offsets.assign(n + 1, 0);
    for (std::size_t u = 0; u < n; ++u) list.offsets[all_ids[u] + 1] = all_lengths[u];
    std::partial_sum(list.offsets.begin(), list.offsets.end(), list.offsets.begin());
    list.neighbors.resize(list.offsets[n]);
    std::size_t row = 0;
    for (std::size_t u = 0; u < n; ++u) {
      const auto k = static_cast<std::size_t>(all_ids[u]);
      for (std::uint32_t e = list.offsets[k]; e < list.offsets[k + 1]; ++e)
        list.neighbors[e] = static_cast<std::uint32_t>(all_partners[row++]);
    }
    // The pairs numbered as a serial list numbers them; each takes the entry of its lower-id particle's row, which
    // arrive in that particle's order.
    neighbor::link_pairs(list);
    pair_of.reserve(list.pair_count);
    for (std::size_t u = 0; u < n; ++u) {
      const auto k = static_cast<std::size_t>(all_ids[u]);
      for (std::uint32_t e = list.upper[k]; e < list.offsets[k + 1]; ++e) pair_of.push_back(list.slot[e]);
    }
  }
  std::vector<std::int64_t>().swap(all_partners);
  std::vector<std::uint32_t>().swap(all_lengths);
  // One value of each owned particle, value(i), into rank 0's array `to` at the particle's id (sized there if it was
  // freed between outputs: System::release_gathered).
  auto by_id = [&](auto value, auto& to) {
    using T = value_of<decltype(to)>;
    std::vector<T> mine, all;
    mine.reserve(owned.size());
    for (std::size_t i : owned) mine.push_back(value(i));
    parallel::gather(comm_, mine, all, false);
    if (!root) return;
    if (to.size() != n) to.assign(n, T{});
    for (std::size_t u = 0; u < n; ++u) to[all_ids[u]] = all[u];
  };
  Particles::for_each_field([&](const char*, auto f, unsigned roles) {
    if ((roles & Particles::kEvolving) && Particles::present(roles, rotation_))
      by_id([&](std::size_t i) { return (p.*f)[i]; }, st.particles.*f);
  });
  if (root) st.history.assign(st.pairs.pair_count, true, rotation_);
  History::for_each_field([&](const char*, auto f, History::Parity) {
    if ((s.history.*f).empty()) return;
    using T = value_of<decltype(s.history.*f)>;
    std::vector<T> mine, all;
    for (std::size_t i : owned)  // the upper entries: the pair as its lower-id particle sees it, as stored
      for (std::uint32_t k = s.pairs.upper[i]; k < s.pairs.offsets[i + 1]; ++k)
        mine.push_back((s.history.*f)[s.pairs.slot[k]]);
    parallel::gather(comm_, mine, all, false);
    if (root)
      for (std::size_t r = 0; r < all.size(); ++r) (st.history.*f)[pair_of[r]] = all[r];
  });
  std::array<History, kWallCount> walls;  // rank 0: per particle, then the planes' set entries
  for (int w = 0; w < kWallCount; ++w) {
    if (root) walls[w].assign_like(wall_layout_[w], n);
    History::for_each_field([&](const char*, auto f, History::Parity) {
      if (!(wall_layout_[w].*f).empty()) by_id([&](std::size_t i) { return s.walls[w].value(f, i); }, walls[w].*f);
    });
  }
  if (!root) return false;
  for (int w = 0; w < kWallCount; ++w) {
    st.walls[w].assign_layout(wall_layout_[w], rotation_);
    st.walls[w].assign_dense(walls[w]);
  }
  st.copy_counters(s);
  st.piston = s.piston;
  return true;
}

DomainStats RankDomain::stats(const State& s, const PhaseTimes& times) {
  DomainStats d;
  for (std::uint8_t g : s.ghost) (g ? d.ghosts : d.owned) += 1;
  std::int64_t v[3] = {-d.owned, d.owned, d.ghosts};
  comm_.max(v, 3);
  d.min_owned = -v[0];
  d.max_owned = v[1];
  d.max_ghosts = v[2];
  d.phase_max = {times.neighbors, times.forces, times.integration};
  max(d.phase_max.data(), 3);
  d.rebalances = rebalances_;
  d.migrated = migrated_;
  comm_.sum(&d.migrated, 1);
  return d;
}

}  // namespace sedem::parallel
