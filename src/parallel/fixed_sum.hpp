// Exact sums of doubles that do not depend on the order of their terms: each term is rounded to a multiple of a
// quantum 2^e (e from a bound on the terms that every process agrees on) and added as a 128-bit integer. Integer
// addition is associative, so a sum split over threads or MPI ranks (Domain::sum_fixed) is bitwise the serial one.
#pragma once
#include <cmath>
#include <cstdint>
#include <limits>

namespace sedem::parallel {

__extension__ using Fixed = __int128;               // a sum in units of its quantum 2^e
__extension__ using FixedBits = unsigned __int128;  // the same bits, for arithmetic that may wrap

// The quantum of a term is 2^e with e = ilogb(bound) + 1 - kFixedTermBits: every |term| <= bound is at most
// 2^kFixedTermBits quanta, so 2^(126 - kFixedTermBits) = 2^56 terms fit into a Fixed, and each term is rounded to
// 2^-kFixedTermBits = 8e-22 of the bound (far below a double's 1.1e-16 of the largest term).
inline constexpr int kFixedTermBits = 70;

// A sum's scale from a bound on its terms (the maximum |term|, or any larger value). A bound of 0 (every term zero)
// gives e = 0. A bound that is not finite gives kNoScale: the sum is then NaN (a fault the run loop reports).
inline constexpr int kNoScale = std::numeric_limits<int>::min();
inline int fixed_exponent(double bound) {
  if (!std::isfinite(bound)) return kNoScale;
  if (!(bound > 0)) return 0;
  return std::ilogb(bound) + 1 - kFixedTermBits;
}

// A term in quanta of 2^e: ldexp is exact (a power of two), nearbyint rounds to the nearest quantum (ties to even).
// A term that is not finite counts 0 (its particle's own force is not finite either: a fault the run reports).
inline Fixed to_fixed(double v, int e) {
  if (e == kNoScale) return 0;
  const double q = std::nearbyint(std::ldexp(v, -e));
  return std::abs(q) < 0x1p120 ? static_cast<Fixed>(q) : 0;
}

// A sum of quanta 2^e as a double (rounded to nearest once).
inline double from_fixed(Fixed sum, int e) {
  if (e == kNoScale) return std::numeric_limits<double>::quiet_NaN();
  return std::ldexp(static_cast<double>(sum), e);
}

// A Fixed as four 32-bit limbs in int64s (the lowest three unsigned, the highest signed): sums of limbs over up to
// 2^31 processes cannot overflow an int64, so MPI_SUM on MPI_INT64_T adds Fixed values exactly.
inline void to_limbs(Fixed v, std::int64_t* limbs) {
  const auto bits = static_cast<FixedBits>(v);
  for (int k = 0; k < 3; ++k) limbs[k] = static_cast<std::int64_t>((bits >> (32 * k)) & 0xffffffffu);
  limbs[3] = static_cast<std::int64_t>(v >> 96);  // arithmetic shift: the sign
}
inline Fixed from_limbs(const std::int64_t* limbs) {
  FixedBits bits = 0;  // wrapping arithmetic: the true sum fits into a Fixed, its parts need not
  for (int k = 0; k < 4; ++k) bits += static_cast<FixedBits>(static_cast<Fixed>(limbs[k])) << (32 * k);
  return static_cast<Fixed>(bits);
}

}  // namespace sedem::parallel
