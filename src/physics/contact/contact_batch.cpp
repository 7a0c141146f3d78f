// The batched contact law (contact_batch.hpp): one Highway implementation compiled for every target of this build
// (foreach_target.h re-includes this file once per target) and chosen at run time. The vector code follows
// contact_force (contact_law.hpp) operation by operation; every branch there is a select here, and this file is
// compiled without fused multiply-add (CMakeLists.txt), so each lane is bitwise the scalar law.
#include "physics/contact/contact_batch.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "physics/contact/contact_batch.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace sedem::physics {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// kPairs: the lanes hold separations (dx, dy, dz, d2, reach); the normal and overlap come from them as in
// evaluate_pair (integrate/force_pass.hpp), and lanes apart (not d2 < reach^2) give zero force, stiffness and f_el
// and a reset history. Otherwise the lanes hold the geometry (n, delta) of touching contacts.
template <bool kPairs>
void Forces(ContactBatch& b, std::size_t count, const LawSettings& s, double dt) {
  const hn::CappedTag<double, 8> d;  // at most 8 lanes: ContactBatch::pad fills to 8
  using V = hn::Vec<decltype(d)>;
  const std::size_t lanes = hn::Lanes(d);
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0), minus_one = hn::Set(d, -1.0), three_halves = hn::Set(d, 1.5);
  const V v_dt = hn::Set(d, dt), switch_velocity = hn::Set(d, s.switch_velocity);
  const V eps2 = hn::Set(d, s.regularization_velocity * s.regularization_velocity);
  const PairParams* u = b.uniform;
  // A parameter: the uniform one broadcast, or the lanes' own.
  auto param = [&](const double* lane_values, double PairParams::*field, std::size_t o) {
    return u ? hn::Set(d, u->*field) : hn::Load(d, lane_values + o);
  };
  // a . b over three components, summed left to right as in the scalar law.
  auto dot = [](V ax, V ay, V az, V bx, V by, V bz) {
    return hn::Add(hn::Add(hn::Mul(ax, bx), hn::Mul(ay, by)), hn::Mul(az, bz));
  };

  for (std::size_t o = 0; o < count; o += lanes) {
    V nx, ny, nz, delta;
    auto touching = hn::Eq(zero, zero);
    if constexpr (kPairs) {
      const V d2 = hn::Load(d, b.d2 + o), reach = hn::Load(d, b.reach + o);
      touching = hn::Lt(d2, hn::Mul(reach, reach));
      const V dist = hn::Sqrt(d2);
      const V inv = hn::Div(one, dist);
      nx = hn::Mul(hn::Load(d, b.dx + o), inv);
      ny = hn::Mul(hn::Load(d, b.dy + o), inv);
      nz = hn::Mul(hn::Load(d, b.dz + o), inv);
      delta = hn::Sub(reach, dist);
      hn::Store(nx, d, b.nx + o);
      hn::Store(ny, d, b.ny + o);
      hn::Store(nz, d, b.nz + o);
      hn::Store(delta, d, b.delta + o);
    } else {
      nx = hn::Load(d, b.nx + o);
      ny = hn::Load(d, b.ny + o);
      nz = hn::Load(d, b.nz + o);
      delta = hn::Load(d, b.delta + o);
    }
    const V k_hertz = param(b.k_hertz, &PairParams::k_hertz, o), k_shear = param(b.k_shear, &PairParams::k_shear, o);
    const V c_shear = param(b.c_shear, &PairParams::c_shear, o);
    const V restitution = param(b.restitution, &PairParams::restitution, o);
    const V friction = param(b.friction, &PairParams::friction, o);
    const V adhesion = param(b.adhesion_force, &PairParams::adhesion_force, o);
    const V switch_kick = param(b.switch_kick, &PairParams::switch_kick, o);
    const V vx = hn::Load(d, b.vx + o), vy = hn::Load(d, b.vy + o), vz = hn::Load(d, b.vz + o);

    const V vn = dot(vx, vy, vz, nx, ny, nz);
    const V sqrt_delta = hn::Sqrt(delta);
    const V f_load = hn::Mul(hn::Mul(k_hertz, delta), sqrt_delta);
    // band = std::max(v_h, kick): (v_h < kick) ? kick : v_h.
    const V kick = hn::Mul(hn::Mul(switch_kick, f_load), v_dt);
    const V band = hn::IfThenElse(hn::Lt(switch_velocity, kick), kick, switch_velocity);
    // L -> U when separating faster than the band, U -> L when approaching faster.
    const auto was_unloading = hn::Ne(hn::Load(d, b.unloading + o), zero);
    const auto unloading =
        hn::Or(hn::AndNot(was_unloading, hn::Gt(vn, band)), hn::And(was_unloading, hn::Not(hn::Lt(vn, hn::Neg(band)))));
    const V f_el = hn::Mul(hn::IfThenElse(unloading, restitution, one), f_load);
    const V f_n = hn::Sub(f_el, adhesion);
    V stiffness = hn::Mul(hn::Mul(three_halves, k_hertz), sqrt_delta);
    V fx = hn::Mul(f_n, nx), fy = hn::Mul(f_n, ny), fz = hn::Mul(f_n, nz);
    V xi_x = hn::Load(d, b.xi_x + o), xi_y = hn::Load(d, b.xi_y + o), xi_z = hn::Load(d, b.xi_z + o);

    const auto sliding_law = hn::Not(hn::Le(friction, zero));  // friction <= 0: the normal force only
    if (!hn::AllFalse(d, sliding_law)) {
      const V tx = hn::Sub(vx, hn::Mul(vn, nx)), ty = hn::Sub(vy, hn::Mul(vn, ny)), tz = hn::Sub(vz, hn::Mul(vn, nz));
      // The cap's normal force: f_el, max(f_n, 0) = (f_n < 0) ? 0 : f_n (std::max), or f_el + F_ad.
      V f_cap = f_el;
      if (s.friction_cap == FrictionCap::kNet)
        f_cap = hn::IfThenElse(hn::Lt(f_n, zero), zero, f_n);
      else if (s.friction_cap == FrictionCap::kThornton)
        f_cap = hn::Add(f_el, adhesion);
      const V f_max = hn::Mul(friction, f_cap);
      if (s.regularized_friction) {
        const V scale = hn::Div(hn::Neg(f_max), hn::Sqrt(hn::Add(dot(tx, ty, tz, tx, ty, tz), eps2)));
        fx = hn::IfThenElse(sliding_law, hn::Add(fx, hn::Mul(scale, tx)), fx);
        fy = hn::IfThenElse(sliding_law, hn::Add(fy, hn::Mul(scale, ty)), fy);
        fz = hn::IfThenElse(sliding_law, hn::Add(fz, hn::Mul(scale, tz)), fz);
      } else {
        // Rotate the spring into the current tangent plane, keeping its length.
        const V old_sq = dot(xi_x, xi_y, xi_z, xi_x, xi_y, xi_z);
        const V xn = dot(xi_x, xi_y, xi_z, nx, ny, nz);
        const V px = hn::Sub(xi_x, hn::Mul(xn, nx)), py = hn::Sub(xi_y, hn::Mul(xn, ny)),
                pz = hn::Sub(xi_z, hn::Mul(xn, nz));
        const V new_sq = dot(px, py, pz, px, py, pz);
        const V scale = hn::IfThenElseZero(hn::Gt(new_sq, zero), hn::Sqrt(hn::Div(old_sq, new_sq)));
        const auto had_spring = hn::Gt(old_sq, zero);
        V sx = hn::IfThenElse(had_spring, hn::Mul(px, scale), xi_x);
        V sy = hn::IfThenElse(had_spring, hn::Mul(py, scale), xi_y);
        V sz = hn::IfThenElse(had_spring, hn::Mul(pz, scale), xi_z);
        // This step's slip, the spring-dashpot force, and the Coulomb cap.
        sx = hn::Add(sx, hn::Mul(tx, v_dt));
        sy = hn::Add(sy, hn::Mul(ty, v_dt));
        sz = hn::Add(sz, hn::Mul(tz, v_dt));
        const V k_t = hn::Mul(k_shear, sqrt_delta);
        const V gamma_t = hn::Mul(c_shear, hn::Sqrt(sqrt_delta));
        const V minus_kt = hn::Neg(k_t);
        V ftx = hn::Sub(hn::Mul(minus_kt, sx), hn::Mul(gamma_t, tx));
        V fty = hn::Sub(hn::Mul(minus_kt, sy), hn::Mul(gamma_t, ty));
        V ftz = hn::Sub(hn::Mul(minus_kt, sz), hn::Mul(gamma_t, tz));
        const V ft_sq = dot(ftx, fty, ftz, ftx, fty, ftz);
        const auto capped = hn::Gt(ft_sq, hn::Mul(f_max, f_max));
        if (!hn::AllFalse(d, capped)) {  // slide, and keep the spring at the cap
          const V cap = hn::IfThenElseZero(hn::Gt(ft_sq, zero), hn::Div(f_max, hn::Sqrt(ft_sq)));
          ftx = hn::IfThenElse(capped, hn::Mul(ftx, cap), ftx);
          fty = hn::IfThenElse(capped, hn::Mul(fty, cap), fty);
          ftz = hn::IfThenElse(capped, hn::Mul(ftz, cap), ftz);
          const V inv_kt = hn::Div(minus_one, k_t);
          sx = hn::IfThenElse(capped, hn::Mul(ftx, inv_kt), sx);
          sy = hn::IfThenElse(capped, hn::Mul(fty, inv_kt), sy);
          sz = hn::IfThenElse(capped, hn::Mul(ftz, inv_kt), sz);
        }
        fx = hn::IfThenElse(sliding_law, hn::Add(fx, ftx), fx);
        fy = hn::IfThenElse(sliding_law, hn::Add(fy, fty), fy);
        fz = hn::IfThenElse(sliding_law, hn::Add(fz, ftz), fz);
        stiffness = hn::IfThenElse(sliding_law, hn::Add(stiffness, k_t), stiffness);
        xi_x = hn::IfThenElse(sliding_law, sx, xi_x);
        xi_y = hn::IfThenElse(sliding_law, sy, xi_y);
        xi_z = hn::IfThenElse(sliding_law, sz, xi_z);
      }
    }
    // Lanes apart: +0 everywhere (what the scalar pass stores for a pair apart).
    hn::Store(hn::IfThenElseZero(touching, fx), d, b.fx + o);
    hn::Store(hn::IfThenElseZero(touching, fy), d, b.fy + o);
    hn::Store(hn::IfThenElseZero(touching, fz), d, b.fz + o);
    hn::Store(hn::IfThenElseZero(touching, stiffness), d, b.stiffness + o);
    hn::Store(hn::IfThenElseZero(touching, f_el), d, b.elastic + o);
    hn::Store(hn::IfThenElseZero(touching, xi_x), d, b.xi_x + o);
    hn::Store(hn::IfThenElseZero(touching, xi_y), d, b.xi_y + o);
    hn::Store(hn::IfThenElseZero(touching, xi_z), d, b.xi_z + o);
    hn::Store(hn::IfThenElseZero(hn::And(touching, unloading), one), d, b.unloading + o);
  }
}

