// The contact law of one pair (or sphere–plane) contact: Hertz with hysteresis (PHYSICS.md §4), constant
// adhesion while in contact (§5) and the Cundall–Strack tangential spring without rotation (§6), capped by
// F_max = k_fr f_el or, as research options (FrictionCap), by k_fr times the net or the adhesion-shifted load.
//
// Conventions: n points from j (or the wall) to i; overlap delta > 0 when touching; v is the relative
// velocity v_i − v_j (half-step velocity); the returned force acts on i (j gets its negative).
// The law is a pure function of geometry, parameters and history: every operation is odd in (n, v, xi),
// so the force computed from j's side is bitwise the negative of i's (Newton's third law exactly).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace sedem::physics {

// Effective parameters of one contact, built from the species tables and the two radii (§3).
struct PairParams {
  double k_hertz;  // k_H = (4/3) E* sqrt(R*) [N/m^1.5]  (x sqrt 2 with hertz = "paper")
  double k_shear;  // 8 G* sqrt(R*) [N/m^1.5], so k_t = k_shear delta^1/2 = 8 G* sqrt(R* delta)
  double c_shear;  // 2 zeta_t sqrt(m* k_shear) [kg s^-1 m^-1/4], so gamma_t = c_shear delta^1/4 = 2 zeta_t sqrt(m* k_t)
  double restitution;     // B [1]: the unloading branch is B k_H delta^1.5
  double friction;        // k_fr [1]
  double adhesion_force;  // F_ad = K_ad R_ad, R_ad = 2 R* [N]
  double switch_kick;     // chatter guard g (1 - B)/m* [1/kg]: the dead band is at least switch_kick f_el dt
  // Rotating runs only (rolling_resistance.hpp); the vectorized law does not read them.
  double rolling_friction = 0;   // mu_r [1]
  double twisting_friction = 0;  // mu_tw [1]
  double rolling_radius = 0;     // R* [m]: the lever of the rolling and twisting springs and caps
  double rolling_inertia = 0;    // I_r = [1/(I_i + m_i r_i^2) + 1/(I_j + m_j r_j^2)]^-1 [kg m^2] (Ai et al. 2011)
};

// The normal force that caps friction, F_max = k_fr x (this force) (§6; the alternatives test §15 E17):
enum class FrictionCap : std::uint8_t {
  kElastic,   // f_el: the elastic force of the current branch (default)
  kNet,       // max(f_el - F_ad, 0): the net load only (the interpretive hypothesis E17 d)
  kThornton,  // f_el - F_ad + 2 F_ad = f_el + F_ad: adhesion-aware sliding (Thornton's JKR cap)
};

// The rolling resistance of rotating runs (rolling_resistance.hpp):
enum class RollingModel : std::uint8_t {
  kEpsd,  // elastic-plastic spring-dashpot (Ai, Chen, Rotter & Ooi 2011, type C): spring, dashpot, cap
  kCdt,   // constant directional torque (Ai et al. 2011, type A): the cap against the rolling velocity
};

// Settings shared by every contact of a run.
struct LawSettings {
  double switch_velocity = 0;             // v_h [m/s]: dead band of the L/U switch (0 = the paper's literal switch)
  bool regularized_friction = false;      // research option F_t = -F_max v_t / sqrt(v_t^2 + v_eps^2)
  double regularization_velocity = 1e-3;  // v_eps [m/s]
  FrictionCap friction_cap = FrictionCap::kElastic;
  RollingModel rolling_model = RollingModel::kEpsd;  // rotating runs only
  double rolling_damping = 0.3;                      // eta_r [1] of the rolling and twisting dashpots (EPSD)
};

// History of one contact, held beside its neighbour entry (pairs) or per particle and plane (walls).
struct History {
  double& xi_x;
  double& xi_y;
  double& xi_z;             // tangential spring xi [m]
  std::uint8_t& unloading;  // 0 = state L (loading, beta = 1), 1 = state U (unloading, beta = B)
};

// Where the two bodies touch: the unit normal n from j (or the plane) to i and the overlap delta > 0 [m].
struct ContactGeometry {
  double nx, ny, nz;
  double delta;
};

// The relative velocity v_i - v_j (the plane's velocity for a plane) [m/s].
struct RelativeVelocity {
  double x, y, z;
};

struct ContactForce {
  double fx, fy, fz;  // force on i [N]
  double elastic;     // f_el = beta k_H delta^1.5 [N]
  double stiffness;   // k_n + k_t [N/m], for the stiffness time-step criterion (§9)
  double tx = 0, ty = 0, tz = 0;  // its tangential part F_t [N] (what turns the spheres of a rotating run)
};

// The normal force that caps friction (F_max = k_fr x this) and, in rotating runs, the rolling and twisting
// torques: f_el, the net load f_n = f_el - F_ad (not below 0), or f_el + F_ad (FrictionCap).
inline double cap_load(FrictionCap cap, double f_el, double f_n, double adhesion_force) noexcept {
  return cap == FrictionCap::kElastic ? f_el : cap == FrictionCap::kNet ? std::max(f_n, 0.0) : f_el + adhesion_force;
}

