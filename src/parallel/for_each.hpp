// OpenMP loops over particles with a serial path for small systems (an OpenMP region costs a few
// microseconds of thread wake-up, more than a step of a small system). Static schedules and
// max-reductions only, so results are identical for every thread count.
#pragma once
#include <algorithm>
#include <array>
#include <cstddef>

namespace sedem::parallel {

inline constexpr std::size_t kSerialBelow = 1024;

// Calls body(i) for i in [0, n).
template <class Body>
void for_each(std::size_t n, Body&& body) {
  if (n < kSerialBelow) {
    for (std::size_t i = 0; i < n; ++i) body(i);
    return;
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) body(i);
}

// Calls body(i, acc) for i in [0, n) and returns the elementwise maximum of the per-thread acc arrays
// (each starts at `init`). The maximum does not depend on the order, so neither does the result.
template <std::size_t K, class Body>
std::array<double, K> max_reduce(std::size_t n, std::array<double, K> init, Body&& body) {
  if (n < kSerialBelow) {
    for (std::size_t i = 0; i < n; ++i) body(i, init);
    return init;
  }
  std::array<double, K> result = init;
#pragma omp parallel
  {
    std::array<double, K> acc = init;
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < n; ++i) body(i, acc);
#pragma omp critical(sedem_max_reduce)
    for (std::size_t k = 0; k < K; ++k) result[k] = std::max(result[k], acc[k]);
  }
  return result;
}

}  // namespace sedem::parallel
