// Loops over one block of particles in the shape the compiler vectorizes: the arrays as restrict parameters of a
// function (through the pointers a lambda captures it cannot prove them apart), no branch in the loop.
#pragma once
#include <algorithm>
#include <cstddef>
#include <limits>

namespace sedem {

// The largest of start and u[0..n-1] (std::max's: a NaN is dropped), from four running maxima: for values >= +0 or
// NaN, as every motion bound is, the order changes no bit, and four chains do not wait on each other.
inline double block_max(const double* __restrict u, std::size_t n, double start) {
  double m[4] = {start, start, start, start};
  std::size_t s = 0;
  for (; s + 4 <= n; s += 4)
    for (int q = 0; q < 4; ++q) m[q] = std::max(m[q], u[s + q]);
  for (; s < n; ++s) m[0] = std::max(m[0], u[s]);
  return std::max(std::max(m[0], m[1]), std::max(m[2], m[3]));
}

// |v - v_l|^2 of a velocity, v_l = (0, 0, v_fluid), as a motion bound: a NaN as +inf (std::max would drop it).
inline double speed_bound(double vx, double vy, double vz, double v_fluid) {
  const double wz = vz - v_fluid;
  const double v2 = vx * vx + vy * vy + wz * wz;
  return v2 == v2 ? v2 : std::numeric_limits<double>::infinity();
}

// The end of a particle's force pass for n particles whose forces (sum_*) and sum k are complete: the force out,
// the closing half-kick v += h F/m (kKick; none at a force evaluation outside a step), and the motion bounds for the
// dt criteria, k/m, |v - v_l|^2 and |F/m|^2 (a NaN as +inf).
template <bool kKick>
inline void block_kick_and_bounds(std::size_t n, const double* __restrict sum_x, const double* __restrict sum_y,
                                  const double* __restrict sum_z, const double* __restrict sum_k,
                                  double* __restrict out_fx, double* __restrict out_fy, double* __restrict out_fz,
                                  double* __restrict vx, double* __restrict vy, double* __restrict vz,
                                  const double* __restrict inv_mass, double h, double v_fluid,
                                  double* __restrict bound_k, double* __restrict bound_v, double* __restrict bound_a) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (std::size_t s = 0; s < n; ++s) {
    const double fx = sum_x[s], fy = sum_y[s], fz = sum_z[s];
    out_fx[s] = fx;
    out_fy[s] = fy;
    out_fz[s] = fz;
    const double im = inv_mass[s];
    if constexpr (kKick) {
      const double a = h * im;
      vx[s] += a * fx;
      vy[s] += a * fy;
      vz[s] += a * fz;
    }
    const double a2 = (fx * fx + fy * fy + fz * fz) * im * im;
    bound_k[s] = sum_k[s] * im;
    bound_v[s] = speed_bound(vx[s], vy[s], vz[s], v_fluid);
    bound_a[s] = a2 == a2 ? a2 : kInf;
  }
}

}  // namespace sedem