void PairForces(ContactBatch& b, std::size_t count, const LawSettings& s, double dt) { Forces<true>(b, count, s, dt); }
void ContactForces(ContactBatch& b, std::size_t count, const LawSettings& s, double dt) {
  Forces<false>(b, count, s, dt);
}

std::int64_t Target() { return HWY_TARGET; }

}  // namespace HWY_NAMESPACE
}  // namespace sedem::physics
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sedem::physics {

HWY_EXPORT(PairForces);
HWY_EXPORT(ContactForces);
HWY_EXPORT(Target);

namespace {
void contact_forces_scalar_lane(ContactBatch& b, std::size_t l, const LawSettings& law, double dt) {
  std::uint8_t unloading = b.unloading[l] != 0;
  const ContactForce c = contact_force({b.nx[l], b.ny[l], b.nz[l], b.delta[l]}, {b.vx[l], b.vy[l], b.vz[l]}, dt,
                                       b.params(l), law, {b.xi_x[l], b.xi_y[l], b.xi_z[l], unloading});
  b.unloading[l] = unloading;
  b.fx[l] = c.fx;
  b.fy[l] = c.fy;
  b.fz[l] = c.fz;
  b.elastic[l] = c.elastic;
  b.stiffness[l] = c.stiffness;
}
}  // namespace

std::size_t ContactBatch::pad(std::size_t count, bool pairs) {
  if (count == 0) return 0;
  const std::size_t full = (count + 7) / 8 * 8;  // 8 doubles: the widest vector of the x86 and ARM targets
  // Only what the law reads: the separations (pairs) or the geometry (given), the velocities, the history, and the
  // parameters unless they are uniform.
  double* const pair_inputs[] = {dx, dy, dz, d2, reach, vx, vy, vz, xi_x, xi_y, xi_z, unloading};
  double* const given_inputs[] = {nx, ny, nz, delta, vx, vy, vz, xi_x, xi_y, xi_z, unloading};
  double* const params[] = {k_hertz, k_shear, c_shear, restitution, friction, adhesion_force, switch_kick};
  const std::size_t f = count - 1;
  for (std::size_t l = count; l < full && l < kLanes; ++l) {
    if (pairs)
      for (double* a : pair_inputs) a[l] = a[f];
    else
      for (double* a : given_inputs) a[l] = a[f];
    if (!uniform)
      for (double* a : params) a[l] = a[f];
  }
  return full < kLanes ? full : kLanes;
}

void pair_forces(ContactBatch& batch, std::size_t count, const LawSettings& law, double dt) {
  HWY_DYNAMIC_DISPATCH(PairForces)(batch, batch.pad(count, true), law, dt);
}

void contact_forces(ContactBatch& batch, std::size_t count, const LawSettings& law, double dt) {
  HWY_DYNAMIC_DISPATCH(ContactForces)(batch, batch.pad(count, false), law, dt);
}

void pair_forces_scalar(ContactBatch& b, std::size_t count, const LawSettings& law, double dt) {
  for (std::size_t l = 0; l < count; ++l) {  // as evaluate_pair (integrate/force_pass.hpp)
    const double dist = std::sqrt(b.d2[l]), inv = 1.0 / dist;
    b.nx[l] = b.dx[l] * inv;
    b.ny[l] = b.dy[l] * inv;
    b.nz[l] = b.dz[l] * inv;
    b.delta[l] = b.reach[l] - dist;
    if (b.d2[l] < b.reach[l] * b.reach[l]) {
      contact_forces_scalar_lane(b, l, law, dt);
      continue;
    }
    b.fx[l] = b.fy[l] = b.fz[l] = b.stiffness[l] = b.elastic[l] = 0.0;  // apart
    b.xi_x[l] = b.xi_y[l] = b.xi_z[l] = b.unloading[l] = 0.0;
  }
}

void contact_forces_scalar(ContactBatch& b, std::size_t count, const LawSettings& law, double dt) {
  for (std::size_t l = 0; l < count; ++l) contact_forces_scalar_lane(b, l, law, dt);
}

std::string simd_target() { return hwy::TargetName(HWY_DYNAMIC_DISPATCH(Target)()); }

}  // namespace sedem::physics
#endif  // HWY_ONCE
