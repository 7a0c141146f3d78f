// The two fused parallel loops of the force pass (pairs from their lower index; then each particle's gather of body
// forces, pair forces in row order and planes), the piston's sums, and the contact visitors built on the same
// evaluation.
#include "integrate/force_pass.hpp"

#include <algorithm>
#include <array>
#include <limits>

#include "parallel/for_each.hpp"
#include "physics/body/drag.hpp"
#include "physics/contact/contact_batch.hpp"

namespace sedem {

PassMaxima ForcePass::compute(State& st, const Model& m, const ExternalLoads& loads, Domain* domain, double dt,
                              const HalfKick* kick) {
  Particles& p_ = st.particles;
  neighbor::PairList& pairs_ = st.pairs;
  physics::ContactHistory& hist = st.history;
  const Box& box_ = m.box;
  const std::size_t n = p_.size();
  const bool has_external = !loads.empty();
  const bool piston = m.planes.has(kPiston);
  physics::LawSettings piston_law = m.law;
  piston_law.switch_velocity = std::max(m.law.switch_velocity, m.piston.band());
  const double drag_mu = m.exact_drag ? 0.0 : m.fluid.viscosity();
  const double piston_position = st.piston.position, piston_velocity = st.piston.velocity;
  // Each pair once, from its lower index; its mirror entry gets the same history (xi odd, state equal).
  pair_fx_.resize(pairs_.entries());
  pair_fy_.resize(pairs_.entries());
  pair_fz_.resize(pairs_.entries());
  pair_k_.resize(pairs_.entries());
  if (plane_contact_.size() != n) plane_contact_.assign(n, 0xFF);  // unknown: every plane's history may be set
  if (piston && piston_force_.size() != n) {                       // a distributed rebuild changes the local particles
    piston_force_.assign(n, 0.0);
    piston_stiffness_.assign(n, 0.0);
  }
  // Touching pairs are collected into batches and evaluated by the vectorized law (physics/contact/contact_batch.hpp),
  // bitwise the scalar law of each pair; pairs apart are settled on the way.
  const physics::PairParams* uniform = m.tables.uniform_pair();
  const bool simd = m.simd_law;
  parallel::for_each_range(n, [&](std::size_t begin, std::size_t end) {
    physics::ContactBatch b;  // this range's scratch (about 17 kB, on the member's stack)
    b.uniform = uniform;
    std::uint32_t entry[physics::ContactBatch::kLanes];
    std::size_t count = 0;
    auto flush = [&] {
      if (simd) {
        physics::normal_from_separation(b, count);
        physics::contact_forces(b, count, m.law, dt);
      } else {
        physics::normal_from_separation_scalar(b, count);
        physics::contact_forces_scalar(b, count, m.law, dt);
      }
      for (std::size_t l = 0; l < count; ++l) {
        const std::uint32_t k = entry[l], e = pairs_.mirror[k];
        pair_fx_[k] = b.fx[l];
        pair_fy_[k] = b.fy[l];
        pair_fz_[k] = b.fz[l];
        pair_k_[k] = b.stiffness[l];
        hist.xi_x[k] = b.xi_x[l];
        hist.xi_y[k] = b.xi_y[l];
        hist.xi_z[k] = b.xi_z[l];
        hist.unloading[k] = b.unloading[l] != 0;
        hist.xi_x[e] = -b.xi_x[l];
        hist.xi_y[e] = -b.xi_y[l];
        hist.xi_z[e] = -b.xi_z[l];
        hist.unloading[e] = hist.unloading[k];
      }
      count = 0;
    };
    for (std::size_t i = begin; i < end; ++i) {
      const double xi = p_.x[i], yi = p_.y[i], zi = p_.z[i], ri = p_.radius[i];
      const double vxi = p_.vx[i], vyi = p_.vy[i], vzi = p_.vz[i];
      for (std::uint32_t k = pairs_.upper[i]; k < pairs_.offsets[i + 1]; ++k) {
        const std::uint32_t j = pairs_.neighbors[k];
        const PairGeometry g = pair_geometry(xi, yi, zi, ri, p_, j, box_);
        if (!g.touching()) {  // apart: the contact's history is reset (written only if set: most entries are)
          pair_fx_[k] = pair_fy_[k] = pair_fz_[k] = pair_k_[k] = 0.0;
          if (hist.unloading[k] || hist.xi_x[k] != 0 || hist.xi_y[k] != 0 || hist.xi_z[k] != 0) {
            const std::uint32_t e = pairs_.mirror[k];
            hist.xi_x[k] = hist.xi_y[k] = hist.xi_z[k] = 0.0;
            hist.xi_x[e] = hist.xi_y[e] = hist.xi_z[e] = 0.0;
            hist.unloading[k] = hist.unloading[e] = 0;
          }
          continue;
        }
        b.dx[count] = g.dx;
        b.dy[count] = g.dy;
        b.dz[count] = g.dz;
        b.d2[count] = g.d2;
        b.reach[count] = g.touch;
        b.vx[count] = vxi - p_.vx[j];
        b.vy[count] = vyi - p_.vy[j];
        b.vz[count] = vzi - p_.vz[j];
        b.xi_x[count] = hist.xi_x[k];
        b.xi_y[count] = hist.xi_y[k];
        b.xi_z[count] = hist.xi_z[k];
        b.unloading[count] = hist.unloading[k];
        if (!uniform) b.set_params(count, m.tables.pair(p_, i, j));
        entry[count] = k;
        if (++count == physics::ContactBatch::kLanes) flush();
      }
    }
    if (count > 0) flush();
  });

  // Largest sum(k_n + k_t) / m_i over particles, for the stiffness criterion. Arrays are read through local
  // pointers: through the members the compiler must reload them after every store (possible aliasing).
  const double* __restrict radius = p_.radius.data();
  const double* __restrict mass = p_.mass.data();
  const double* __restrict inv_mass = p_.inv_mass.data();
  double* __restrict vx = p_.vx.data();
  double* __restrict vy = p_.vy.data();
  double* __restrict vz = p_.vz.data();
  const std::int32_t* __restrict species = p_.species.data();
  const double* __restrict weight_factor = m.tables.weight_factors().data();
  const std::uint32_t* __restrict offsets = pairs_.offsets.data();
  const std::uint32_t* __restrict upper = pairs_.upper.data();
  const std::uint32_t* __restrict mirror = pairs_.mirror.data();
  const double* __restrict pfx = pair_fx_.data();
  const double* __restrict pfy = pair_fy_.data();
  const double* __restrict pfz = pair_fz_.data();
  const double* __restrict pk = pair_k_.data();
  double* __restrict out_fx = p_.fx.data();
  double* __restrict out_fy = p_.fy.data();
  double* __restrict out_fz = p_.fz.data();
  const std::array<int, kWallCount>& planes = m.planes.active;
  const int plane_count = m.planes.active_count;
  const double gx = m.gx, gy = m.gy, gz = m.gz, fluid_vz = m.fluid.velocity_z();
  const std::uint8_t* __restrict ghost = st.ghost.empty() ? nullptr : st.ghost.data();
  std::uint8_t* __restrict plane_contact = plane_contact_.data();
  auto& walls_ = st.walls;
  const double half = kick ? kick->half : 0.0;
  const double viscosity = m.fluid.viscosity();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const auto maxima = parallel::max_reduce<3>(n, {0.0, 0.0, 0.0}, [&](std::size_t i, std::array<double, 3>& acc) {
    if (ghost && ghost[i]) {  // its owner computes its force (the ghost's own row lacks the pairs beyond the halo)
      if (piston) piston_force_[i] = piston_stiffness_[i] = 0.0;
      return;
    }
    const double ri = radius[i];
    const double vxi = vx[i], vyi = vy[i], vzi = vz[i];
    const double weight = mass[i] * weight_factor[species[i]];
    const double drag = physics::stokes_coefficient(drag_mu, ri);
    double fx = weight * gx - drag * vxi;
    double fy = weight * gy - drag * vyi;
    double fz = weight * gz - drag * (vzi - fluid_vz);
    if (has_external) {
      fx += loads.fx[i];
      fy += loads.fy[i];
      fz += loads.fz[i];
    }
    double stiffness = 0;

    // Pair forces, gathered in row order: the lower index evaluated each pair, the other side takes its negative
    // (bitwise what its own evaluation would give: the law is odd). Entries of pairs apart hold zeros.
    const std::uint32_t split = upper[i], end = offsets[i + 1];
    for (std::uint32_t k = offsets[i]; k < split; ++k) {
      const std::uint32_t e = mirror[k];
      fx -= pfx[e];
      fy -= pfy[e];
      fz -= pfz[e];
      stiffness += pk[e];
    }
    for (std::uint32_t k = split; k < end; ++k) {
      fx += pfx[k];
      fy += pfy[k];
      fz += pfz[k];
      stiffness += pk[k];
    }

    if (piston) piston_force_[i] = piston_stiffness_[i] = 0.0;
    const unsigned may_be_set = plane_contact[i];
    unsigned touching = 0;
    for (int q = 0; q < plane_count; ++q) {
      const int w = planes[q];
      double dist, nx, ny, nz;
      walls::plane_geometry(p_, i, static_cast<Wall>(w), box_, piston_position, dist, nx, ny, nz);
      physics::ContactHistory& h = walls_[w];
      if (dist >= ri) {  // apart: reset the history (written only if set)
        if (!(may_be_set & (1u << w))) continue;
        if (h.unloading[i]) h.unloading[i] = 0;
        if (!h.xi_x.empty() && (h.xi_x[i] != 0 || h.xi_y[i] != 0 || h.xi_z[i] != 0))
          h.xi_x[i] = h.xi_y[i] = h.xi_z[i] = 0.0;
        continue;
      }
      touching |= 1u << w;
      double none_x = 0, none_y = 0, none_z = 0;
      const bool spring = !h.xi_x.empty();
      const bool at_piston = w == kPiston;  // the piston face moves; its dead band covers its reply to a switch
      const auto c = physics::contact_force(
          {nx, ny, nz, ri - dist}, {vxi, vyi, vzi - (at_piston ? piston_velocity : 0.0)}, dt,
          m.tables.wall(p_, i, static_cast<Wall>(w)), at_piston ? piston_law : m.law,
          {spring ? h.xi_x[i] : none_x, spring ? h.xi_y[i] : none_y, spring ? h.xi_z[i] : none_z, h.unloading[i]});
      fx += c.fx;
      fy += c.fy;
      fz += c.fz;
      stiffness += c.stiffness;
      if (w == kPiston) {
        piston_force_[i] = -c.fz;  // f_el - F_ad: the plane's normal is -z and friction is horizontal
        piston_stiffness_[i] = 1.5 * c.elastic / (ri - dist);  // dF/d delta of Hertz on the current branch
      }
    }

    plane_contact[i] = static_cast<std::uint8_t>(touching);

    out_fx[i] = fx;
    out_fy[i] = fy;
    out_fz[i] = fz;
    const double im = inv_mass[i];
    acc[0] = std::max(acc[0], stiffness * im);
    if (kick) {  // the step's closing half-kick: this particle's force is complete
      const double a = half * im;
      vx[i] += a * fx;
      vy[i] += a * fy;
      vz[i] += a * fz;
      if (m.exact_drag) drag_decay(p_, i, half, viscosity, fluid_vz);
    }
    // Motion bounds for the dt criteria; std::max drops a NaN, so a non-finite value enters as +inf.
    const double wz = vz[i] - fluid_vz;
    const double v2 = vx[i] * vx[i] + vy[i] * vy[i] + wz * wz;
    const double a2 = (fx * fx + fy * fy + fz * fz) * im * im;
    acc[1] = std::max(acc[1], v2 == v2 ? v2 : kInf);
    acc[2] = std::max(acc[2], a2 == a2 ? a2 : kInf);
  });
  walls::PistonState& ps = st.piston;
  if (piston && domain) {  // the same sums over all processes, in global-id order
    std::vector<Domain::Contribution> parts;
    for (std::size_t i = 0; i < n; ++i)
      if (piston_force_[i] != 0 || piston_stiffness_[i] != 0)
        parts.push_back({p_.id[i], {piston_force_[i], piston_stiffness_[i], piston_stiffness_[i] > 0 ? 1.0 : 0.0}});
    const auto sums = domain->sum_by_id(parts);
    ps.particle_force = sums[0];
    ps.stiffness = sums[1];
    ps.contacts = static_cast<std::int64_t>(sums[2]);
  } else if (piston) {  // sums in index order: the same for every thread count
    ps.particle_force = ps.stiffness = 0;
    ps.contacts = 0;
    for (std::size_t i = 0; i < n; ++i) {
      ps.particle_force += piston_force_[i];
      ps.stiffness += piston_stiffness_[i];
      ps.contacts += piston_stiffness_[i] > 0;
    }
  }
  return {maxima[0], maxima[1], maxima[2]};
}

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
      double xi_x = st.history.xi_x[k], xi_y = st.history.xi_y[k], xi_z = st.history.xi_z[k];
      std::uint8_t unloading = st.history.unloading[k];
      const auto c = evaluate_pair(g, p.vx[i], p.vy[i], p.vz[i], p, j, 0.0, pp, frozen, {xi_x, xi_y, xi_z, unloading});
      const double dist = std::sqrt(g.d2), inv = 1.0 / dist;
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
      const physics::ContactHistory& h = st.walls[w];
      const bool spring = !h.xi_x.empty();
      double xi_x = spring ? h.xi_x[i] : 0.0, xi_y = spring ? h.xi_y[i] : 0.0, xi_z = spring ? h.xi_z[i] : 0.0;
      std::uint8_t unloading = h.unloading[i];
      const auto pp = m.tables.wall(p, i, static_cast<Wall>(w));
      const double wall_vz = w == kPiston ? st.piston.velocity : 0.0;
      const auto c = physics::contact_force({nx, ny, nz, p.radius[i] - dist}, {p.vx[i], p.vy[i], p.vz[i] - wall_vz},
                                            0.0, pp, frozen, {xi_x, xi_y, xi_z, unloading});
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
    const double weight = p.mass[i] * weight_factor[p.species[i]];
    e.gravitational -= weight * (m.gx * p.x[i] + m.gy * p.y[i] + m.gz * p.z[i]);
  }
  // Hertz energy on the current branch: (2/5) beta k_H delta^2.5 = (2/5) delta f_el.
  for_each_contact(st, m, [&](const ContactRecord& c) { e.elastic += 0.4 * c.overlap * c.elastic; });
  return e;
}

}  // namespace sedem
