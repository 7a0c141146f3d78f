// Recursive coordinate bisection, migration and ghosts at list builds, the per-step ghost update, and the
// reductions in global-id order (see domain.hpp).
#include "parallel/mpi/domain.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numeric>
#include <type_traits>

#include <fmt/format.h>

#include "core/error.hpp"

namespace sedem::parallel {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The per-particle doubles a migrating particle carries, and those a ghost needs (its force is not used).
using Field = std::vector<double> Particles::*;
constexpr std::array<Field, 12> kOwnedFields = {&Particles::x,  &Particles::y,      &Particles::z,    &Particles::vx,
                                                &Particles::vy, &Particles::vz,     &Particles::fx,   &Particles::fy,
                                                &Particles::fz, &Particles::radius, &Particles::mass, &Particles::inv_mass};
constexpr std::array<Field, 9> kGhostFields = {&Particles::x,  &Particles::y,      &Particles::z,
                                               &Particles::vx, &Particles::vy,     &Particles::vz,
                                               &Particles::radius, &Particles::mass, &Particles::inv_mass};

// Byte streams of mixed records for the irregular exchanges at list builds (migration, ghosts).
class Packer {
 public:
  template <class T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  std::vector<char> bytes;
};

class Reader {
 public:
  Reader(const char* begin, const char* end) : p_(begin), end_(end) {}
  template <class T>
  T get() {
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  bool done() const { return p_ >= end_; }

 private:
  const char* p_;
  const char* end_;
};

void check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw RuntimeError(fmt::format("MPI error {} in {}", code, what));
}

int to_int(std::size_t n, const char* what) {
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw RuntimeError(fmt::format("MPI message of {} items in {} exceeds the 2^31 items of one MPI call (too many "
                                   "particles for one rank or for the gathers to rank 0)",
                                   n, what));
  return static_cast<int>(n);
}

// Every rank's `mine`, concatenated in rank order, on every rank.
std::vector<double> gather_to_all(MPI_Comm comm, int size, const std::vector<double>& mine, const char* what) {
  int count = to_int(mine.size(), what);
  std::vector<int> counts(size), displs(size + 1, 0);
  check(MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm), "MPI_Allgather");
  for (int r = 0; r < size; ++r) displs[r + 1] = displs[r] + counts[r];
  std::vector<double> all(static_cast<std::size_t>(displs[size]));
  check(MPI_Allgatherv(mine.data(), count, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, comm),
        "MPI_Allgatherv");
  return all;
}

// Sends out[r] to rank r and returns what every rank sent here, concatenated in rank order, with the byte offsets of
// each source (offsets[r] .. offsets[r + 1]).
std::vector<char> exchange(MPI_Comm comm, const std::vector<std::vector<char>>& out, std::vector<int>& offsets) {
  const int size = static_cast<int>(out.size());
  std::vector<int> send_counts(size), recv_counts(size), send_displs(size + 1, 0);
  for (int r = 0; r < size; ++r) send_counts[r] = to_int(out[r].size(), "an exchange");
  check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm), "MPI_Alltoall");
  offsets.assign(size + 1, 0);
  for (int r = 0; r < size; ++r) {
    send_displs[r + 1] = send_displs[r] + send_counts[r];
    offsets[r + 1] = offsets[r] + recv_counts[r];
  }
  std::vector<char> flat(static_cast<std::size_t>(send_displs[size]));
  for (int r = 0; r < size; ++r) std::copy(out[r].begin(), out[r].end(), flat.begin() + send_displs[r]);
  std::vector<char> in(static_cast<std::size_t>(offsets[size]));
  check(MPI_Alltoallv(flat.data(), send_counts.data(), send_displs.data(), MPI_BYTE, in.data(), recv_counts.data(),
                      offsets.data(), MPI_BYTE, comm),
        "MPI_Alltoallv");
  return in;
}

// Everything a rank keeps of its owned particles across a build, and the ghosts it receives.
struct Staged {
  Particles p;
  std::vector<double> xb, yb, zb;
  std::array<WallHistory, kWallCount> walls;
  std::size_t size() const { return p.size(); }
};

// Contact history of one pair as seen from particle a (the row of a), keyed by global ids.
struct HistoryRecord {
  std::int64_t a = 0, b = 0;
  double xi_x = 0, xi_y = 0, xi_z = 0;
  std::uint8_t unloading = 0;
};

void push_particle(Staged& st, const Particles& p, std::size_t i, double xb, double yb, double zb) {
  for (auto f : kOwnedFields)
    (st.p.*f).push_back((p.*f)[i]);
  st.p.id.push_back(p.id[i]);
  st.p.species.push_back(p.species[i]);
  st.xb.push_back(xb);
  st.yb.push_back(yb);
  st.zb.push_back(zb);
}

