// The bisection tree of the decomposition (recursive coordinate bisection by particle count, with the cuts found
// by bisection on integer counts), the owner of a point and the ranks within the halo of a point; the maxima.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include <fmt/format.h>

#include "core/error.hpp"
#include "parallel/ranks/domain.hpp"

namespace sedem::parallel {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

RankDomain::RankDomain(Comm& comm, double imbalance)
    : comm_(comm), rank_(comm.rank()), size_(comm.size()), imbalance_(imbalance) {
  send_.resize(size_);
  recv_.resize(size_);
}

void RankDomain::max(double* values, int count) { comm_.max(values, static_cast<std::size_t>(count)); }

void RankDomain::step_maxima(double* values, int count) {
  constexpr int kBits = 8, kMost = 8;  // one slot per control flag: the maximum of 0/1 is their OR
  if (count > kMost) throw RuntimeError("RankDomain::step_maxima: too many values");
  std::array<double, kMost + kBits> all{};
  std::copy(values, values + count, all.begin());
  for (int b = 0; b < kBits; ++b) all[count + b] = (control_ >> b) & 1 ? 1.0 : 0.0;
  max(all.data(), count + kBits);
  std::copy(all.begin(), all.begin() + count, values);
  control_ = 0;
  for (int b = 0; b < kBits; ++b) control_ |= all[count + b] > 0 ? 1 << b : 0;
}

int RankDomain::owner(double x, double y, double z) const {
  const double c[3] = {x, y, z};
  int k = 0;
  while (tree_[k].axis >= 0) k = c[tree_[k].axis] < tree_[k].cut ? tree_[k].left : tree_[k].right;
  return tree_[k].first;
}

void RankDomain::ranks_near(double x, double y, double z, std::vector<int>& out) const {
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
      if (a < 2 && periodic_)
        g = std::min({g, gap(c[a] - width_, node.lo[a], node.hi[a]), gap(c[a] + width_, node.lo[a], node.hi[a])});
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

void RankDomain::build_tree(const State& s, const std::vector<std::uint8_t>& ghost) {
  const Particles& p = s.particles;
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < p.size(); ++i)
    if ((ghost.empty() || !ghost[i]) && std::isfinite(p.x_built[i]) && std::isfinite(p.y_built[i]) &&
        std::isfinite(p.z_built[i]))
      mine.push_back(i);
  auto coord = [&](std::size_t i, int a) { return a == 0 ? p.x_built[i] : (a == 1 ? p.y_built[i] : p.z_built[i]); };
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
    comm_.sum(total.data(), m);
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
      comm_.sum(below.data(), m);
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

}  // namespace sedem::parallel
