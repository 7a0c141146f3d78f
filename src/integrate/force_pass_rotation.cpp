// The force pass of a rotating run (contact.rotation, MODEL.md §16): each pair once from its lower index through the
// scalar law with the spins (physics/contact/rolling_resistance.hpp), then per particle its forces and torques in the
// fixed order of the translation-only pass, and the closing half-kicks of v and omega.
#include <algorithm>
#include <cmath>
#include <limits>

#include "integrate/force_pass.hpp"
#include "parallel/for_each.hpp"
#include "physics/body/drag.hpp"
#include "physics/contact/rolling_resistance.hpp"

namespace sedem {
namespace {

// The rotating law's k for the stiffness criterion of one side: k_n + k_t, the tangential spring seen through the
// spin (k_t a^2 / I = 2.5 k_t / m for a ~ r), and the rolling and twisting springs k/I = k / (0.4 m r^2) (the
// smaller radius of the pair, the larger of the two ratios). Divided by m in the pass.
double rotating_stiffness(const physics::RotatingContactForce& c, const physics::PairParams& pp, double delta,
                          double r_min) {
  const double k_t = pp.friction > 0 ? pp.k_shear * std::sqrt(delta) : 0.0;
  return c.force.stiffness + 2.5 * k_t + c.rotational_stiffness / (0.4 * r_min * r_min);
}

}  // namespace

PassMaxima ForcePass::compute_rotating(State& st, const Model& m, const ExternalLoads& loads, double dt,
                                       const HalfKick* kick) {
  Particles& p = st.particles;
  const neighbor::PairList& pairs = st.pairs;
  physics::ContactHistory& hist = st.history;
  const Box& box = m.box;
  const std::size_t n = p.size();
  pair_torque_.resize(pairs.pair_count);
  const physics::PairParams* uniform = m.tables.uniform_pair();

  // 1. Each pair once, from its lower index; a thread writes only its rows' pairs (their forces and histories).
  parallel::for_each_range(n, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const double ri = p.radius[i];
      for (std::uint32_t k = pairs.upper[i]; k < pairs.offsets[i + 1]; ++k) {
        const std::uint32_t j = pairs.neighbors[k];
        const std::uint32_t s = pairs.slot[k];
        const PairGeometry g = pair_geometry(p.x[i], p.y[i], p.z[i], ri, p, j, box);
        if (!g.touching()) {
          pair_force_[s] = {0.0, 0.0, 0.0, 0.0};
          pair_torque_[s] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
          if (hist.is_set(s)) hist.reset_entry(s);
          continue;
        }
        const double dist = std::sqrt(g.d2), inv = 1.0 / dist, delta = g.touch - dist;
        const physics::PairParams pp = uniform ? *uniform : m.tables.pair(p, i, j);
        const physics::Spin w{p.wx[i], p.wy[i], p.wz[i],          p.wx[j],
                              p.wy[j], p.wz[j], ri - 0.5 * delta, p.radius[j] - 0.5 * delta};
        const auto c = physics::rotating_contact_force(
            {g.dx * inv, g.dy * inv, g.dz * inv, delta}, {p.vx[i] - p.vx[j], p.vy[i] - p.vy[j], p.vz[i] - p.vz[j]}, w,
            dt, pp, m.law, {hist.xi_x[s], hist.xi_y[s], hist.xi_z[s], hist.unloading[s]},
            {hist.roll_x[s], hist.roll_y[s], hist.roll_z[s], hist.twist[s]});
        pair_force_[s] = {c.force.fx, c.force.fy, c.force.fz,
                          rotating_stiffness(c, pp, delta, std::min(ri, p.radius[j]))};
        pair_torque_[s] = {c.ti_x, c.ti_y, c.ti_z, c.tj_x, c.tj_y, c.tj_z};
      }
    }
  });

  // 2. Per particle: body forces and torques, its row's pairs in row order (the lower entries take the other side's
  // force negated and its torque on j), its planes in plane order; then the half-kicks and the maxima.
  const bool piston = m.planes.has(kPiston);
  physics::LawSettings piston_law = m.law;
  piston_law.switch_velocity = std::max(m.law.switch_velocity, m.piston.band());
  const double piston_position = st.piston.position, piston_velocity = st.piston.velocity;
  const double* weight_factor = m.tables.weight_factors().data();
  const double gx = m.gx, gy = m.gy, gz = m.gz, fluid_vz = m.fluid.velocity_z();
  const double viscosity = m.fluid.viscosity();
  const double drag_mu = m.exact_drag ? 0.0 : viscosity;
  const double half = kick ? kick->half : 0.0;
  const bool has_external = !loads.empty();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const auto maxima = parallel::max_reduce_range<3>(
      n, {0.0, 0.0, 0.0}, [&](std::size_t begin, std::size_t end, std::array<double, 3>& acc) {
        std::size_t cursor[kWallCount] = {};  // each plane's first entry at or after i
        for (int q = 0; q < m.planes.active_count; ++q) {
          const std::vector<std::uint32_t>& near = st.walls[m.planes.active[q]].particle;
          cursor[m.planes.active[q]] =
              static_cast<std::size_t>(std::lower_bound(near.begin(), near.end(), begin) - near.begin());
        }
        for (std::size_t i = begin; i < end; ++i) {
          if (piston) piston_force_[i] = piston_stiffness_[i] = 0.0;
          if (st.is_ghost(i)) continue;  // its owner computes its force
          const double ri = p.radius[i];
          const double weight = p.mass[i] * weight_factor[p.species[i]];
          const double drag = physics::stokes_coefficient(drag_mu, ri);
          const double spin_drag = physics::rotational_stokes_coefficient(drag_mu, ri);
          double fx = weight * gx - drag * p.vx[i];
          double fy = weight * gy - drag * p.vy[i];
          double fz = weight * gz - drag * (p.vz[i] - fluid_vz);
          double tx = -spin_drag * p.wx[i], ty = -spin_drag * p.wy[i], tz = -spin_drag * p.wz[i];
          if (has_external) {
            fx += loads.fx[i];
            fy += loads.fy[i];
            fz += loads.fz[i];
          }
          double stiffness = 0;
          const std::uint32_t split = pairs.upper[i], row_end = pairs.offsets[i + 1];
          for (std::uint32_t k = pairs.offsets[i]; k < split; ++k) {
            const PairForce& f = pair_force_[pairs.slot[k]];
            const PairTorque& t = pair_torque_[pairs.slot[k]];
            fx -= f.fx;
            fy -= f.fy;
            fz -= f.fz;
            tx += t.tj_x;
            ty += t.tj_y;
            tz += t.tj_z;
            stiffness += f.k;
          }
          for (std::uint32_t k = split; k < row_end; ++k) {
            const PairForce& f = pair_force_[pairs.slot[k]];
            const PairTorque& t = pair_torque_[pairs.slot[k]];
            fx += f.fx;
            fy += f.fy;
            fz += f.fz;
            tx += t.ti_x;
            ty += t.ti_y;
            tz += t.ti_z;
            stiffness += f.k;
          }
          for (int q = 0; q < m.planes.active_count; ++q) {  // the planes this particle is near, in plane order
            const int w = m.planes.active[q];
            const std::vector<std::uint32_t>& near = st.walls[w].particle;
            std::size_t& e = cursor[w];
            while (e < near.size() && near[e] < i) ++e;
            if (e == near.size() || near[e] != i) continue;
            physics::ContactHistory& h = st.walls[w].history;
            double dist, nx, ny, nz;
            walls::plane_geometry(p, i, static_cast<Wall>(w), box, piston_position, dist, nx, ny, nz);
            if (dist >= ri) {  // apart: the initial state (written only if set)
              if (h.is_set(e)) h.reset_entry(e);
              continue;
            }
            const bool spring = !h.xi_x.empty(), rolling = !h.roll_x.empty();
            double none[7] = {0, 0, 0, 0, 0, 0, 0};  // the springs of a plane without friction: unused
            const double delta = ri - dist;
            const physics::PairParams pp = m.tables.wall(p, i, static_cast<Wall>(w));
            const double wall_vz = w == kPiston ? piston_velocity : 0.0;
            const auto c = physics::rotating_contact_force(
                {nx, ny, nz, delta}, {p.vx[i], p.vy[i], p.vz[i] - wall_vz},
                {p.wx[i], p.wy[i], p.wz[i], 0.0, 0.0, 0.0, dist, 0.0}, dt, pp, w == kPiston ? piston_law : m.law,
                {spring ? h.xi_x[e] : none[0], spring ? h.xi_y[e] : none[1], spring ? h.xi_z[e] : none[2],
                 h.unloading[e]},
                {rolling ? h.roll_x[e] : none[3], rolling ? h.roll_y[e] : none[4], rolling ? h.roll_z[e] : none[5],
                 rolling ? h.twist[e] : none[6]});
            fx += c.force.fx;
            fy += c.force.fy;
            fz += c.force.fz;
            tx += c.ti_x;
            ty += c.ti_y;
            tz += c.ti_z;
            stiffness += rotating_stiffness(c, pp, delta, ri);
            if (w == kPiston) {
              piston_force_[i] = -c.force.fz;  // f_el - F_ad: the plane's normal is -z and friction is horizontal
              piston_stiffness_[i] = 1.5 * c.force.elastic / delta;
            }
          }
          p.fx[i] = fx;
          p.fy[i] = fy;
          p.fz[i] = fz;
          p.tqx[i] = tx;
          p.tqy[i] = ty;
          p.tqz[i] = tz;
          const double im = p.inv_mass[i];
          acc[0] = std::max(acc[0], stiffness * im);
          if (kick) {
            const double a = half * im;
            p.vx[i] += a * fx;
            p.vy[i] += a * fy;
            p.vz[i] += a * fz;
            spin_kick(p, i, half);
            if (m.exact_drag) {
              drag_decay(p, i, half, viscosity, fluid_vz);
              spin_drag_decay(p, i, half, viscosity);
            }
          }
          const double wz = p.vz[i] - fluid_vz;
          const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + wz * wz;
          const double a2 = (fx * fx + fy * fy + fz * fz) * im * im;
          acc[1] = std::max(acc[1], v2 == v2 ? v2 : kInf);
          acc[2] = std::max(acc[2], a2 == a2 ? a2 : kInf);
        }
      });
  return {maxima[0], maxima[1], maxima[2]};
}

}  // namespace sedem
