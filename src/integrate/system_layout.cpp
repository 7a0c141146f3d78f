// The spatial order of a serial run's particles in memory (System::to_spatial_order, the Morton order of the pair
// list's cells), the permutation of every per-particle and per-pair array it takes, and the way back to id order.
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "integrate/system.hpp"

namespace sedem {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

bool System::spatial_allowed() const {
  // The piston's and the fluid column's sums run in slot order (and the column keeps per-slot forces): id order.
  if (domain_ || model_.piston.present() || model_.fluid.column_coupling() || spatial_setting_ == 0) return false;
  return spatial_setting_ == 1 || st_.particles.size() >= kSpatialOrderFrom;
}

void System::set_spatial_order(bool on) {
  in_id_order();
  spatial_setting_ = on ? 1 : 0;
  spatial_ids_.clear();
}

void System::permute(const std::vector<std::uint32_t>& from) {
  const std::size_t n = from.size();
  // In place: the buffers stay where they are (a reference or a view taken before still points at the array).
  auto move = [](auto& v, const std::vector<std::uint32_t>& order) {
    if (v.size() != order.size() || order.empty()) return;
    const auto old = v;
    for (std::size_t r = 0; r < order.size(); ++r) v[r] = old[order[r]];
  };
  Particles& p = st_.particles;
  Particles::for_each_field([&](const char*, auto field, unsigned) { move(p.*field, from); });
  for (physics::PlaneHistory& h : st_.walls) h.permute(from);
  move(loads_.fx, from);
  move(loads_.fy, from);
  move(loads_.fz, from);
  if (st_.pairs.offsets.size() != n + 1) return;  // no list yet (the first build follows)
  std::vector<std::uint32_t> pair_from;
  neighbor::permute_rows(st_.pairs, from, p.id.data(), pair_from);
  physics::ContactHistory::for_each_field([&](const char*, auto field, auto) { move(st_.history.*field, pair_from); });
}

void System::in_id_order() const {
  if (!spatial_) return;
  auto& self = const_cast<System&>(*this);  // where the state is stored, not what it is
  const std::vector<std::int64_t>& id = st_.particles.id;
  std::vector<std::uint32_t> from(id.size());
  for (std::size_t s = 0; s < id.size(); ++s) from[static_cast<std::size_t>(id[s])] = static_cast<std::uint32_t>(s);
  self.permute(from);
  self.spatial_ = false;
  self.steps_in_id_order_ = 0;
}

namespace {
// Bits 0..20 of v spread to every third bit (the Morton interleave of three 21-bit coordinates).
std::uint64_t spread3(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}
}  // namespace

void System::to_spatial_order() {
  const Particles& p = st_.particles;
  const std::size_t n = p.size();
  // Serial ids are the slots 0..n-1 in id order; anything else keeps the id order.
  std::vector<bool> seen(n, false);
  for (std::size_t s = 0; s < n; ++s) {
    const std::int64_t id = p.id[s];
    if (id < 0 || static_cast<std::size_t>(id) >= n || seen[static_cast<std::size_t>(id)]) {
      in_id_order();
      return;
    }
    seen[static_cast<std::size_t>(id)] = true;
  }
  // The cells of the pair list's grid (2 r_max + skin), numbered along a Morton curve; ties by id.
  const double cell = 2 * model_.max_radius + model_.skin;
  double zmin = kInf;
  for (double z : p.z)
    if (std::isfinite(z)) zmin = std::min(zmin, z);
  auto coordinate = [cell](double v) -> std::uint64_t {
    const double c = std::floor(v / cell);
    return c >= 0 && c < 2097151.0 ? static_cast<std::uint64_t>(c) : (c >= 0 ? 2097151u : 0u);  // NaN: 0
  };
  std::vector<std::pair<std::uint64_t, std::int64_t>> key(n);
  for (std::size_t s = 0; s < n; ++s)
    key[s] = {spread3(coordinate(p.x[s])) | spread3(coordinate(p.y[s])) << 1 |
                  spread3(coordinate(std::isfinite(zmin) ? p.z[s] - zmin : 0.0)) << 2,
              p.id[s]};
  std::vector<std::uint32_t> order(n);
  for (std::size_t s = 0; s < n; ++s) order[s] = static_cast<std::uint32_t>(s);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  permute(order);
  spatial_ = true;
  spatial_ids_.resize(n);
  for (std::size_t r = 0; r < n; ++r) spatial_ids_[r] = static_cast<std::uint32_t>(p.id[r]);
}

}  // namespace sedem
