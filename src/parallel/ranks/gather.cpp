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

// The number of evolving fields of a particle (positions, velocities, forces, build positions: doubles, gathered in
// one array of doubles).
std::size_t evolving_fields(bool rotation) {
  std::size_t k = 0;
  Particles::for_each_field([&](const char*, auto, unsigned roles) {
    k += (roles & Particles::kEvolving) != 0 && Particles::present(roles, rotation);
  });
  return k;
}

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
  const Particles& p = s.particles;
  const std::size_t per = evolving_fields(rotation_);
  // The owned particles' evolving fields, ids, planes' history, row lengths, partners' ids and row history.
  Gathered& m = mine_;
  m.state.clear();
  m.ids.clear();
  m.lengths.clear();
  m.partners.clear();
  m.rows.assign(0, true, rotation_);
  for (int w = 0; w < kWallCount; ++w) m.walls[w].assign_like(wall_layout_[w], 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (s.is_ghost(i)) continue;
    Particles::for_each_field([&](const char*, auto f, unsigned roles) {
      if ((roles & Particles::kEvolving) && Particles::present(roles, rotation_))
        m.state.push_back(static_cast<double>((p.*f)[i]));
    });
    m.ids.push_back(p.id[i]);
    for (int w = 0; w < kWallCount; ++w)
      History::for_each_field([&](const char*, auto f, History::Parity) {
        if (!(wall_layout_[w].*f).empty()) (m.walls[w].*f).push_back(s.walls[w].value(f, i));
      });
    const std::uint32_t begin = s.pairs.offsets[i], end = s.pairs.offsets[i + 1];
    m.lengths.push_back(end - begin);
    for (std::uint32_t k = begin; k < end; ++k) {
      const std::int64_t partner = p.id[s.pairs.neighbors[k]];
      m.partners.push_back(partner);
      // The history of the pairs whose lower id particle i has, as i sees them (rank 0 keeps that side's).
      if (partner < p.id[i]) continue;
      const bool mirrored = s.pairs.lower(i, k);
      History::for_each_field([&](const char*, auto f, History::Parity parity) {
        if (!(s.history.*f).empty())
          (m.rows.*f).push_back(History::seen((s.history.*f)[s.pairs.slot[k]], parity, mirrored));
      });
    }
  }
  Gathered& g = all_;
  parallel::gather(comm_, m.state, g.state, false);
  parallel::gather(comm_, m.ids, g.ids, false);
  parallel::gather(comm_, m.lengths, g.lengths, false);
  parallel::gather(comm_, m.partners, g.partners, false);
  History::for_each_field([&](const char*, auto f, History::Parity) {
    parallel::gather(comm_, m.rows.*f, g.rows.*f, false);
    for (int w = 0; w < kWallCount; ++w)
      if (!(wall_layout_[w].*f).empty()) parallel::gather(comm_, m.walls[w].*f, g.walls[w].*f, false);
  });
  mine_ = Gathered{};  // gathered: nothing of it is kept between outputs
  if (rank_ != 0) return false;

  // Rank 0: the serial state, slot = id.
  const std::size_t n = g.ids.size();
  std::vector<std::uint8_t> seen(n, 0);
  for (std::int64_t id : g.ids) {
    if (id < 0 || static_cast<std::size_t>(id) >= n || seen[id])
      throw RuntimeError(fmt::format("distributed gather: id {} lost, duplicated or out of 0..{}", id, n - 1));
    seen[id] = 1;
  }
  Particles& q = st.particles;
  if (q.size() != n) q.resize(n, rotation_);
  std::array<History, kWallCount> walls;  // per particle, then the planes' set entries
  for (int w = 0; w < kWallCount; ++w) walls[w].assign_like(wall_layout_[w], n);
  st.pairs.offsets.assign(n + 1, 0);
  for (std::size_t u = 0; u < n; ++u) st.pairs.offsets[g.ids[u] + 1] = g.lengths[u];
  std::partial_sum(st.pairs.offsets.begin(), st.pairs.offsets.end(), st.pairs.offsets.begin());
  const std::size_t entries = st.pairs.offsets[n];
  st.pairs.neighbors.resize(entries);
  st.rotation = rotation_;
  // Where the history of particle id k's pairs with higher ids starts in the concatenation (each particle's rows and
  // that history follow in its order).
  std::vector<std::size_t> upper_of(n);
  std::size_t row = 0, upper_row = 0;
  for (std::size_t u = 0; u < n; ++u) {
    const auto k = static_cast<std::size_t>(g.ids[u]);
    const double* v = g.state.data() + per * u;
    Particles::for_each_field([&](const char*, auto f, unsigned roles) {
      if ((roles & Particles::kEvolving) && Particles::present(roles, rotation_))
        (q.*f)[k] = static_cast<value_of<decltype(q.*f)>>(*v++);
    });
    q.id[k] = static_cast<std::int64_t>(k);
    for (int w = 0; w < kWallCount; ++w)
      if (wall_layout_[w].size() > 0) walls[w].copy_entry(k, g.walls[w], u);
    upper_of[k] = upper_row;
    for (std::uint32_t e = st.pairs.offsets[k]; e < st.pairs.offsets[k + 1]; ++e, ++row) {
      st.pairs.neighbors[e] = static_cast<std::uint32_t>(g.partners[row]);
      upper_row += g.partners[row] > static_cast<std::int64_t>(k);
    }
  }
  for (int w = 0; w < kWallCount; ++w) {
    st.walls[w].assign_layout(wall_layout_[w], rotation_);
    st.walls[w].assign_dense(walls[w]);
  }
  // The pairs numbered as a serial list numbers them; each takes the entry of its lower-id particle's row.
  neighbor::link_pairs(st.pairs);
  st.history.assign(st.pairs.pair_count, true, rotation_);
  for (std::size_t k = 0; k < n; ++k)
    for (std::uint32_t e = st.pairs.upper[k]; e < st.pairs.offsets[k + 1]; ++e)
      st.history.copy_entry(st.pairs.slot[e], g.rows, upper_of[k] + (e - st.pairs.upper[k]));
  all_ = Gathered{};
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