// One particle's record: `fields`, its build position, id and species.
template <std::size_t K>
void put_particle(Packer& b, const std::array<Field, K>& fields, const Particles& p, std::size_t i, double xb,
                  double yb, double zb) {
  for (Field f : fields) b.put((p.*f)[i]);
  b.put(xb);
  b.put(yb);
  b.put(zb);
  b.put(p.id[i]);
  b.put(p.species[i]);
}

// Reads one record written by put_particle into `st` (fields not in the record are 0); `one` is scratch.
template <std::size_t K>
void get_particle(Reader& in, const std::array<Field, K>& fields, Particles& one, Staged& st) {
  one.resize(1);
  for (Field f : fields) (one.*f)[0] = in.get<double>();
  const double xb = in.get<double>(), yb = in.get<double>(), zb = in.get<double>();
  one.id[0] = in.get<std::int64_t>();
  one.species[0] = in.get<std::int32_t>();
  push_particle(st, one, 0, xb, yb, zb);
}

}  // namespace

bool launched_with_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"}) {
    const char* s = std::getenv(v);
    if (s && std::atoi(s) > 0) return true;
  }
  return false;
}

MpiDomain::MpiDomain(MPI_Comm comm, double imbalance) : comm_(comm), imbalance_(imbalance) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  send_.resize(size_);
  recv_.resize(size_);
}

void MpiDomain::max(double* values, int count) {
  check(MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_DOUBLE, MPI_MAX, comm_), "MPI_Allreduce");
}

void MpiDomain::step_maxima(double* values, int count) {
  constexpr int kBits = 8, kMost = 8;  // one slot per control flag: the maximum of 0/1 is their OR
  if (count > kMost) throw RuntimeError("MpiDomain::step_maxima: too many values");
  std::array<double, kMost + kBits> all{};
  std::copy(values, values + count, all.begin());
  for (int b = 0; b < kBits; ++b) all[count + b] = (control_ >> b) & 1 ? 1.0 : 0.0;
  max(all.data(), count + kBits);
  std::copy(all.begin(), all.begin() + count, values);
  control_ = 0;
  for (int b = 0; b < kBits; ++b) control_ |= all[count + b] > 0 ? 1 << b : 0;
}

int MpiDomain::owner(double x, double y, double z) const {
  const double c[3] = {x, y, z};
  int k = 0;
  while (tree_[k].axis >= 0) k = c[tree_[k].axis] < tree_[k].cut ? tree_[k].left : tree_[k].right;
  return tree_[k].first;
}

void MpiDomain::ranks_near(double x, double y, double z, std::vector<int>& out) const {
  out.clear();
  const double c[3] = {x, y, z};
  auto gap = [](double v, double lo, double hi) { return v < lo ? lo - v : (v > hi ? v - hi : 0.0); };
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const RcbNode& node = tree_[stack[--top]];
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      double g = gap(c[a], node.lo[a], node.hi[a]);
      if (a < 2 && periodic_) g = std::min({g, gap(c[a] - width_, node.lo[a], node.hi[a]),
                                            gap(c[a] + width_, node.lo[a], node.hi[a])});
      d2 += g * g;
    }
    if (d2 > halo_ * halo_) continue;
    if (node.axis < 0) {
      if (node.first != rank_) out.push_back(node.first);
      continue;
    }
    stack[top++] = node.left;
    stack[top++] = node.right;
  }
  std::sort(out.begin(), out.end());
}