// The Hertz loading force k_H delta^1.5 (sqrt_delta = sqrt(delta)), and the elastic normal force f_el = beta k_H
// delta^1.5 of a contact in hysteresis state `unloading` (beta = 1 in L, B in U) [N].
inline double hertz_load(const PairParams& p, double delta, double sqrt_delta) noexcept {
  return p.k_hertz * delta * sqrt_delta;
}
inline double elastic_force(const PairParams& p, double delta, std::uint8_t unloading) noexcept {
  const double beta = unloading ? p.restitution : 1.0;
  return beta * hertz_load(p, delta, std::sqrt(delta));
}

// Force of one touching contact (delta > 0), advancing its history over the step dt.
inline ContactForce contact_force(const ContactGeometry& g, const RelativeVelocity& v, double dt, const PairParams& p,
                                  const LawSettings& s, History h) noexcept {
  const double nx = g.nx, ny = g.ny, nz = g.nz, delta = g.delta;
  const double vx = v.x, vy = v.y, vz = v.z;
  const double vn = vx * nx + vy * ny + vz * nz;  // overlap rate is -vn
  const double sqrt_delta = std::sqrt(delta);
  const double f_load = hertz_load(p, delta, sqrt_delta);
  // State switch with dead band (§4): L -> U when separating faster than the band, U -> L when approaching.
  // The band is v_h, widened to the velocity kick (1 - B) f_el dt/m* that one switch itself gives (times the
  // guard factor): a narrower band lets each switch trigger the next, and a loaded contact never comes to rest.
  const double band = std::max(s.switch_velocity, p.switch_kick * f_load * dt);
  if (h.unloading == 0) {
    if (vn > band) h.unloading = 1;
  } else if (vn < -band) {
    h.unloading = 0;
  }
  const double beta = h.unloading ? p.restitution : 1.0;
  const double f_el = beta * f_load;
  const double f_n = f_el - p.adhesion_force;
  double stiffness = 1.5 * p.k_hertz * sqrt_delta;  // k_n = (3/2) k_H delta^1/2
  ContactForce out{f_n * nx, f_n * ny, f_n * nz, f_el, stiffness};
  if (p.friction <= 0) return out;

  const double tx = vx - vn * nx, ty = vy - vn * ny, tz = vz - vn * nz;  // tangential relative velocity
  const double f_max = p.friction * cap_load(s.friction_cap, f_el, f_n, p.adhesion_force);
  if (s.regularized_friction) {
    const double scale =
        -f_max / std::sqrt(tx * tx + ty * ty + tz * tz + s.regularization_velocity * s.regularization_velocity);
    out.tx = scale * tx;
    out.ty = scale * ty;
    out.tz = scale * tz;
    out.fx += out.tx;
    out.fy += out.ty;
    out.fz += out.tz;
    return out;
  }
  // Rotate the spring into the current tangent plane, keeping its length, then add this step's slip.
  const double old_sq = h.xi_x * h.xi_x + h.xi_y * h.xi_y + h.xi_z * h.xi_z;
  if (old_sq > 0) {
    const double xn = h.xi_x * nx + h.xi_y * ny + h.xi_z * nz;
    double px = h.xi_x - xn * nx, py = h.xi_y - xn * ny, pz = h.xi_z - xn * nz;
    const double new_sq = px * px + py * py + pz * pz;
    const double scale = new_sq > 0 ? std::sqrt(old_sq / new_sq) : 0.0;
    h.xi_x = px * scale;
    h.xi_y = py * scale;
    h.xi_z = pz * scale;
  }
  h.xi_x += tx * dt;
  h.xi_y += ty * dt;
  h.xi_z += tz * dt;
  const double k_t = p.k_shear * sqrt_delta;
  const double gamma_t = p.c_shear * std::sqrt(sqrt_delta);
  double ftx = -k_t * h.xi_x - gamma_t * tx;
  double fty = -k_t * h.xi_y - gamma_t * ty;
  double ftz = -k_t * h.xi_z - gamma_t * tz;
  const double ft_sq = ftx * ftx + fty * fty + ftz * ftz;
  if (ft_sq > f_max * f_max) {  // Coulomb cap: slide, and keep the spring at the cap
    const double scale = ft_sq > 0 ? f_max / std::sqrt(ft_sq) : 0.0;
    ftx *= scale;
    fty *= scale;
    ftz *= scale;
    const double inv_kt = -1.0 / k_t;  // one division for the three components (odd in ft: xi stays odd)
    h.xi_x = ftx * inv_kt;
    h.xi_y = fty * inv_kt;
    h.xi_z = ftz * inv_kt;
  }
  out.fx += ftx;
  out.fy += fty;
  out.fz += ftz;
  out.tx = ftx;
  out.ty = fty;
  out.tz = ftz;
  out.stiffness += k_t;
  return out;
}

}  // namespace sedem::physics
