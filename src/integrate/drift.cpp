// The kick and drift over blocks of particles: a loop the compiler vectorizes (over the runs of owned particles
// between the ghosts of a run over ranks), after the exact drag's decay where it is on.
#include "integrate/drift.hpp"

#include <algorithm>
#include <array>

#include "integrate/block_kernels.hpp"
#include "integrate/force_pass.hpp"
#include "parallel/for_each.hpp"

namespace sedem {

namespace {

struct StepLengths {
  double half, dt, width;  // dt/2, dt [s]; the box's width [m]
};

// Particles 0..n-1 of the arrays (none a ghost: ghosts move with their owners): the kick v += (dt/2) F/m, the drift
// x += dt v with the wrap of a periodic side, and the shift squared since the list build into u2. Branch-free, so
// that the compiler vectorizes it.
template <bool kPeriodic>
void block_moves(std::size_t n, double* __restrict x, double* __restrict y, double* __restrict z, double* __restrict vx,
                 double* __restrict vy, double* __restrict vz, const double* __restrict fx, const double* __restrict fy,
                 const double* __restrict fz, const double* __restrict inv_mass, const double* __restrict x_built,
                 const double* __restrict y_built, const double* __restrict z_built, StepLengths l,
                 double* __restrict u2) {
  const Box box{l.width, kPeriodic};
  for (std::size_t i = 0; i < n; ++i) {
    const double a = l.half * inv_mass[i];
    const double vxi = vx[i] + a * fx[i], vyi = vy[i] + a * fy[i], vzi = vz[i] + a * fz[i];
    vx[i] = vxi;
    vy[i] = vyi;
    vz[i] = vzi;
    double xi = x[i] + l.dt * vxi, yi = y[i] + l.dt * vyi;
    const double zi = z[i] + l.dt * vzi;
    if constexpr (kPeriodic) {  // back into [0, W), as selects
      xi = xi < 0 ? xi + l.width : (xi >= l.width ? xi - l.width : xi);
      yi = yi < 0 ? yi + l.width : (yi >= l.width ? yi - l.width : yi);
    }
    const double ux = wrap_delta(xi - x_built[i], box), uy = wrap_delta(yi - y_built[i], box);
    x[i] = xi;
    y[i] = yi;
    z[i] = zi;
    const double uz = zi - z_built[i];
    u2[i] = ux * ux + uy * uy + uz * uz;
  }
}

}  // namespace

double kick_and_drift(Particles& p, const Box& box, const std::uint8_t* ghost, double dt, bool exact_drag,
                      double viscosity, double fluid_vz) {
  const double half = 0.5 * dt;
  // The exact drag's decay first (on v as stored: the kick reads it back, the same operations as on a copy).
  if (exact_drag)
    parallel::for_each(p.size(), [&](std::size_t i) {
      if (!(ghost && ghost[i])) drag_decay(p, i, half, viscosity, fluid_vz);
    });
  // Per block of particles (a run of owned ones between ghosts), their kick, drift and shift (block_moves, whose
  // restrict parameters tell the compiler that the arrays do not overlap), then the largest shift of the block.
  auto drift = [&]<bool kPeriodic>(std::size_t begin, std::size_t end, double& shift_max) {
    constexpr std::size_t kBlock = 64;
    double u2[kBlock];
    double shift2 = shift_max;
    for (std::size_t b0 = begin; b0 < end;) {
      if (ghost && ghost[b0]) {
        ++b0;
        continue;
      }
      std::size_t len = 1;
      while (len < kBlock && b0 + len < end && !(ghost && ghost[b0 + len])) ++len;
      block_moves<kPeriodic>(len, p.x.data() + b0, p.y.data() + b0, p.z.data() + b0, p.vx.data() + b0, p.vy.data() + b0,
                             p.vz.data() + b0, p.fx.data() + b0, p.fy.data() + b0, p.fz.data() + b0,
                             p.inv_mass.data() + b0, p.x_built.data() + b0, p.y_built.data() + b0,
                             p.z_built.data() + b0, {half, dt, box.width}, u2);
      shift2 = block_max(u2, len, shift2);
      b0 += len;
    }
    shift_max = shift2;
  };
  const auto [max_shift2] = parallel::max_reduce_range<1>(
      p.size(), {0.0}, [&](std::size_t begin, std::size_t end, std::array<double, 1>& acc) {
        box.periodic ? drift.template operator()<true>(begin, end, acc[0])
                     : drift.template operator()<false>(begin, end, acc[0]);
      });
  return max_shift2;
}

}  // namespace sedem
