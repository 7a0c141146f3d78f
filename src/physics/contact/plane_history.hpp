// The contact history of the particles with one plane, kept only for the particles near it: those that may touch the
// plane before the list is next refreshed, and so every particle whose history is set. A settled bed has a fifth of
// its particles at one of its five planes; a history per particle and plane cost it 125 B per particle.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "physics/contact/contact_history.hpp"

namespace sedem::physics {

struct PlaneHistory {
  bool present = false;                 // the plane exists in this run
  bool spring = false;                  // it has friction: the tangential spring is kept
  bool rotation = false;                // a rotating run: the rolling and twisting springs are kept
  std::vector<std::uint32_t> particle;  // the slots of the particles near the plane, ascending
  ContactHistory history;               // one entry per element of particle
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);

  // No entries, the given layout.
  void assign(bool present_now, bool spring_now, bool rotation_now) {
    present = present_now;
    spring = present && spring_now;
    rotation = rotation_now;
    particle.clear();
    history.assign(0, spring, rotation);
  }
  std::size_t size() const { return particle.size(); }
  // Whether the field `name` is kept (ContactHistory::assign's rule).
  bool has(std::string_view name) const {
    return present && (name == "unloading" || (spring && (rotation || !ContactHistory::rotation_field(name))));
  }
  // The entry of slot i, or npos.
  std::size_t find(std::size_t i) const {
    const auto it = std::lower_bound(particle.begin(), particle.end(), static_cast<std::uint32_t>(i));
    return it != particle.end() && *it == i ? static_cast<std::size_t>(it - particle.begin()) : npos;
  }
  // The value of one field for slot i (0 where i has no entry or the field is not kept).
  template <class T>
  T value(const std::vector<T> ContactHistory::*field, std::size_t i) const {
    const std::size_t e = find(i);
    const std::vector<T>& v = history.*field;
    return e == npos || v.empty() ? T{} : v[e];
  }

  // The near particles are now `near` (ascending slots): each keeps its entry, the others start from the initial
  // state. `near` and `scratch` take the old arrays (a refresh reuses them: no allocation once they have grown).
  void set_particles(std::vector<std::uint32_t>& near, ContactHistory& scratch) {
    scratch.assign(near.size(), spring, rotation);
    std::size_t e = 0;
    for (std::size_t k = 0; k < near.size(); ++k) {
      while (e < particle.size() && particle[e] < near[k]) ++e;
      if (e < particle.size() && particle[e] == near[k]) scratch.copy_entry(k, history, e);
    }
    std::swap(particle, near);
    std::swap(history, scratch);
  }
  // The particles moved to other slots (new slot r is old slot from[r]): the entries follow them.
  void permute(const std::vector<std::uint32_t>& from) {
    std::vector<std::uint32_t> to(from.size());
    for (std::size_t r = 0; r < from.size(); ++r) to[from[r]] = static_cast<std::uint32_t>(r);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> order(particle.size());  // (new slot, old entry)
    for (std::size_t e = 0; e < particle.size(); ++e) order[e] = {to[particle[e]], static_cast<std::uint32_t>(e)};
    std::sort(order.begin(), order.end());
    ContactHistory next;
    next.assign(order.size(), spring, rotation);
    for (std::size_t k = 0; k < order.size(); ++k) {
      particle[k] = order[k].first;
      next.copy_entry(k, history, order[k].second);
    }
    history = std::move(next);
  }

  // One field over n slots, 0 where a slot has no entry (a checkpoint's per-particle dataset).
  template <class T>
  std::vector<T> dense(const std::vector<T> ContactHistory::*field, std::size_t n) const {
    std::vector<T> out(has_field(field) ? n : 0);
    dense_piece(field, 0, out.size(), out.data());
    return out;
  }
  // Values [begin, begin + count) of one field over the slots into out (a checkpoint written a piece at a time).
  template <class T>
  void dense_piece(const std::vector<T> ContactHistory::*field, std::size_t begin, std::size_t count, T* out) const {
    std::fill(out, out + count, T{});
    const std::vector<T>& v = history.*field;
    if (v.empty()) return;
    auto e = static_cast<std::size_t>(
        std::lower_bound(particle.begin(), particle.end(), static_cast<std::uint32_t>(begin)) - particle.begin());
    for (; e < particle.size() && particle[e] < begin + count; ++e) out[particle[e] - begin] = v[e];
  }
  // Whether one field is kept.
  template <class T>
  bool has_field(const std::vector<T> ContactHistory::*field) const {
    bool kept = false;
    ContactHistory::for_each_field([&](const char* name, auto f, ContactHistory::Parity) {
      using Field = std::remove_reference_t<decltype(std::declval<ContactHistory&>().*f)>;
      if constexpr (std::is_same_v<Field, std::vector<T>>)
        if (static_cast<const std::vector<T> ContactHistory::*>(f) == field) kept = has(name);
    });
    return kept;
  }
  // Every kept field over n slots.
  ContactHistory dense(std::size_t n) const {
    ContactHistory out;
    out.assign(present ? n : 0, spring, rotation);
    for (std::size_t e = 0; e < particle.size(); ++e) out.copy_entry(particle[e], history, e);
    return out;
  }
  // The entries of a per-particle history (one entry per slot, the layout of this plane): one for every slot whose
  // history is set. The near particles without a history are added by the next refresh.
  void assign_dense(const ContactHistory& per_particle) {
    particle.clear();
    for (std::size_t i = 0; i < per_particle.size(); ++i)
      if (per_particle.is_set(i)) particle.push_back(static_cast<std::uint32_t>(i));
    history.assign(particle.size(), spring, rotation);
    for (std::size_t e = 0; e < particle.size(); ++e) history.copy_entry(e, per_particle, particle[e]);
  }
  // Whether this (a saved state) can give its entries to `like` over n slots: no entries, or entries of its layout.
  bool fits(const PlaneHistory& like, std::size_t n) const {
    return particle.empty() || (present == like.present && spring == like.spring && rotation == like.rotation &&
                                history.size() == particle.size() && particle.back() < n);
  }
  // The entries of a saved state that fits().
  void take_entries(const PlaneHistory& saved) {
    particle = saved.particle;
    history.assign(particle.size(), spring, rotation);
    for (std::size_t e = 0; e < particle.size(); ++e) history.copy_entry(e, saved.history, e);
  }
  // The plane of a per-particle history (a checkpoint's, a gathered one): its layout from the fields it holds.
  static PlaneHistory from_dense(const ContactHistory& per_particle, bool rotation_run) {
    PlaneHistory h;
    h.assign_layout(per_particle, rotation_run);
    h.assign_dense(per_particle);
    return h;
  }
  // No entries, the layout of a per-particle history (present: it has entries; spring: it keeps the spring).
  void assign_layout(const ContactHistory& layout, bool rotation_run) {
    assign(layout.size() > 0, !layout.xi_x.empty(), rotation_run);
  }
};

}  // namespace sedem::physics