void MpiDomain::build_tree(const System& s) {
  const Particles& p = s.p_;
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < p.size(); ++i)
    if ((s.ghost_.empty() || !s.ghost_[i]) && std::isfinite(s.x_built_[i]) && std::isfinite(s.y_built_[i]) &&
        std::isfinite(s.z_built_[i]))
      mine.push_back(i);
  auto coord = [&](std::size_t i, int a) { return a == 0 ? s.x_built_[i] : (a == 1 ? s.y_built_[i] : s.z_built_[i]); };
  // Extent of the particles: the search interval of the cuts (regions themselves extend to the domain's bounds).
  std::array<double, 6> ext;
  ext.fill(-kInf);
  for (std::size_t i : mine)
    for (int a = 0; a < 3; ++a) {
      ext[a] = std::max(ext[a], -coord(i, a));
      ext[3 + a] = std::max(ext[3 + a], coord(i, a));
    }
  max(ext.data(), 6);

  tree_.clear();
  RcbNode root;
  const double lateral_lo = periodic_ ? 0.0 : -kInf, lateral_hi = periodic_ ? width_ : kInf;
  root.lo = {lateral_lo, lateral_lo, -kInf};
  root.hi = {lateral_hi, lateral_hi, kInf};
  root.first = 0;
  root.ranks = size_;
  tree_.push_back(root);
  std::vector<int> node_of(mine.size(), 0);
  std::vector<int> level{0};
  while (true) {
    std::vector<int> split;
    for (int k : level)
      if (tree_[k].ranks > 1) split.push_back(k);
    if (split.empty()) break;
    const std::size_t m = split.size();
    std::vector<int> slot(tree_.size(), -1);
    for (std::size_t q = 0; q < m; ++q) slot[split[q]] = static_cast<int>(q);
    // The longest extent of the particles inside the box is cut.
    std::vector<int> axis(m, 2);
    std::vector<double> a(m), b(m);
    for (std::size_t q = 0; q < m; ++q) {
      const RcbNode& node = tree_[split[q]];
      double best = -1;
      for (int ax : {2, 0, 1}) {
        const double lo = std::max(node.lo[ax], -ext[ax]), hi = std::min(node.hi[ax], ext[3 + ax]);
        if (hi - lo > best) {
          best = hi - lo;
          axis[q] = ax;
          a[q] = lo;
          b[q] = hi;
        }
      }
      if (!(best > 0)) b[q] = a[q] = std::isfinite(a[q]) ? a[q] : 0.0;
    }
    std::vector<std::int64_t> total(m, 0), below(m);
    for (std::size_t k = 0; k < mine.size(); ++k)  // particles in finished leaves (slot -1) are done
      if (slot[node_of[k]] >= 0) ++total[slot[node_of[k]]];
    check(MPI_Allreduce(MPI_IN_PLACE, total.data(), static_cast<int>(m), MPI_INT64_T, MPI_SUM, comm_), "MPI_Allreduce");
    std::vector<std::int64_t> target(m);
    for (std::size_t q = 0; q < m; ++q) {
      const RcbNode& node = tree_[split[q]];
      target[q] = total[q] * (node.ranks / 2) / node.ranks;
    }
    // Bisection on the cut: the smallest cut (to ~1e-18 of the extent) with at least `target` particles below.
    for (int iteration = 0; iteration < 64; ++iteration) {
      std::vector<double> mid(m);
      for (std::size_t q = 0; q < m; ++q) mid[q] = 0.5 * (a[q] + b[q]);
      std::fill(below.begin(), below.end(), 0);
      for (std::size_t k = 0; k < mine.size(); ++k) {
        const int q = slot[node_of[k]];
        if (q >= 0) below[q] += coord(mine[k], axis[q]) < mid[q];
      }
      check(MPI_Allreduce(MPI_IN_PLACE, below.data(), static_cast<int>(m), MPI_INT64_T, MPI_SUM, comm_),
            "MPI_Allreduce");
      for (std::size_t q = 0; q < m; ++q) (below[q] < target[q] ? a[q] : b[q]) = mid[q];
    }
    std::vector<int> next;
    for (std::size_t q = 0; q < m; ++q) {
      const int k = split[q];
      RcbNode left = tree_[k], right = tree_[k];
      left.axis = right.axis = -1;
      left.hi[axis[q]] = right.lo[axis[q]] = b[q];
      left.ranks = tree_[k].ranks / 2;
      right.first = tree_[k].first + left.ranks;
      right.ranks = tree_[k].ranks - left.ranks;
      tree_[k].axis = axis[q];
      tree_[k].cut = b[q];
      tree_[k].left = static_cast<int>(tree_.size());
      tree_.push_back(left);
      tree_[k].right = static_cast<int>(tree_.size());
      tree_.push_back(right);
      next.push_back(tree_[k].left);
      next.push_back(tree_[k].right);
    }
    for (std::size_t k = 0; k < mine.size(); ++k) {
      const RcbNode& node = tree_[node_of[k]];
      if (node.axis >= 0) node_of[k] = coord(mine[k], node.axis) < node.cut ? node.left : node.right;
    }
    for (int k : level)
      if (tree_[k].ranks == 1) next.push_back(k);
    level = std::move(next);
  }
  ++rebalances_;
}

void MpiDomain::attach(System& s) {
  const std::size_t n = s.p_.size();
  for (std::size_t i = 0; i < n; ++i)
    if (s.p_.id[i] != static_cast<std::int64_t>(i))
      throw RuntimeError(fmt::format("distributed run: particle slot {} holds id {}; expected ids 0..N-1 in order", i,
                                     s.p_.id[i]));
  if (!s.external_fx.empty()) throw RuntimeError("distributed run: external forces are a serial test hook");
  width_ = s.box_.width;
  periodic_ = s.box_.periodic;
  halo_ = 2 * s.max_radius_ + s.skin_;  // the largest pair cutoff r_i + r_j + skin
  s.domain_ = this;
  // Every rank holds everything: each takes a block of ids, then the ordinary migration sends particles to the
  // owners of their regions.
  const std::size_t first = n * static_cast<std::size_t>(rank_) / static_cast<std::size_t>(size_),
                    last = n * static_cast<std::size_t>(rank_ + 1) / static_cast<std::size_t>(size_);
  s.ghost_.assign(n, 1);
  std::fill(s.ghost_.begin() + static_cast<std::ptrdiff_t>(first), s.ghost_.begin() + static_cast<std::ptrdiff_t>(last), 0);
  build_tree(s);
  redistribute(s, false);
  migrated_ = 0;  // the hand-over from id blocks to regions is not a migration
}

