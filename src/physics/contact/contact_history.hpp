// The state a contact carries from step to step, stored as a structure of arrays (one entry per pair of the pair list,
// as its lower-id particle sees it, or per particle for a plane), and its one field list: the only place the history
// fields are named. Checkpoints, the pair list's carry-over, restore and MPI migration all iterate `for_each_field`.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "parallel/for_each.hpp"

namespace sedem::physics {

struct ContactHistory {
  std::vector<double> xi_x, xi_y, xi_z;  // tangential spring xi [m]; empty on a plane without friction
  std::vector<std::uint8_t> unloading;   // hysteresis state: 0 = L (loading), 1 = U (unloading)
  // Rotating runs only (contact.rotation), where the tangential spring is: the rolling spring psi_r, the accumulated
  // tangential relative rotation (omega_i - omega_j)_t dt [rad], and the twisting spring psi_tw, the accumulated
  // ((omega_i - omega_j) . n) dt [rad] (even: both factors change sign from the other side).
  std::vector<double> roll_x, roll_y, roll_z, twist;

  // How a field looks from the other side of a pair contact: odd fields change sign, even ones are equal.
  enum Parity : bool { kEven = false, kOdd = true };

  // Calls f(name, member pointer, parity) for every field, in a fixed order. `optional` fields may be empty (a
  // plane without friction keeps no spring); `unloading`, first, is always present.
  template <class F>
  static void for_each_field(F&& f) {
    f("unloading", &ContactHistory::unloading, kEven);
    f("xi_x", &ContactHistory::xi_x, kOdd);
    f("xi_y", &ContactHistory::xi_y, kOdd);
    f("xi_z", &ContactHistory::xi_z, kOdd);
    f("roll_x", &ContactHistory::roll_x, kOdd);
    f("roll_y", &ContactHistory::roll_y, kOdd);
    f("roll_z", &ContactHistory::roll_z, kOdd);
    f("twist", &ContactHistory::twist, kEven);
  }
  // The fields held only in rotating runs.
  static bool rotation_field(std::string_view name) { return name.starts_with("roll_") || name == "twist"; }

  std::size_t size() const { return unloading.size(); }

  // n zero entries; with `spring` false the spring fields stay empty (a frictionless plane), with `rotation` false
  // the rolling and twisting springs.
  void assign(std::size_t n, bool spring = true, bool rotation = false) {
    for_each_field([&](const char* name, auto field, Parity) {
      const std::string_view key(name);
      const bool keep = key == "unloading" || (spring && (rotation || !rotation_field(key)));
      (this->*field).assign(keep ? n : 0, {});
    });
  }
  // Zero entries of the same fields as `like`.
  void assign_like(const ContactHistory& like, std::size_t n) {
    for_each_field([&](const char*, auto field, Parity) { (this->*field).assign((like.*field).empty() ? 0 : n, {}); });
  }
  // A field's value v as the other particle of the pair sees it when `mirrored` (odd fields negated): a pair met
  // from its higher-id side (PairList::lower), since a pair's entry is stored as its lower-id particle sees it.
  template <class T>
  static T seen(T v, Parity parity, bool mirrored) {
    return mirrored && parity == kOdd ? static_cast<T>(-v) : v;
  }
  // Entry `to` takes entry `from` of `other` (present fields only), `mirrored` as in seen().
  void copy_entry(std::size_t to, const ContactHistory& other, std::size_t from, bool mirrored = false) {
    for_each_field([&](const char*, auto field, Parity parity) {
      if (!(this->*field).empty()) (this->*field)[to] = seen((other.*field)[from], parity, mirrored);
    });
  }
  // After a pair-list build: pair k takes pair from[k] of `old` (the history of the previous list), or keeps the
  // initial state where from[k] == none (a new pair).
  void carry(const ContactHistory& old, const std::vector<std::uint32_t>& from, std::uint32_t none) {
    for_each_field([&](const char*, auto field, Parity) {
      auto& to = this->*field;
      const auto& src = old.*field;
      if (to.empty() || src.empty()) return;
      parallel::for_each(from.size(), [&](std::size_t k) {
        if (from[k] != none) to[k] = src[from[k]];
      });
    });
  }
  // Entry k back to the initial state (present fields only).
  void reset_entry(std::size_t k) {
    for_each_field([&](const char*, auto field, Parity) {
      auto& v = this->*field;
      if (!v.empty()) v[k] = {};
    });
  }
  // Whether entry k holds anything but the initial state.
  bool is_set(std::size_t k) const {
    bool set = false;
    for_each_field([&](const char*, auto field, Parity) {
      const auto& v = this->*field;
      if (!v.empty() && v[k] != 0) set = true;
    });
    return set;
  }
  // The same fields present as in `like`, each of n entries (a saved history that fits this layout; n = 0: none).
  bool fits(const ContactHistory& like, std::size_t n) const {
    bool ok = true;
    for_each_field([&](const char*, auto field, Parity) {
      const auto& a = this->*field;
      ok = ok && (n == 0 ? a.empty() : a.empty() == (like.*field).empty() && (a.empty() || a.size() == n));
    });
    return ok;
  }
};

}  // namespace sedem::physics
