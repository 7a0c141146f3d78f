// The contacts seen from outside the step (for_each_contact, contact_summary, energy): the one pair and plane
// evaluation of the force pass on copies of the history, without a switch or a slip increment.
#include <algorithm>
#include <cmath>
#include <limits>

#include "integrate/force_pass.hpp"
#include "physics/contact/effective.hpp"

namespace sedem {

void for_each_contact(const State& st, const Model& m, const std::function<void(const ContactRecord&)>& visit) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Particles& p = st.particles;
  // The law on copies of the history with dt = 0 (no slip increment) and an infinite dead band (no switch).
  physics::LawSettings frozen = m.law;
  frozen.switch_velocity = kInf;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t k = st.pairs.offsets[i]; k < st.pairs.offsets[i + 1]; ++k) {
      const std::uint32_t j = st.pairs.neighbors[k];
      if (j < i) continue;
      const PairGeometry g = pair_geometry(p.x[i], p.y[i], p.z[i], p.radius[i], p, j, m.box);
      if (!g.touching()) continue;
      const auto pp = m.tables.pair(p, i, j);
      // The pair's history as particle i sees it (it is stored as the lower id sees it).
      const std::uint32_t s = st.pairs.slot[k];
      const double side = st.pairs.lower(i, k) ? -1.0 : 1.0;
      double xi_x = side * st.history.xi_x[s], xi_y = side * st.history.xi_y[s], xi_z = side * st.history.xi_z[s];
      std::uint8_t unloading = st.history.unloading[s];
      const double dist = std::sqrt(g.d2), inv = 1.0 / dist;
      // A rotating run's contact point moves with the spins too: v_i - v_j - (a_i omega_i + a_j omega_j) x n.
      const SpinVelocity spin =
          st.rotation ? spin_velocity(p, i, j, g.dx * inv, g.dy * inv, g.dz * inv, g.touch - dist) : SpinVelocity{};
      const auto c = evaluate_pair(g, p.vx[i] - spin.x, p.vy[i] - spin.y, p.vz[i] - spin.z, p, j, 0.0, pp, frozen,
                                   {xi_x, xi_y, xi_z, unloading});
      visit({.i = static_cast<std::uint32_t>(i),
             .j = static_cast<std::int32_t>(j),
             .wall = -1,
             .nx = g.dx * inv,
             .ny = g.dy * inv,
             .nz = g.dz * inv,
             .overlap = g.touch - dist,
             .lx = g.dx,
             .ly = g.dy,
             .lz = g.dz,
             .elastic = c.elastic,
             .normal = c.elastic - pp.adhesion_force,
             .fx = c.fx,
             .fy = c.fy,
             .fz = c.fz});
    }
    for (int q = 0; q < m.planes.active_count; ++q) {
      const int w = m.planes.active[q];
      double dist, nx, ny, nz;
      walls::plane_geometry(p, i, static_cast<Wall>(w), m.box, st.piston.position, dist, nx, ny, nz);
      if (dist >= p.radius[i]) continue;
      const physics::PlaneHistory& h = st.walls[w];  // no entry: the initial state
      using H = physics::ContactHistory;
      double xi_x = h.value(&H::xi_x, i), xi_y = h.value(&H::xi_y, i), xi_z = h.value(&H::xi_z, i);
      std::uint8_t unloading = h.value(&H::unloading, i);
      const auto pp = m.tables.wall(p, i, static_cast<Wall>(w));
      const double wall_vz = w == kPiston ? st.piston.velocity : 0.0;
      const SpinVelocity spin = st.rotation
                                    ? spin_velocity(p, i, static_cast<std::size_t>(-1), nx, ny, nz, p.radius[i] - dist)
                                    : SpinVelocity{};
      const auto c = physics::contact_force({nx, ny, nz, p.radius[i] - dist},
                                            {p.vx[i] - spin.x, p.vy[i] - spin.y, p.vz[i] - wall_vz - spin.z}, 0.0, pp,
                                            frozen, {xi_x, xi_y, xi_z, unloading});
      visit({.i = static_cast<std::uint32_t>(i),
             .j = -1,
             .wall = w,
             .nx = nx,
             .ny = ny,
             .nz = nz,
             .overlap = p.radius[i] - dist,
             .lx = dist * nx,
             .ly = dist * ny,
             .lz = dist * nz,
             .elastic = c.elastic,
             .normal = c.elastic - pp.adhesion_force,
             .fx = c.fx,
             .fy = c.fy,
             .fz = c.fz});
    }
  }
}

ContactSummary contact_summary(const State& st, const Model& m) {
  const Particles& p = st.particles;
  const std::size_t n = p.size();
  ContactSummary out;
  out.contacts.assign(n, 0);
  out.elastic_sum.assign(n, 0.0);
  for_each_contact(st, m, [&](const ContactRecord& c) {
    ++out.contacts[c.i];
    out.elastic_sum[c.i] += c.elastic;
    double r_min = p.radius[c.i];
    if (c.j >= 0) {
      const auto j = static_cast<std::size_t>(c.j);
      ++out.contacts[j];
      out.elastic_sum[j] += c.elastic;
      ++out.pair_contacts;
      out.pairs.emplace_back(c.i, static_cast<std::uint32_t>(j));
      r_min = std::min(r_min, p.radius[j]);
    } else {
      ++out.wall_contacts;
      if (c.wall == kBottom) out.floor_force += c.normal;
    }
    out.max_overlap_ratio = std::max(out.max_overlap_ratio, c.overlap / r_min);
  });
  return out;
}

EnergyBudget energy(const State& st, const Model& m) {
  const Particles& p = st.particles;
  const auto& weight_factor = m.tables.weight_factors();
  EnergyBudget e;
  for (std::size_t i = 0; i < p.size(); ++i) {
    e.kinetic += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    if (st.rotation)  // (1/2) I omega^2 of a rotating run
      e.kinetic += 0.5 * physics::sphere_inertia(p.mass[i], p.radius[i]) *
                   (p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i]);
    const double weight = p.mass[i] * weight_factor[p.species[i]];
    e.gravitational -= weight * (m.gx * p.x[i] + m.gy * p.y[i] + m.gz * p.z[i]);
  }
  // Hertz energy on the current branch: (2/5) beta k_H delta^2.5 = (2/5) delta f_el.
  for_each_contact(st, m, [&](const ContactRecord& c) { e.elastic += 0.4 * c.overlap * c.elastic; });
  return e;
}

}  // namespace sedem