void MpiDomain::rebuild(System& s) { redistribute(s, true); }

void MpiDomain::redistribute(System& s, bool count_build) {
  const Particles& p = s.p_;
  const std::size_t n = p.size();
  auto owned = [&](std::size_t i) { return s.ghost_.empty() || !s.ghost_[i]; };
  auto destination = [&](std::size_t i) {
    const double x = s.x_built_[i], y = s.y_built_[i], z = s.z_built_[i];
    return std::isfinite(x) && std::isfinite(y) && std::isfinite(z) ? owner(x, y, z) : rank_;
  };
  std::vector<int> dest(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (owned(i)) dest[i] = destination(i);
  if (count_build) {  // rebalance when the new owned counts are too uneven
    std::vector<std::int64_t> counts(size_, 0);
    for (std::size_t i = 0; i < n; ++i)
      if (dest[i] >= 0) ++counts[dest[i]];
    check(MPI_Allreduce(MPI_IN_PLACE, counts.data(), size_, MPI_INT64_T, MPI_SUM, comm_), "MPI_Allreduce");
    const double mean = static_cast<double>(std::accumulate(counts.begin(), counts.end(), std::int64_t{0})) / size_;
    const double largest = static_cast<double>(*std::max_element(counts.begin(), counts.end()));
    if (mean > 0 && largest > imbalance_ * mean) {
      build_tree(s);
      for (std::size_t i = 0; i < n; ++i)
        if (owned(i)) dest[i] = destination(i);
    }
  }

  // Active planes and which of them keep tangential springs.
  std::vector<int> planes;
  for (int w = 0; w < kWallCount; ++w)
    if (!s.walls_[w].unloading.empty()) planes.push_back(w);
  auto spring = [&](int w) { return !s.walls_[w].xi_x.empty(); };

  // Migration: particles that left this rank's region go to their new owners with their wall and pair history.
  Staged mine;
  std::vector<HistoryRecord> history;
  auto row_history = [&](std::size_t i, auto&& visit) {
    for (std::uint32_t k = s.pairs_.offsets[i]; k < s.pairs_.offsets[i + 1]; ++k)
      if (s.pairs_.unloading[k] || s.pairs_.xi_x[k] != 0 || s.pairs_.xi_y[k] != 0 || s.pairs_.xi_z[k] != 0)
        visit(HistoryRecord{p.id[i], p.id[s.pairs_.neighbors[k]], s.pairs_.xi_x[k], s.pairs_.xi_y[k], s.pairs_.xi_z[k],
                            s.pairs_.unloading[k]});
  };
  std::vector<std::vector<char>> out(size_);
  std::vector<Packer> packers(size_);
  for (std::size_t i = 0; i < n; ++i) {
    if (dest[i] < 0) continue;
    if (dest[i] == rank_) {
      push_particle(mine, p, i, s.x_built_[i], s.y_built_[i], s.z_built_[i]);
      for (int w : planes) {
        mine.walls[w].unloading.push_back(s.walls_[w].unloading[i]);
        if (spring(w)) {
          mine.walls[w].xi_x.push_back(s.walls_[w].xi_x[i]);
          mine.walls[w].xi_y.push_back(s.walls_[w].xi_y[i]);
          mine.walls[w].xi_z.push_back(s.walls_[w].xi_z[i]);
        }
      }
      row_history(i, [&](const HistoryRecord& h) { history.push_back(h); });
      continue;
    }
    Packer& b = packers[dest[i]];
    put_particle(b, kOwnedFields, p, i, s.x_built_[i], s.y_built_[i], s.z_built_[i]);
    for (int w : planes) {
      b.put(s.walls_[w].unloading[i]);
      if (spring(w)) {
        b.put(s.walls_[w].xi_x[i]);
        b.put(s.walls_[w].xi_y[i]);
        b.put(s.walls_[w].xi_z[i]);
      }
    }
    std::vector<HistoryRecord> rows;
    row_history(i, [&](const HistoryRecord& h) { rows.push_back(h); });
    b.put(static_cast<std::uint32_t>(rows.size()));
    for (const HistoryRecord& h : rows) {
      b.put(h.b);
      b.put(h.xi_x);
      b.put(h.xi_y);
      b.put(h.xi_z);
      b.put(h.unloading);
    }
    ++migrated_;
  }
  for (int r = 0; r < size_; ++r) out[r] = std::move(packers[r].bytes);
  std::vector<int> offsets;
  const std::vector<char> arrived = exchange(comm_, out, offsets);
  {
    Reader in(arrived.data(), arrived.data() + arrived.size());
    Particles one;
    while (!in.done()) {
      get_particle(in, kOwnedFields, one, mine);
      for (int w : planes) {
        mine.walls[w].unloading.push_back(in.get<std::uint8_t>());
        if (spring(w)) {
          mine.walls[w].xi_x.push_back(in.get<double>());
          mine.walls[w].xi_y.push_back(in.get<double>());
          mine.walls[w].xi_z.push_back(in.get<double>());
        }
      }
      const auto rows = in.get<std::uint32_t>();
      for (std::uint32_t k = 0; k < rows; ++k) {
        HistoryRecord h;
        h.a = one.id[0];
        h.b = in.get<std::int64_t>();
        h.xi_x = in.get<double>();
        h.xi_y = in.get<double>();
        h.xi_z = in.get<double>();
        h.unloading = in.get<std::uint8_t>();
        history.push_back(h);
      }
    }
  }
  std::sort(history.begin(), history.end(),
            [](const HistoryRecord& u, const HistoryRecord& v) { return u.a != v.a ? u.a < v.a : u.b < v.b; });

  // Ghosts: every owned particle within the halo of another rank's region is copied there.
  const std::size_t owned_count = mine.size();
  std::vector<std::vector<std::uint32_t>> sent(size_);  // staged owned index, per destination
  std::vector<int> near;
  for (auto& b : packers) b.bytes.clear();
  for (std::size_t k = 0; k < owned_count; ++k) {
    ranks_near(mine.xb[k], mine.yb[k], mine.zb[k], near);
    for (int r : near) {
      put_particle(packers[r], kGhostFields, mine.p, k, mine.xb[k], mine.yb[k], mine.zb[k]);
      sent[r].push_back(static_cast<std::uint32_t>(k));
    }
  }
  for (int r = 0; r < size_; ++r) out[r] = std::move(packers[r].bytes);
  const std::vector<char> ghosts_in = exchange(comm_, out, offsets);
  std::vector<int> ghost_source;
  {
    Particles one;
    for (int r = 0; r < size_; ++r) {
      Reader in(ghosts_in.data() + offsets[r], ghosts_in.data() + offsets[r + 1]);
      while (!in.done()) {
        get_particle(in, kGhostFields, one, mine);
        ghost_source.push_back(r);
      }
    }
  }

  // The new local set: owned and ghosts together, sorted by id (the serial order).
  const std::size_t m = mine.size();
  std::vector<std::uint32_t> order(m);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t u, std::uint32_t v) { return mine.p.id[u] < mine.p.id[v]; });
  std::vector<std::uint32_t> slot_of(m);
  for (std::size_t k = 0; k < m; ++k) slot_of[order[k]] = static_cast<std::uint32_t>(k);
  Particles q;
  q.resize(m);
  s.ghost_.assign(m, 0);
  s.x_built_.resize(m);
  s.y_built_.resize(m);
  s.z_built_.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    const std::uint32_t u = order[k];
    for (auto f : kOwnedFields)
      (q.*f)[k] = (mine.p.*f)[u];
    q.id[k] = mine.p.id[u];
    q.species[k] = mine.p.species[u];
    s.x_built_[k] = mine.xb[u];
    s.y_built_[k] = mine.yb[u];
    s.z_built_[k] = mine.zb[u];
    s.ghost_[k] = u >= owned_count;
  }
  for (int w : planes) {
    WallHistory& h = s.walls_[w];
    h.unloading.assign(m, 0);
    if (spring(w)) {
      h.xi_x.assign(m, 0.0);
      h.xi_y.assign(m, 0.0);
      h.xi_z.assign(m, 0.0);
    }
    for (std::size_t u = 0; u < owned_count; ++u) {
      const std::uint32_t k = slot_of[u];
      h.unloading[k] = mine.walls[w].unloading[u];
      if (spring(w)) {
        h.xi_x[k] = mine.walls[w].xi_x[u];
        h.xi_y[k] = mine.walls[w].xi_y[u];
        h.xi_z[k] = mine.walls[w].xi_z[u];
      }
    }
  }
  if (!s.piston_force_.empty() || s.wall_active_[kPiston]) {
    s.piston_force_.assign(m, 0.0);
    s.piston_stiffness_.assign(m, 0.0);
  }
  s.p_ = std::move(q);
  for (int r = 0; r < size_; ++r) {
    send_[r].clear();
    recv_[r].clear();
    for (std::uint32_t u : sent[r]) send_[r].push_back(slot_of[u]);
  }
  for (std::size_t g = 0; g < ghost_source.size(); ++g)
    recv_[ghost_source[g]].push_back(slot_of[owned_count + g]);

  // The list over the local particles at their build positions, then the history by global id: owned rows from the
  // carried records, ghost rows (whose entries with an owned partner may be the ones evaluated) from the mirrors.
  Particles at;
  at.x = s.x_built_;
  at.y = s.y_built_;
  at.z = s.z_built_;
  at.radius = s.p_.radius;
  s.pairs_ = neighbor::PairList{};  // no carry-over by slot: slots changed
  s.builder_.build(at, s.box_, s.skin_, s.max_radius_, s.pairs_);
  if (!count_build) s.builder_.set_builds(s.builder_.builds() - 1);
  neighbor::PairList& list = s.pairs_;
  const Particles& lp = s.p_;
  for (std::size_t i = 0; i < m; ++i) {
    if (s.ghost_[i]) continue;
    auto it = std::lower_bound(history.begin(), history.end(), lp.id[i],
                               [](const HistoryRecord& h, std::int64_t a) { return h.a < a; });
    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1] && it != history.end() && it->a == lp.id[i]; ++k) {
      const std::int64_t b = lp.id[list.neighbors[k]];
      while (it != history.end() && it->a == lp.id[i] && it->b < b) ++it;
      if (it != history.end() && it->a == lp.id[i] && it->b == b) {
        list.xi_x[k] = it->xi_x;
        list.xi_y[k] = it->xi_y;
        list.xi_z[k] = it->xi_z;
        list.unloading[k] = it->unloading;
      }
    }
  }
  for (std::size_t i = 0; i < m; ++i) {
    if (!s.ghost_[i]) continue;
    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
      if (s.ghost_[list.neighbors[k]]) continue;
      const std::uint32_t e = list.mirror[k];  // the tangential spring is odd, the state even
      list.xi_x[k] = -list.xi_x[e];
      list.xi_y[k] = -list.xi_y[e];
      list.xi_z[k] = -list.xi_z[e];
      list.unloading[k] = list.unloading[e];
    }
  }
}

