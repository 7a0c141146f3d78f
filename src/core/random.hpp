// Reproducible random numbers: mt19937_64 (fully specified by the standard) with our own uniform and
// normal transforms, because the standard distributions differ between library implementations.
#pragma once
#include <cmath>
#include <cstdint>
#include <random>

#include "core/units.hpp"

namespace sedem {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() {  // Box–Muller, one value per call
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * units::pi * u2);
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace sedem
