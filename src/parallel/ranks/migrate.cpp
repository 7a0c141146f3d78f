// Migration and ghosts at list builds, the pair history carried by global id, and the per-step ghost update. Every
// array moves through its module's field list: Particles::for_each_field and ContactHistory::for_each_field.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <type_traits>

#include <fmt/format.h>

#include "core/error.hpp"
#include "parallel/ranks/domain.hpp"

namespace sedem::parallel {

using History = physics::ContactHistory;
using Walls = std::array<History, kWallCount>;                 // per particle
using Planes = std::array<physics::PlaneHistory, kWallCount>;  // per near particle

namespace {

template <class V>
using value_of = typename std::remove_reference_t<V>::value_type;

// One particle's fields whose roles include `roles` (all fields with roles 0), appended to a stream or to `to`; the
// rotation fields only in a rotating run (`rotation`).
void put_particle(Packer& b, const Particles& p, std::size_t i, unsigned roles, bool rotation) {
  Particles::for_each_field([&](const char*, auto f, unsigned r) {
    if ((r & roles) == roles && Particles::present(r, rotation)) b.put((p.*f)[i]);
  });
}
void get_particle(Reader& in, Particles& to, unsigned roles, bool rotation) {  // fields not in the record are 0
  Particles::for_each_field([&](const char*, auto f, unsigned r) {
    using T = value_of<decltype(to.*f)>;
    if (Particles::present(r, rotation)) (to.*f).push_back((r & roles) == roles ? in.get<T>() : T{});
  });
}
void push_particle(Particles& to, const Particles& from, std::size_t i, bool rotation) {
  Particles::for_each_field([&](const char*, auto f, unsigned r) {
    if (Particles::present(r, rotation)) (to.*f).push_back((from.*f)[i]);
  });
}

// Plane history of one particle: every field present in `layout` (0 where the particle has no entry).
void put_walls(Packer& b, const Walls& layout, const Planes& walls, std::size_t i) {
  for (int w = 0; w < kWallCount; ++w)
    History::for_each_field([&](const char*, auto f, History::Parity) {
      if (!(layout[w].*f).empty()) b.put(walls[w].value(f, i));
    });
}
void get_walls(Reader& in, const Walls& layout, Walls& to) {
  for (int w = 0; w < kWallCount; ++w)
    History::for_each_field([&](const char*, auto f, History::Parity) {
      if (!(layout[w].*f).empty()) (to[w].*f).push_back(in.get<value_of<decltype(to[w].*f)>>());
    });
}
void push_walls(const Walls& layout, Walls& to, const Planes& from, std::size_t i) {
  for (int w = 0; w < kWallCount; ++w)
    History::for_each_field([&](const char*, auto f, History::Parity) {
      if (!(layout[w].*f).empty()) (to[w].*f).push_back(from[w].value(f, i));
    });
}
// Pair s of `from` as one of its particles sees it (`mirrored`: the higher-id one), the fields present in `from`.
void push_entry(History& to, const History& from, std::size_t s, bool mirrored) {
  History::for_each_field([&](const char*, auto f, History::Parity parity) {
    if (!(from.*f).empty()) (to.*f).push_back(History::seen((from.*f)[s], parity, mirrored));
  });
}

}  // namespace

void RankDomain::attach(State& s, const Box& box, double halo, const State* whole) {
  const State& from = whole ? *whole : s;
  const Particles& p = from.particles;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i)
    if (p.id[i] != static_cast<std::int64_t>(i))
      throw RuntimeError(
          fmt::format("distributed run: particle slot {} holds id {}; expected ids 0..N-1 in order", i, p.id[i]));
  width_ = box.width;
  periodic_ = box.periodic;
  halo_ = halo;
  rotation_ = from.rotation;
  for (int w = 0; w < kWallCount; ++w)
    wall_layout_[w].assign(from.walls[w].present ? 1 : 0, from.walls[w].spring, from.walls[w].rotation);
  // Every rank holds (or reads) everything: each takes a block of ids, then the ordinary migration sends particles to
  // the owners of their regions.
  const std::size_t first = n * static_cast<std::size_t>(rank_) / static_cast<std::size_t>(size_),
                    last = n * static_cast<std::size_t>(rank_ + 1) / static_cast<std::size_t>(size_);
  std::vector<std::uint8_t> block(n, 1);
  std::fill(block.begin() + static_cast<std::ptrdiff_t>(first), block.begin() + static_cast<std::ptrdiff_t>(last), 0);
  build_tree(from, block);
  migrate(from, block, s, false);
  migrated_ = 0;  // the hand-over from id blocks to regions is not a migration
}