void MpiDomain::update_ghosts(System& s) {
  std::vector<MPI_Request>& requests = requests_;  // members: nothing is allocated per step
  std::vector<std::size_t>& send_at = send_at_;
  std::vector<std::size_t>& recv_at = recv_at_;
  requests.clear();
  send_at.assign(size_ + 1, 0);
  recv_at.assign(size_ + 1, 0);
  for (int r = 0; r < size_; ++r) {
    send_at[r + 1] = send_at[r] + 6 * send_[r].size();
    recv_at[r + 1] = recv_at[r] + 6 * recv_[r].size();
  }
  send_buffer_.resize(send_at[size_]);
  recv_buffer_.resize(recv_at[size_]);
  Particles& p = s.p_;
  for (int r = 0; r < size_; ++r) {
    if (recv_[r].empty()) continue;
    requests.emplace_back();
    check(MPI_Irecv(recv_buffer_.data() + recv_at[r], to_int(recv_at[r + 1] - recv_at[r], "the ghost update"),
                    MPI_DOUBLE, r, 17, comm_, &requests.back()),
          "MPI_Irecv");
  }
  for (int r = 0; r < size_; ++r) {
    if (send_[r].empty()) continue;
    double* b = send_buffer_.data() + send_at[r];
    for (std::uint32_t i : send_[r]) {
      *b++ = p.x[i];
      *b++ = p.y[i];
      *b++ = p.z[i];
      *b++ = p.vx[i];
      *b++ = p.vy[i];
      *b++ = p.vz[i];
    }
    requests.emplace_back();
    check(MPI_Isend(send_buffer_.data() + send_at[r], to_int(send_at[r + 1] - send_at[r], "the ghost update"),
                    MPI_DOUBLE, r, 17, comm_, &requests.back()),
          "MPI_Isend");
  }
  check(MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
  for (int r = 0; r < size_; ++r) {
    const double* b = recv_buffer_.data() + recv_at[r];
    for (std::uint32_t i : recv_[r]) {
      p.x[i] = *b++;
      p.y[i] = *b++;
      p.z[i] = *b++;
      p.vx[i] = *b++;
      p.vy[i] = *b++;
      p.vz[i] = *b++;
    }
  }
}

std::array<double, 3> MpiDomain::sum_by_id(std::vector<Contribution>& contributions) {
  std::vector<double> mine;
  mine.reserve(4 * contributions.size());
  for (const auto& [id, v] : contributions) {
    mine.push_back(static_cast<double>(id));  // ids < 2^53: exact
    mine.insert(mine.end(), v.begin(), v.end());
  }
  const std::vector<double> all = gather_to_all(comm_, size_, mine, "a piston sum");
  std::vector<std::size_t> order(all.size() / 4);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t u, std::size_t v) { return all[4 * u] < all[4 * v]; });
  std::array<double, 3> sums{0, 0, 0};
  for (std::size_t u : order)
    for (int k = 0; k < 3; ++k) sums[k] += all[4 * u + 1 + k];
  return sums;
}

