// The contact law of rotating runs (contact.rotation): the law of contact_law.hpp on the velocity of the contact
// point (with the omega x r terms), the torques of its tangential force, and rolling and twisting resistance.
//
// Conventions as in contact_law.hpp: n points from j (or the plane) to i, the force returned acts on i. The lever
// arms a_i, a_j are the distances from the centres to the contact point: r - delta/2 for a pair (a_i + a_j = |x_i -
// x_j|, so the pair conserves angular momentum), the centre's distance r - delta for a plane.
//   contact-point velocity   v_c = v_i - v_j - (a_i omega_i + a_j omega_j) x n
//   torque of F_t            tau_i = (-a_i n) x F_t,   tau_j = (a_j n) x (-F_t)
//   rolling  (relative rotation omega_r = (omega_i - omega_j)_t, Ai, Chen, Rotter & Ooi, Powder Technol. 206 (2011)
//            269, type C "EPSD"; stiffness of Iwashita & Oda 1998 as in LIGGGHTS' epsd2):
//            k_r = 2.25 k_n mu_r^2 R*^2,  k_n = (3/2) k_H delta^1/2;  psi_r <- psi_r rotated into the tangent plane
//            + omega_r dt;  M_r = -k_r psi_r - C_r omega_r,  C_r = 2 eta_r sqrt(I_r k_r);  cap M_max = mu_r R* F_cap:
//            past it M_r = M_max along the spring torque, psi_r = -M_r/k_r, no dashpot (Ai's f = 0).
//            "cdt" (Ai's type A): M_r = -mu_r R* F_cap omega_r/|omega_r| (0 at omega_r = 0), no history.
//   twisting (omega_n = (omega_i - omega_j) . n): the same spring, dashpot and cap with mu_tw, psi_tw <- psi_tw +
//            omega_n dt, M_tw = (-k_tw psi_tw - C_tw omega_n) n.
// F_cap is the normal force that caps sliding (cap_load: f_el, the net load, or f_el + F_ad), so adhesion raises the
// rolling and twisting caps as it raises the sliding cap. The couple M_r + M_tw acts on i and its negative on j.
#pragma once
#include <cmath>

#include "physics/contact/contact_law.hpp"

