// Loops over particles on the thread team (parallel/team.hpp), with a serial path for small systems. Each loop is cut
// into contiguous chunks of independent iterations, and reductions are maxima, so results are identical for every
// thread count and every way the chunks fall to the members.
#pragma once
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "parallel/team.hpp"

namespace sedem::parallel {

// Loops shorter than this run on the calling thread alone: below it, the team's hand-over (a wake-up and a few
// atomic claims per loop, ~µs) costs more than a second core gives. Since the members keep their home blocks from
// loop to loop (parallel/team.hpp), the settled bed of 2000 scales 1.7x on the 2-core VM (README, Performance).
inline constexpr std::size_t kDefaultSerialBelow = 1024;
// The threshold; the environment variable SEDEM_SERIAL_BELOW sets it at start-up (a test hook: the thread-count
// tests lower it so that small systems do run in parallel).
std::size_t serial_below();
void set_serial_below(std::size_t n);

// A loop of n iterations in `chunks` pieces: up to sixteen per member, so that the members finish close together
// (and a late member's share is taken by the others), none smaller than 128 iterations.
struct Chunking {
  std::size_t n;
  std::uint32_t chunks;
  Chunking(std::size_t n_, int members) : n(n_) {
    const std::size_t most = std::max<std::size_t>(1, n / 128);
    chunks = static_cast<std::uint32_t>(std::min<std::size_t>(most, 16 * static_cast<std::size_t>(members)));
  }
  std::size_t begin(std::uint32_t c) const { return n * c / chunks; }
  std::size_t end(std::uint32_t c) const { return n * (c + 1) / chunks; }
};

// Calls body(i) for i in [0, n).
template <class Body>
void for_each(std::size_t n, Body&& body) {
  Team& team = Team::instance();
  if (n < serial_below() || team.threads() <= 1) {
    for (std::size_t i = 0; i < n; ++i) body(i);
    return;
  }
  const Chunking cut(n, team.threads());
  team.run(cut.chunks, [&](std::uint32_t c, int) {
    const std::size_t end = cut.end(c);
    for (std::size_t i = cut.begin(c); i < end; ++i) body(i);
  });
}

// Calls body(begin, end) for contiguous ranges that cover [0, n) once (for loops that keep per-range scratch).
template <class Body>
void for_each_range(std::size_t n, Body&& body) {
  Team& team = Team::instance();
  if (n < serial_below() || team.threads() <= 1) {
    if (n > 0) body(std::size_t{0}, n);
    return;
  }
  const Chunking cut(n, team.threads());
  team.run(cut.chunks, [&](std::uint32_t c, int) { body(cut.begin(c), cut.end(c)); });
}

// Calls body(begin, end, acc) for contiguous ranges that cover [0, n) once and returns the elementwise maximum of the
// per-member acc arrays (each starts at `init`). The maximum does not depend on the order, so neither does the result.
template <std::size_t K, class Body>
std::array<double, K> max_reduce_range(std::size_t n, std::array<double, K> init, Body&& body) {
  Team& team = Team::instance();
  if (n < serial_below() || team.threads() <= 1) {
    if (n > 0) body(std::size_t{0}, n, init);
    return init;
  }
  struct alignas(64) Slot {
    std::array<double, K> acc;
  };
  const int members = team.threads();
  Slot slots[Team::kMaxThreads];
  for (int m = 0; m < members; ++m) slots[m].acc = init;
  const Chunking cut(n, members);
  team.run(cut.chunks, [&](std::uint32_t c, int m) {
    std::array<double, K> acc = slots[m].acc;
    body(cut.begin(c), cut.end(c), acc);
    slots[m].acc = acc;
  });
  std::array<double, K> result = init;
  for (int m = 0; m < members; ++m)
    for (std::size_t k = 0; k < K; ++k) result[k] = std::max(result[k], slots[m].acc[k]);
  return result;
}

// Calls body(i, acc) for i in [0, n); the maximum as max_reduce_range.
template <std::size_t K, class Body>
std::array<double, K> max_reduce(std::size_t n, std::array<double, K> init, Body&& body) {
  return max_reduce_range<K>(n, init, [&](std::size_t begin, std::size_t end, std::array<double, K>& acc) {
    for (std::size_t i = begin; i < end; ++i) body(i, acc);
  });
}

}  // namespace sedem::parallel