Particles MpiDomain::all_particles(const System& s) {
  const Particles& p = s.p_;
  std::vector<double> mine;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (s.ghost_[i]) continue;
    mine.insert(mine.end(), {static_cast<double>(p.id[i]), p.x[i], p.y[i], p.z[i], p.radius[i],
                             static_cast<double>(p.species[i])});
  }
  const std::vector<double> all = gather_to_all(comm_, size_, mine, "the particle gather");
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

namespace {

template <class T>
MPI_Datatype mpi_type() {
  if constexpr (std::is_same_v<T, double>) return MPI_DOUBLE;
  else if constexpr (std::is_same_v<T, std::int64_t>) return MPI_INT64_T;
  else if constexpr (std::is_same_v<T, std::uint32_t>) return MPI_UINT32_T;
  else return MPI_UINT8_T;
}

// The concatenation of every rank's `mine`, in rank order, into `all` on rank 0 (empty elsewhere).
template <class T>
void gather_to_root(MPI_Comm comm, int rank, int size, const std::vector<T>& mine, std::vector<T>& all) {
  int count = to_int(mine.size(), "the gather to rank 0");
  std::vector<int> counts(size), displs(size + 1, 0);
  check(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm), "MPI_Gather");
  if (rank == 0)
    for (int r = 0; r < size; ++r) {
      displs[r + 1] = displs[r] + counts[r];
      to_int(static_cast<std::size_t>(displs[r]) + static_cast<std::size_t>(counts[r]), "the gather to rank 0");
    }
  all.resize(rank == 0 ? static_cast<std::size_t>(displs[size]) : 0);
  check(MPI_Gatherv(mine.data(), count, mpi_type<T>(), all.data(), counts.data(), displs.data(), mpi_type<T>(), 0,
                    comm),
        "MPI_Gatherv");
}

}  // namespace