namespace sedem::physics {

// The spins of the two bodies [rad/s] (a plane: 0) and their lever arms to the contact point [m].
struct Spin {
  double ix, iy, iz;  // omega_i
  double jx, jy, jz;  // omega_j
  double arm_i, arm_j;
};

// The rolling and twisting springs of one contact (rotating runs, where the tangential spring is).
struct RollingHistory {
  double& roll_x;
  double& roll_y;
  double& roll_z;
  double& twist;
};

struct RotatingContactForce {
  ContactForce force;             // the force on i, its f_el and k_n + k_t
  double ti_x, ti_y, ti_z;        // torque on i [N m]
  double tj_x, tj_y, tj_z;        // torque on j [N m] (not -tau_i for unequal arms)
  double rotational_stiffness;    // k_r + k_tw [N m], for the stiffness time-step criterion (k/I)
};

// The torque of a spring of stiffness k at psi and a dashpot c at the rotation rate, below the cap (one component).
namespace rolling_detail {
inline double spring_torque(double k, double c, double psi, double rate) { return -k * psi - c * rate; }
}  // namespace rolling_detail

inline RotatingContactForce rotating_contact_force(const ContactGeometry& g, const RelativeVelocity& v, const Spin& w,
                                                   double dt, const PairParams& p, const LawSettings& s, History h,
                                                   RollingHistory r) noexcept {
  const double nx = g.nx, ny = g.ny, nz = g.nz;
  // Contact-point velocity: the translational relative velocity less (a_i omega_i + a_j omega_j) x n.
  const double sx = w.arm_i * w.ix + w.arm_j * w.jx, sy = w.arm_i * w.iy + w.arm_j * w.jy,
               sz = w.arm_i * w.iz + w.arm_j * w.jz;
  const RelativeVelocity vc{v.x - (sy * nz - sz * ny), v.y - (sz * nx - sx * nz), v.z - (sx * ny - sy * nx)};
  RotatingContactForce out{};
  out.force = contact_force(g, vc, dt, p, s, h);
  const ContactForce& c = out.force;
  // n x F_t; tau_i = -a_i (n x F_t), tau_j = -a_j (n x F_t).
  const double qx = ny * c.tz - nz * c.ty, qy = nz * c.tx - nx * c.tz, qz = nx * c.ty - ny * c.tx;
  out.ti_x = -w.arm_i * qx;
  out.ti_y = -w.arm_i * qy;
  out.ti_z = -w.arm_i * qz;
  out.tj_x = -w.arm_j * qx;
  out.tj_y = -w.arm_j * qy;
  out.tj_z = -w.arm_j * qz;
  if (p.rolling_friction <= 0 && p.twisting_friction <= 0) return out;

  const double f_cap = cap_load(s.friction_cap, c.elastic, c.elastic - p.adhesion_force, p.adhesion_force);
  const double k_n = 1.5 * p.k_hertz * std::sqrt(g.delta);
  const double lever = p.rolling_radius;
  // Relative rotation: its normal (twisting) and tangential (rolling) parts.
  const double ox = w.ix - w.jx, oy = w.iy - w.jy, oz = w.iz - w.jz;
  const double on = ox * nx + oy * ny + oz * nz;
  const double rx = ox - on * nx, ry = oy - on * ny, rz = oz - on * nz;
  double mx = 0, my = 0, mz = 0;  // the couple on i [N m]
  if (p.rolling_friction > 0) {
    const double m_max = p.rolling_friction * lever * f_cap;
    if (s.rolling_model == RollingModel::kCdt) {
      const double rate = std::sqrt(rx * rx + ry * ry + rz * rz);
      const double scale = rate > 0 ? -m_max / rate : 0.0;
      mx = scale * rx;
      my = scale * ry;
      mz = scale * rz;
    } else {
      const double k_r = 2.25 * k_n * p.rolling_friction * p.rolling_friction * lever * lever;
      const double c_r = 2 * s.rolling_damping * std::sqrt(p.rolling_inertia * k_r);
      // Rotate the spring into the current tangent plane, keeping its length, then add this step's rotation.
      const double old_sq = r.roll_x * r.roll_x + r.roll_y * r.roll_y + r.roll_z * r.roll_z;
      if (old_sq > 0) {
        const double pn = r.roll_x * nx + r.roll_y * ny + r.roll_z * nz;
        const double px = r.roll_x - pn * nx, py = r.roll_y - pn * ny, pz = r.roll_z - pn * nz;
        const double new_sq = px * px + py * py + pz * pz;
        const double scale = new_sq > 0 ? std::sqrt(old_sq / new_sq) : 0.0;
        r.roll_x = px * scale;
        r.roll_y = py * scale;
        r.roll_z = pz * scale;
      }
      r.roll_x += rx * dt;
      r.roll_y += ry * dt;
      r.roll_z += rz * dt;
      const double kx = -k_r * r.roll_x, ky = -k_r * r.roll_y, kz = -k_r * r.roll_z;
      const double k_sq = kx * kx + ky * ky + kz * kz;
      if (k_sq > m_max * m_max) {  // full mobilisation: the torque at the cap, the spring with it, no dashpot
        const double scale = m_max / std::sqrt(k_sq);
        mx = kx * scale;
        my = ky * scale;
        mz = kz * scale;
        const double inv_kr = -1.0 / k_r;
        r.roll_x = mx * inv_kr;
        r.roll_y = my * inv_kr;
        r.roll_z = mz * inv_kr;
      } else {
        mx = rolling_detail::spring_torque(k_r, c_r, r.roll_x, rx);
        my = rolling_detail::spring_torque(k_r, c_r, r.roll_y, ry);
        mz = rolling_detail::spring_torque(k_r, c_r, r.roll_z, rz);
      }
      out.rotational_stiffness += k_r;
    }
  }
  if (p.twisting_friction > 0) {
    const double m_max = p.twisting_friction * lever * f_cap;
    const double k_tw = 2.25 * k_n * p.twisting_friction * p.twisting_friction * lever * lever;
    const double c_tw = 2 * s.rolling_damping * std::sqrt(p.rolling_inertia * k_tw);
    r.twist += on * dt;
    double m_tw = -k_tw * r.twist;
    if (std::abs(m_tw) > m_max) {
      m_tw = m_tw > 0 ? m_max : -m_max;
      r.twist = -m_tw / k_tw;
    } else {
      m_tw = rolling_detail::spring_torque(k_tw, c_tw, r.twist, on);
    }
    mx += m_tw * nx;
    my += m_tw * ny;
    mz += m_tw * nz;
    out.rotational_stiffness += k_tw;
  }
  out.ti_x += mx;
  out.ti_y += my;
  out.ti_z += mz;
  out.tj_x -= mx;
  out.tj_y -= my;
  out.tj_z -= mz;
  return out;
}

}  // namespace sedem::physics