void RankDomain::migrate(const State& s, const std::vector<std::uint8_t>& ghost, State& to, bool rebalance) {
  const Particles& p = s.particles;
  const std::size_t n = p.size();
  auto owned = [&](std::size_t i) { return ghost.empty() || !ghost[i]; };
  auto destination = [&](std::size_t i) {
    const double x = p.x_built[i], y = p.y_built[i], z = p.z_built[i];
    return std::isfinite(x) && std::isfinite(y) && std::isfinite(z) ? owner(x, y, z) : rank_;
  };
  std::vector<int> dest(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (owned(i)) dest[i] = destination(i);
  if (rebalance) {  // rebalance when the new owned counts are too uneven
    std::vector<std::int64_t> counts(size_, 0);
    for (std::size_t i = 0; i < n; ++i)
      if (dest[i] >= 0) ++counts[dest[i]];
    comm_.sum(counts.data(), counts.size());
    const double mean = static_cast<double>(std::accumulate(counts.begin(), counts.end(), std::int64_t{0})) / size_;
    const double largest = static_cast<double>(*std::max_element(counts.begin(), counts.end()));
    if (mean > 0 && largest > imbalance_ * mean) {
      build_tree(s, ghost);
      for (std::size_t i = 0; i < n; ++i)
        if (owned(i)) dest[i] = destination(i);
    }
  }

  // Migration: particles that left this rank's region go to their new owners with their plane and pair history.
  Particles mine;
  Walls mine_walls;
  carried_a_.clear();
  carried_b_.clear();
  carried_.assign(0, true, rotation_);
  const std::vector<std::uint32_t>& offsets = s.pairs.offsets;
  const std::vector<std::uint32_t>& slot = s.pairs.slot;
  std::vector<Packer> packers(size_);
  for (std::size_t i = 0; i < n; ++i) {
    if (dest[i] < 0) continue;
    if (dest[i] == rank_) {
      push_particle(mine, p, i, rotation_);
      push_walls(wall_layout_, mine_walls, s.walls, i);
      for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k)
        if (s.history.is_set(slot[k])) {
          carried_a_.push_back(p.id[i]);
          carried_b_.push_back(p.id[s.pairs.neighbors[k]]);
          push_entry(carried_, s.history, slot[k], s.pairs.lower(i, k));
        }
      continue;
    }
    Packer& b = packers[dest[i]];
    put_particle(b, p, i, 0, rotation_);
    put_walls(b, wall_layout_, s.walls, i);
    std::uint32_t rows = 0;
    for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) rows += s.history.is_set(slot[k]);
    b.put(rows);
    for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
      if (!s.history.is_set(slot[k])) continue;
      b.put(p.id[s.pairs.neighbors[k]]);
      const bool mirrored = s.pairs.lower(i, k);  // each record: the pair as particle i sees it
      History::for_each_field([&](const char* name, auto f, History::Parity parity) {
        if (rotation_ || !History::rotation_field(name))
          b.put(History::seen((s.history.*f)[slot[k]], parity, mirrored));
      });
    }
    ++migrated_;
  }
  std::vector<std::vector<char>> out(size_);
  for (int r = 0; r < size_; ++r) out[r] = std::move(packers[r].bytes);
  std::vector<std::size_t> at;
  const std::vector<char> arrived = comm_.exchange(out, at);
  {
    Reader in(arrived.data(), arrived.data() + arrived.size());
    while (!in.done()) {
      get_particle(in, mine, 0, rotation_);
      get_walls(in, wall_layout_, mine_walls);
      const auto rows = in.get<std::uint32_t>();
      for (std::uint32_t k = 0; k < rows; ++k) {
        carried_a_.push_back(mine.id.back());
        carried_b_.push_back(in.get<std::int64_t>());
        History::for_each_field([&](const char* name, auto f, History::Parity) {
          if (rotation_ || !History::rotation_field(name))
            (carried_.*f).push_back(in.get<value_of<decltype(carried_.*f)>>());
        });
      }
    }
  }
  carried_order_.resize(carried_a_.size());
  std::iota(carried_order_.begin(), carried_order_.end(), 0u);
  std::sort(carried_order_.begin(), carried_order_.end(), [&](std::uint32_t u, std::uint32_t v) {
    return carried_a_[u] != carried_a_[v] ? carried_a_[u] < carried_a_[v] : carried_b_[u] < carried_b_[v];
  });

  // Ghosts: every owned particle within the halo of another rank's region is copied there.
  const std::size_t owned_count = mine.size();
  std::vector<std::vector<std::uint32_t>> sent(size_);  // owned index in `mine`, per destination
  std::vector<int> near;
  for (auto& b : packers) b.bytes.clear();
  for (std::size_t k = 0; k < owned_count; ++k) {
    ranks_near(mine.x_built[k], mine.y_built[k], mine.z_built[k], near);
    for (int r : near) {
      put_particle(packers[r], mine, k, Particles::kGhost, rotation_);
      sent[r].push_back(static_cast<std::uint32_t>(k));
    }
  }
  for (int r = 0; r < size_; ++r) out[r] = std::move(packers[r].bytes);
  const std::vector<char> ghosts_in = comm_.exchange(out, at);
  std::vector<int> ghost_source;
  for (int r = 0; r < size_; ++r) {
    Reader in(ghosts_in.data() + at[r], ghosts_in.data() + at[r + 1]);
    while (!in.done()) {
      get_particle(in, mine, Particles::kGhost, rotation_);
      ghost_source.push_back(r);
    }
  }

  // The new local set: owned and ghosts together, sorted by id (the serial order).
  const std::size_t m = mine.size();
  std::vector<std::uint32_t> order(m);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t u, std::uint32_t v) { return mine.id[u] < mine.id[v]; });
  std::vector<std::uint32_t> slot_of(m);
  for (std::size_t k = 0; k < m; ++k) slot_of[order[k]] = static_cast<std::uint32_t>(k);
  Particles q;
  q.resize(m, rotation_);
  to.ghost.assign(m, 0);
  for (std::size_t k = 0; k < m; ++k) {
    const std::uint32_t u = order[k];
    Particles::for_each_field([&](const char*, auto f, unsigned r) {
      if (Particles::present(r, rotation_)) (q.*f)[k] = (mine.*f)[u];
    });
    to.ghost[k] = u >= owned_count;
  }
  for (int w = 0; w < kWallCount; ++w) {  // the set entries; the System's refresh adds the other near particles
    History per_particle;
    per_particle.assign_like(wall_layout_[w], m);
    if (wall_layout_[w].size() > 0)
      for (std::size_t u = 0; u < owned_count; ++u) per_particle.copy_entry(slot_of[u], mine_walls[w], u);
    to.walls[w].assign_layout(wall_layout_[w], rotation_);
    to.walls[w].assign_dense(per_particle);
  }
  to.particles = std::move(q);
  for (int r = 0; r < size_; ++r) {
    send_[r].clear();
    recv_[r].clear();
    for (std::uint32_t u : sent[r]) send_[r].push_back(slot_of[u]);
  }
  for (std::size_t g = 0; g < ghost_source.size(); ++g) recv_[ghost_source[g]].push_back(slot_of[owned_count + g]);
}