const SystemState* MpiDomain::gather(const System& s) {
  const Particles& p = s.p_;
  std::vector<int> planes, springs;
  for (int w = 0; w < kWallCount; ++w) {
    if (!s.walls_[w].unloading.empty()) planes.push_back(w);
    if (!s.walls_[w].xi_x.empty()) springs.push_back(w);
  }
  // Typed arrays of the owned particles: 12 doubles (x, v, f, x_built), id, row length, planes' state and springs,
  // and the rows' partner ids, springs and states.
  // Kept between gathers (as are the gathered arrays and the state on rank 0): no new pages each time.
  Gathered& m = mine_;
  auto& [state, ids, lengths, wall_state, wall_xi, partners, row_xi, row_state] = m;
  for (auto* v : {&state, &wall_xi, &row_xi}) v->clear();
  ids.clear();
  partners.clear();
  lengths.clear();
  wall_state.clear();
  row_state.clear();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (s.ghost_[i]) continue;
    state.insert(state.end(), {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.fx[i], p.fy[i], p.fz[i],
                               s.x_built_[i], s.y_built_[i], s.z_built_[i]});
    ids.push_back(p.id[i]);
    for (int w : planes) wall_state.push_back(s.walls_[w].unloading[i]);
    for (int w : springs) wall_xi.insert(wall_xi.end(), {s.walls_[w].xi_x[i], s.walls_[w].xi_y[i], s.walls_[w].xi_z[i]});
    const std::uint32_t begin = s.pairs_.offsets[i], end = s.pairs_.offsets[i + 1];
    lengths.push_back(end - begin);
    for (std::uint32_t k = begin; k < end; ++k) {
      partners.push_back(p.id[s.pairs_.neighbors[k]]);
      row_xi.insert(row_xi.end(), {s.pairs_.xi_x[k], s.pairs_.xi_y[k], s.pairs_.xi_z[k]});
      row_state.push_back(s.pairs_.unloading[k]);
    }
  }
  Gathered& g = all_;
  gather_to_root(comm_, rank_, size_, state, g.state);
  gather_to_root(comm_, rank_, size_, ids, g.ids);
  gather_to_root(comm_, rank_, size_, lengths, g.lengths);
  gather_to_root(comm_, rank_, size_, wall_state, g.wall_state);
  gather_to_root(comm_, rank_, size_, wall_xi, g.wall_xi);
  gather_to_root(comm_, rank_, size_, partners, g.partners);
  gather_to_root(comm_, rank_, size_, row_xi, g.row_xi);
  gather_to_root(comm_, rank_, size_, row_state, g.row_state);
  const auto& all_state = g.state;
  const auto& all_ids = g.ids;
  const auto& all_lengths = g.lengths;
  const auto& all_wall_state = g.wall_state;
  const auto& all_wall_xi = g.wall_xi;
  const auto& all_partners = g.partners;
  const auto& all_row_xi = g.row_xi;
  const auto& all_row_state = g.row_state;
  if (rank_ != 0) return nullptr;

  // Rank 0: the serial state, slot = id.
  const std::size_t n = all_ids.size();
  std::vector<std::uint8_t> seen(n, 0);
  for (std::int64_t id : all_ids) {
    if (id < 0 || static_cast<std::size_t>(id) >= n || seen[id])
      throw RuntimeError(fmt::format("distributed gather: id {} lost, duplicated or out of 0..{}", id, n - 1));
    seen[id] = 1;
  }
  SystemState& st = gathered_;
  Particles& q = st.particles;
  if (q.size() != n) q.resize(n);
  st.x_built.resize(n);
  st.y_built.resize(n);
  st.z_built.resize(n);
  for (int w : planes) st.walls[w].unloading.assign(n, 0);
  for (int w : springs) {
    st.walls[w].xi_x.assign(n, 0.0);
    st.walls[w].xi_y.assign(n, 0.0);
    st.walls[w].xi_z.assign(n, 0.0);
  }
  st.pairs.offsets.assign(n + 1, 0);
  for (std::size_t u = 0; u < n; ++u) st.pairs.offsets[all_ids[u] + 1] = all_lengths[u];
  std::partial_sum(st.pairs.offsets.begin(), st.pairs.offsets.end(), st.pairs.offsets.begin());
  const std::size_t entries = st.pairs.offsets[n];
  st.pairs.neighbors.resize(entries);
  st.pairs.xi_x.resize(entries);
  st.pairs.xi_y.resize(entries);
  st.pairs.xi_z.resize(entries);
  st.pairs.unloading.resize(entries);
  std::size_t row = 0;  // the next row entry of the concatenation (each particle's rows follow in its order)
  for (std::size_t u = 0; u < n; ++u) {
    const auto k = static_cast<std::size_t>(all_ids[u]);
    const double* v = all_state.data() + 12 * u;
    q.x[k] = v[0];
    q.y[k] = v[1];
    q.z[k] = v[2];
    q.vx[k] = v[3];
    q.vy[k] = v[4];
    q.vz[k] = v[5];
    q.fx[k] = v[6];
    q.fy[k] = v[7];
    q.fz[k] = v[8];
    st.x_built[k] = v[9];
    st.y_built[k] = v[10];
    st.z_built[k] = v[11];
    q.id[k] = static_cast<std::int64_t>(k);
    for (std::size_t a = 0; a < planes.size(); ++a) st.walls[planes[a]].unloading[k] = all_wall_state[planes.size() * u + a];
    for (std::size_t a = 0; a < springs.size(); ++a) {
      const double* xi = all_wall_xi.data() + 3 * (springs.size() * u + a);
      st.walls[springs[a]].xi_x[k] = xi[0];
      st.walls[springs[a]].xi_y[k] = xi[1];
      st.walls[springs[a]].xi_z[k] = xi[2];
    }
    for (std::uint32_t e = st.pairs.offsets[k]; e < st.pairs.offsets[k + 1]; ++e, ++row) {
      st.pairs.neighbors[e] = static_cast<std::uint32_t>(all_partners[row]);
      st.pairs.xi_x[e] = all_row_xi[3 * row];
      st.pairs.xi_y[e] = all_row_xi[3 * row + 1];
      st.pairs.xi_z[e] = all_row_xi[3 * row + 2];
      st.pairs.unloading[e] = all_row_state[row];
    }
  }
  st.dt = s.dt_;
  st.time = s.time_;
  st.steps = s.steps_;
  st.neighbor_builds = s.builder_.builds();
  st.step_vmax = s.step_vmax_;
  st.step_amax = s.step_amax_;
  st.step_ratio_min = s.step_ratio_min_;
  st.piston = s.piston_;
  return &st;
}

DomainStats MpiDomain::stats(const System& s) {
  DomainStats d;
  for (std::uint8_t g : s.ghost_) (g ? d.ghosts : d.owned) += 1;
  std::int64_t v[3] = {-d.owned, d.owned, d.ghosts};
  check(MPI_Allreduce(MPI_IN_PLACE, v, 3, MPI_INT64_T, MPI_MAX, comm_), "MPI_Allreduce");
  d.min_owned = -v[0];
  d.max_owned = v[1];
  d.max_ghosts = v[2];
  d.phase_max = {s.times_.neighbors, s.times_.forces, s.times_.integration};
  max(d.phase_max.data(), 3);
  d.rebalances = rebalances_;
  check(MPI_Allreduce(&migrated_, &d.migrated, 1, MPI_INT64_T, MPI_SUM, comm_), "MPI_Allreduce");
  return d;
}

}  // namespace sedem::parallel