void RankDomain::fill_history(State& s) {
  // Each pair with an owned particle from the carried records (as that particle saw the pair); a pair of two ghosts
  // is never evaluated here.
  const neighbor::PairList& list = s.pairs;
  const Particles& lp = s.particles;
  const std::size_t m = lp.size();
  const auto& order = carried_order_;
  for (std::size_t i = 0; i < m; ++i) {
    if (s.is_ghost(i)) continue;
    auto it = std::lower_bound(order.begin(), order.end(), lp.id[i],
                               [&](std::uint32_t u, std::int64_t a) { return carried_a_[u] < a; });
    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1] && it != order.end() && carried_a_[*it] == lp.id[i];
         ++k) {
      const std::int64_t b = lp.id[list.neighbors[k]];
      while (it != order.end() && carried_a_[*it] == lp.id[i] && carried_b_[*it] < b) ++it;
      if (it != order.end() && carried_a_[*it] == lp.id[i] && carried_b_[*it] == b)
        s.history.copy_entry(list.slot[k], carried_, *it, list.lower(i, k));
    }
  }
  // The records served: none stays between builds (they were about as large as the pair history itself).
  std::vector<std::int64_t>().swap(carried_a_);
  std::vector<std::int64_t>().swap(carried_b_);
  std::vector<std::uint32_t>().swap(carried_order_);
  carried_ = History{};
}

double RankDomain::shift_and_ghosts(Particles& p, double max_shift2) {
  // The fields that change every step (positions and velocities), per particle in the send and receive lists.
  std::size_t per = 0;
  Particles::for_each_field([&](const char*, auto, unsigned r) {
    if ((r & Particles::kMoving) && Particles::present(r, rotation_)) ++per;  // positions, velocities, spins: doubles
  });
  std::vector<std::size_t>& send_at = send_at_;  // members: nothing is allocated per step
  std::vector<std::size_t>& recv_at = recv_at_;
  send_at.assign(size_ + 1, 0);
  recv_at.assign(size_ + 1, 0);
  for (int r = 0; r < size_; ++r) {
    send_at[r + 1] = send_at[r] + per * send_[r].size();
    recv_at[r + 1] = recv_at[r] + per * recv_[r].size();
  }
  send_buffer_.resize(send_at[size_]);
  recv_buffer_.resize(recv_at[size_]);
  for (int r = 0; r < size_; ++r) {
    double* b = send_buffer_.data() + send_at[r];
    for (std::uint32_t i : send_[r])
      Particles::for_each_field([&](const char*, auto f, unsigned roles) {
        if ((roles & Particles::kMoving) && Particles::present(roles, rotation_)) *b++ = static_cast<double>((p.*f)[i]);
      });
  }
  comm_.exchange_doubles(send_buffer_.data(), send_at.data(), recv_buffer_.data(), recv_at.data(), &max_shift2);
  for (int r = 0; r < size_; ++r) {
    const double* b = recv_buffer_.data() + recv_at[r];
    for (std::uint32_t i : recv_[r])
      Particles::for_each_field([&](const char*, auto f, unsigned roles) {
        if ((roles & Particles::kMoving) && Particles::present(roles, rotation_))
          (p.*f)[i] = static_cast<value_of<decltype(p.*f)>>(*b++);
      });
  }
  return max_shift2;
}

}  // namespace sedem::parallel
