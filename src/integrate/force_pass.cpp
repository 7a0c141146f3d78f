// The two parallel loops of the force pass (pairs from their lower index, batched for the vectorized law; then, per
// block of particles, the plane contacts and each particle's sum of body, pair and plane forces, with its half-kick),
// and the piston's sums. The contact visitors are in contact_visitors.cpp.
#include "integrate/force_pass.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <limits>

#include "integrate/block_kernels.hpp"
#include "parallel/for_each.hpp"
#include "physics/body/drag.hpp"
#include "physics/contact/contact_batch.hpp"

namespace sedem {

PassMaxima ForcePass::compute(State& st, const Model& m, const ExternalLoads& loads, Domain* domain, double dt,
                              const HalfKick* kick, const FluidColumn* column) {
  using physics::ContactBatch;
  Particles& p = st.particles;
  const neighbor::PairList& pairs = st.pairs;
  physics::ContactHistory& hist = st.history;
  const Box& box = m.box;
  const std::size_t n = p.size();
  const bool piston = m.planes.has(kPiston);
  physics::LawSettings piston_law = m.law;
  piston_law.switch_velocity = std::max(m.law.switch_velocity, m.piston.band());
  const double piston_position = st.piston.position, piston_velocity = st.piston.velocity;
  const bool simd = m.simd_law;
  pair_force_.resize(pairs.pair_count);
  if (piston && piston_force_.size() != n) {  // a distributed rebuild changes the local particles
    piston_force_.assign(n, 0.0);
    piston_stiffness_.assign(n, 0.0);
  }
  if (m.rotation) {  // one branch per pass: the translation-only path below stays as it was
    const PassMaxima out = compute_rotating(st, m, loads, dt, kick);
    sum_piston(st, m, domain);
    return out;
  }
  auto evaluate = [&](ContactBatch& b, std::size_t count, bool pairs) {
    if (pairs)
      simd ? physics::pair_forces(b, count, m.law, dt) : physics::pair_forces_scalar(b, count, m.law, dt);
    else
      simd ? physics::contact_forces(b, count, m.law, dt) : physics::contact_forces_scalar(b, count, m.law, dt);
  };
  // Arrays through local pointers: through the members the compiler must reload them after every store.
  const double* const x_all = p.x.data();
  const double* const y_all = p.y.data();
  const double* const z_all = p.z.data();
  const double* const radius_all = p.radius.data();
  double* const vx_all = p.vx.data();
  double* const vy_all = p.vy.data();
  double* const vz_all = p.vz.data();
  const std::uint32_t* const offsets_all = pairs.offsets.data();
  const std::uint32_t* const upper_all = pairs.upper.data();
  const std::uint32_t* const neighbors_all = pairs.neighbors.data();
  const std::uint32_t* const slot_all = pairs.slot.data();
  PairForce* const pair_force_all = pair_force_.data();
  // Few pairs touching (a suspension): pass 1 marks which touch and stores only their forces, pass 2 reads only
  // those. Many (a bed): every force is stored and read, no branch per entry (it would be mispredicted). The same
  // bits either way; the choice follows the previous pass's share of touching pairs.
  const bool sparse =
      storage_ == PairStorage::kAuto ? touching_pairs_ * 4 < pairs.pair_count : storage_ == PairStorage::kSparse;
  if (sparse) pair_touching_.resize(pairs.pair_count);
  std::uint8_t* const pair_touching_all = pair_touching_.data();
  if (particle_touching_.size() != n) particle_touching_.assign(n, 0);  // all 0 between passes
  std::uint8_t* const particle_touching_all = particle_touching_.data();
  std::atomic<std::size_t> touching_pairs{0};
  double* const xi_x_all = hist.xi_x.data();
  double* const xi_y_all = hist.xi_y.data();
  double* const xi_z_all = hist.xi_z.data();
  std::uint8_t* const unloading_all = hist.unloading.data();

  // 1. Each pair once, from its lower index, in batches for the vectorized law (bitwise the scalar law of each pair;
  // pairs apart skip it: they give zeros and reset the history, written only if set: most pairs are not). The pairs
  // of a row are numbered after those of the rows before it, so a thread writes the forces and histories of its own
  // rows' pairs only, a contiguous range: the other side reads the force in the gather below.
  const physics::PairParams* uniform = m.tables.uniform_pair();
  // The pass over a range of rows, compiled for each storage and boundary kind: no test of either per pair, and the
  // run's settings in locals rather than behind the references of the closure.
  auto pair_pass = [&]<bool kSparse, bool kPeriodic>(std::size_t begin, std::size_t end) {
    const physics::PairParams* const uniform_params = uniform;
    const Box periodic_box{box.width, true};
    auto wrap = [&periodic_box](double d) { return kPeriodic ? wrap_delta(d, periodic_box) : d; };
    const double* __restrict x = x_all;
    const double* __restrict y = y_all;
    const double* __restrict z = z_all;
    const double* __restrict radius = radius_all;
    double* __restrict vx = vx_all;
    double* __restrict vy = vy_all;
    double* __restrict vz = vz_all;
    const std::uint32_t* __restrict offsets = offsets_all;
    const std::uint32_t* __restrict upper = upper_all;
    const std::uint32_t* __restrict neighbors = neighbors_all;
    const std::uint32_t* __restrict slot = slot_all;
    PairForce* __restrict pair_force = pair_force_all;
    std::uint8_t* __restrict pair_touching = pair_touching_all;
    std::uint8_t* const particle_touching = particle_touching_all;  // also set by other members (j of their rows)
    double* __restrict xi_x = xi_x_all;
    double* __restrict xi_y = xi_y_all;
    double* __restrict xi_z = xi_z_all;
    std::uint8_t* __restrict unloading = unloading_all;
    ContactBatch b;  // this range's scratch (about 17 kB, on the member's stack)
    b.uniform = uniform_params;
    std::uint32_t entry[ContactBatch::kLanes];  // the pair of each lane
    std::size_t count = 0, touching = 0;
    auto flush = [&] {
      evaluate(b, count, true);
      touching += count;
      for (std::size_t l = 0; l < count; ++l) {
        const std::uint32_t s = entry[l];
        pair_force[s] = {b.fx[l], b.fy[l], b.fz[l], b.stiffness[l]};
        if constexpr (kSparse) pair_touching[s] = 1;
        xi_x[s] = b.xi_x[l];
        xi_y[s] = b.xi_y[l];
        xi_z[s] = b.xi_z[l];
        unloading[s] = b.unloading[l] != 0;
      }
      count = 0;
    };
    for (std::size_t i = begin; i < end; ++i) {
      const double xi = x[i], yi = y[i], zi = z[i], ri = radius[i];  // its velocity only for touching pairs
      const std::uint32_t row_end = offsets[i + 1];
      // The row's pairs have consecutive slots (link_pairs numbers them in list order).
      std::uint32_t s = upper[i] < row_end ? slot[upper[i]] : 0;
      for (std::uint32_t k = upper[i]; k < row_end; ++k, ++s) {
        const std::uint32_t j = neighbors[k];
        const double dx = wrap(xi - x[j]), dy = wrap(yi - y[j]), dz = zi - z[j];
        const double d2 = dx * dx + dy * dy + dz * dz, reach = ri + radius[j];
        if (!(d2 < reach * reach)) {  // apart: what the law gives such a lane (+0, a reset history), without it
          if constexpr (kSparse)
            pair_touching[s] = 0;
          else
            pair_force[s] = {0.0, 0.0, 0.0, 0.0};
          if ((unloading[s] != 0) | (xi_x[s] != 0) | (xi_y[s] != 0) | (xi_z[s] != 0)) {
            xi_x[s] = xi_y[s] = xi_z[s] = 0.0;
            unloading[s] = 0;
          }
          continue;
        }
        if constexpr (kSparse) {  // both touch a pair: the same byte from whichever member, in any order
          std::atomic_ref<std::uint8_t>(particle_touching[i]).store(1, std::memory_order_relaxed);
          std::atomic_ref<std::uint8_t>(particle_touching[j]).store(1, std::memory_order_relaxed);
        }
        b.dx[count] = dx;
        b.dy[count] = dy;
        b.dz[count] = dz;
        b.d2[count] = d2;
        b.reach[count] = reach;
        b.vx[count] = vx[i] - vx[j];
        b.vy[count] = vy[i] - vy[j];
        b.vz[count] = vz[i] - vz[j];
        b.xi_x[count] = xi_x[s];
        b.xi_y[count] = xi_y[s];
        b.xi_z[count] = xi_z[s];
        b.unloading[count] = unloading[s];
        if (!uniform_params) b.set_params(count, m.tables.pair(p, i, j));
        entry[count] = s;
        if (++count == ContactBatch::kLanes) flush();
      }
    }
    if (count > 0) flush();
    touching_pairs.fetch_add(touching, std::memory_order_relaxed);
  };
  parallel::for_each_range(n, [&](std::size_t begin, std::size_t end) {
    if (sparse)
      box.periodic ? pair_pass.template operator()<true, true>(begin, end)
                   : pair_pass.template operator()<true, false>(begin, end);
    else
      box.periodic ? pair_pass.template operator()<false, true>(begin, end)
                   : pair_pass.template operator()<false, false>(begin, end);
  });
  touching_pairs_ = touching_pairs.load();

  // 2. Per block of particles: the plane contacts (batched for the vectorized law, the piston's by the scalar law
  // with its own dead band), then each particle's sum in a fixed order: body forces, its row's pair forces in row
  // order (the negated force of the other side is bitwise what its own evaluation would give: the law is odd), its
  // planes in plane order. Then the half-kick and the maxima for the time-step criteria.
  const double* const mass_all = p.mass.data();
  const double* const inv_mass_all = p.inv_mass.data();
  const std::int32_t* const species_all = p.species.data();
  const double* const weight_factor_all = m.tables.weight_factors().data();
  double* const out_fx_all = p.fx.data();
  double* const out_fy_all = p.fy.data();
  double* const out_fz_all = p.fz.data();
  const bool has_external = !loads.empty();
  const double gx = m.gx, gy = m.gy, gz = m.gz, fluid_vz = m.fluid.velocity_z();
  // Under the column coupling the fluid's whole force comes from the column (drag and pressure), none from mu(C).
  const double drag_mu = m.exact_drag || column ? 0.0 : m.fluid.viscosity();
  const double* const column_fx_all = column ? column->force_x().data() : nullptr;
  const double* const column_fy_all = column ? column->force_y().data() : nullptr;
  const double* const column_fz_all = column ? column->force_z().data() : nullptr;
  const std::uint8_t* const ghost_all = st.ghost.empty() ? nullptr : st.ghost.data();
  auto& walls = st.walls;
  const double half = kick ? kick->half : 0.0;
  const double viscosity = m.fluid.viscosity();
  const bool exact_drag = m.exact_drag;
  constexpr std::size_t kBlock = 64;  // particles per block (32: 1.017x the bed's wall time)
  // The sweep over a range of blocks, compiled for each storage kind; the run's settings in locals rather than
  // behind the references of the closure.
  auto gather = [&]<bool kSparse>(std::size_t begin, std::size_t end, std::array<double, 3>& acc_out) {
    physics::PairParams wall_params[kWallCount] = {};  // one species of one size: each plane's, for every particle
    for (int w = 0; uniform && n > 0 && w < kWallCount; ++w) wall_params[w] = m.tables.wall(p, 0, static_cast<Wall>(w));
    const double h = half, mu = drag_mu, v_fluid = fluid_vz, g_x = gx, g_y = gy, g_z = gz;
    const double piston_z = piston_position, drag_viscosity = viscosity;
    const bool kicks = kick != nullptr, decays = exact_drag, external = has_external;
    const double* __restrict radius = radius_all;
    double* __restrict vx = vx_all;
    double* __restrict vy = vy_all;
    double* __restrict vz = vz_all;
    const std::uint32_t* __restrict offsets = offsets_all;
    const PairForce* __restrict pair_force = pair_force_all;
    const std::uint8_t* __restrict pair_touching = pair_touching_all;
    std::uint8_t* __restrict particle_touching = particle_touching_all;
    const std::uint32_t* __restrict upper = upper_all;
    const std::uint32_t* __restrict slot = slot_all;
    const double* __restrict mass = mass_all;
    const double* __restrict inv_mass = inv_mass_all;
    const std::int32_t* __restrict species = species_all;
    const double* __restrict weight_factor = weight_factor_all;
    double* __restrict out_fx = out_fx_all;
    double* __restrict out_fy = out_fy_all;
    double* __restrict out_fz = out_fz_all;
    const std::uint8_t* __restrict ghost = ghost_all;
    double acc[3] = {acc_out[0], acc_out[1], acc_out[2]};  // in registers: acc_out may alias the arrays
    ContactBatch b;
    std::uint32_t lane_at[ContactBatch::kLanes];     // (block slot << 3) | plane of each lane
    std::uint32_t lane_entry[ContactBatch::kLanes];  // its entry in the plane's history
    PairForce plane_force[kWallCount][kBlock];
    std::uint8_t touching[kBlock];
    double sum_x[kBlock], sum_y[kBlock], sum_z[kBlock], sum_k[kBlock];  // each particle's force and sum k
    double bound_k[kBlock], bound_v[kBlock], bound_a[kBlock];           // its terms of the maxima
    // Each plane's first entry in this range: the planes keep entries for their near particles only, in slot order.
    std::size_t cursor[kWallCount] = {};
    for (int q = 0; q < m.planes.active_count; ++q) {
      const std::vector<std::uint32_t>& near = walls[m.planes.active[q]].particle;
      cursor[m.planes.active[q]] =
          static_cast<std::size_t>(std::lower_bound(near.begin(), near.end(), begin) - near.begin());
    }
    for (std::size_t b0 = begin; b0 < end; b0 += kBlock) {
      const std::size_t b1 = std::min(end, b0 + kBlock);
      std::size_t count = 0;
      auto flush = [&] {
        evaluate(b, count, false);
        for (std::size_t l = 0; l < count; ++l) {
          const std::size_t s = lane_at[l] >> 3, e = lane_entry[l];
          const int w = static_cast<int>(lane_at[l] & 7);
          plane_force[w][s] = {b.fx[l], b.fy[l], b.fz[l], b.stiffness[l]};
          physics::ContactHistory& h = walls[w].history;
          h.unloading[e] = b.unloading[l] != 0;
          if (!h.xi_x.empty()) {
            h.xi_x[e] = b.xi_x[l];
            h.xi_y[e] = b.xi_y[l];
            h.xi_z[e] = b.xi_z[l];
          }
        }
        count = 0;
      };
      for (std::size_t s = 0; s < b1 - b0; ++s) touching[s] = 0;
      if (piston)
        for (std::size_t i = b0; i < b1; ++i) piston_force_[i] = piston_stiffness_[i] = 0.0;
      // Each plane's near particles in the block (most particles of a suspension are near none, and one at a wall
      // of a bed near one or two of its five planes); the order of the lanes changes no result: each contact has
      // its own force slot and history.
      for (int q = 0; q < m.planes.active_count; ++q) {
        const int w = m.planes.active[q];
        const unsigned bit = 1u << w;
        physics::PlaneHistory& plane = walls[w];
        physics::ContactHistory& h = plane.history;
        const bool spring = plane.spring;
        const std::uint32_t* const near = plane.particle.data();
        const std::size_t near_count = plane.particle.size();
        for (std::size_t& e = cursor[w]; e < near_count && near[e] < b1; ++e) {
          const std::size_t i = near[e];
          double dist, nx, ny, nz;
          walls::plane_geometry(p, i, static_cast<Wall>(w), box, piston_z, dist, nx, ny, nz);
          const double ri = radius[i];
          if (dist >= ri) {  // apart: reset the history (written only if set)
            if (h.unloading[e]) h.unloading[e] = 0;
            if (spring && (h.xi_x[e] != 0 || h.xi_y[e] != 0 || h.xi_z[e] != 0)) h.xi_x[e] = h.xi_y[e] = h.xi_z[e] = 0.0;
            continue;
          }
          touching[i - b0] |= bit;
          if (w == kPiston) {  // the piston face moves; its dead band covers its reply to a switch
            double none_x = 0, none_y = 0, none_z = 0;
            const auto c = physics::contact_force({nx, ny, nz, ri - dist}, {vx[i], vy[i], vz[i] - piston_velocity}, dt,
                                                  m.tables.wall(p, i, kPiston), piston_law,
                                                  {spring ? h.xi_x[e] : none_x, spring ? h.xi_y[e] : none_y,
                                                   spring ? h.xi_z[e] : none_z, h.unloading[e]});
            plane_force[w][i - b0] = {c.fx, c.fy, c.fz, c.stiffness};
            piston_force_[i] = -c.fz;  // f_el - F_ad: the plane's normal is -z and friction is horizontal
            piston_stiffness_[i] = 1.5 * c.elastic / (ri - dist);  // dF/d delta of Hertz on the current branch
            continue;
          }
          b.nx[count] = nx;
          b.ny[count] = ny;
          b.nz[count] = nz;
          b.delta[count] = ri - dist;
          b.vx[count] = vx[i];
          b.vy[count] = vy[i];
          b.vz[count] = vz[i];
          b.xi_x[count] = spring ? h.xi_x[e] : 0.0;
          b.xi_y[count] = spring ? h.xi_y[e] : 0.0;
          b.xi_z[count] = spring ? h.xi_z[e] : 0.0;
          b.unloading[count] = h.unloading[e];
          b.set_params(count, uniform ? wall_params[w] : m.tables.wall(p, i, static_cast<Wall>(w)));
          lane_at[count] = static_cast<std::uint32_t>(((i - b0) << 3) | static_cast<std::size_t>(w));
          lane_entry[count] = static_cast<std::uint32_t>(e);
          if (++count == ContactBatch::kLanes) flush();
        }
      }
      if (count > 0) flush();

      // Each particle's sum in three sweeps of the block, the same operations in the same order as one loop: the
      // body forces (no branch: vectorized), the pairs and planes of the particles that have any, then the
      // half-kick and the maxima (vectorized but for the exact split drag).
      const std::size_t len = b1 - b0;
      for (std::size_t s = 0; s < len; ++s) {
        const std::size_t i = b0 + s;
        const double weight = mass[i] * weight_factor[species[i]];
        const double drag = physics::stokes_coefficient(mu, radius[i]);
        sum_x[s] = weight * g_x - drag * vx[i];
        sum_y[s] = weight * g_y - drag * vy[i];
        sum_z[s] = weight * g_z - drag * (vz[i] - v_fluid);
        sum_k[s] = 0.0;
      }
      if (external)
        for (std::size_t s = 0; s < len; ++s) {
          sum_x[s] += loads.fx[b0 + s];
          sum_y[s] += loads.fy[b0 + s];
          sum_z[s] += loads.fz[b0 + s];
        }
      if (column_fx_all)
        for (std::size_t s = 0; s < len; ++s) {
          sum_x[s] += column_fx_all[b0 + s];
          sum_y[s] += column_fy_all[b0 + s];
          sum_z[s] += column_fz_all[b0 + s];
        }
      for (std::size_t s = 0; s < len; ++s) {
        const std::size_t i = b0 + s;
        // Sparse: whether any pair of its row touches (pass 1 marked both particles); cleared for the next pass.
        const bool pairs_touch = !kSparse || particle_touching[i];
        if constexpr (kSparse) particle_touching[i] = 0;
        if (ghost && ghost[i]) continue;  // its owner computes its force (its row here lacks the pairs beyond the halo)
        const unsigned touched = touching[s];
        const std::uint32_t split = upper[i], row_end = offsets[i + 1];
        // The lower entries: the pair was evaluated from the other side, this side takes the negative. A pair
        // apart has a +0 force: x - 0 is x, and x + 0 only turns a -0 into +0, wherever it comes in the sum, so
        // the upper entries apart add one +0 after the row (the bits of adding theirs in place). A row with no
        // pair touching (sparse passes) is not read: only that +0, if it has upper entries.
        bool plus_zero = !pairs_touch && split < row_end;
        if (!pairs_touch && !touched) {  // nothing touches it (most of a suspension): no branch on the +0
          const double zero = std::bit_cast<double>(std::uint64_t{!plus_zero} << 63);  // x + -0 is x
          sum_x[s] += zero;
          sum_y[s] += zero;
          sum_z[s] += zero;
          continue;
        }
        double fx = sum_x[s], fy = sum_y[s], fz = sum_z[s], stiffness = 0;
        if (pairs_touch) {
          for (std::uint32_t k = offsets[i]; k < split; ++k) {
            const std::uint32_t slot_k = slot[k];
            if (kSparse && !pair_touching[slot_k]) continue;
            const PairForce& f = pair_force[slot_k];
            fx -= f.fx;
            fy -= f.fy;
            fz -= f.fz;
            stiffness += f.k;
          }
          for (std::uint32_t k = split; k < row_end; ++k) {
            const std::uint32_t slot_k = slot[k];
            if (kSparse && !pair_touching[slot_k]) {
              plus_zero = true;
              continue;
            }
            const PairForce& f = pair_force[slot_k];
            fx += f.fx;
            fy += f.fy;
            fz += f.fz;
            stiffness += f.k;
          }
        }
        if (plus_zero) {
          fx += 0.0;
          fy += 0.0;
          fz += 0.0;
        }
        for (unsigned left = touched; left != 0; left &= left - 1) {  // its planes in Wall order, as m.planes.active
          const PairForce& f = plane_force[std::countr_zero(left)][s];
          fx += f.fx;
          fy += f.fy;
          fz += f.fz;
          stiffness += f.k;
        }
        sum_x[s] = fx;
        sum_y[s] = fy;
        sum_z[s] = fz;
        sum_k[s] = stiffness;
      }
      // The force, the half-kick (each particle's force is complete) and the motion bounds for the dt criteria, over
      // count particles from block slot s: vectorized (block_kernels.hpp).
      auto finish = [&](std::size_t s, std::size_t count) {
        const std::size_t i = b0 + s;
        auto run = [&]<bool kKick>() {
          block_kick_and_bounds<kKick>(count, sum_x + s, sum_y + s, sum_z + s, sum_k + s, out_fx + i, out_fy + i,
                                       out_fz + i, vx + i, vy + i, vz + i, inv_mass + i, h, v_fluid, bound_k + s,
                                       bound_v + s, bound_a + s);
        };
        kicks ? run.template operator()<true>() : run.template operator()<false>();
      };
      if (decays) {  // one particle at a time: the exact drag's decay (and a ghost's owner computes its force)
        for (std::size_t s = 0; s < len; ++s) {
          const std::size_t i = b0 + s;
          if (ghost && ghost[i]) {
            bound_k[s] = bound_v[s] = bound_a[s] = 0.0;
            continue;
          }
          finish(s, 1);
          if (kicks && decays) {  // after the kick, and the speed bound of the decayed velocity
            decay_towards_fluid(vx[i], vy[i], vz[i], drag_decay_factor(radius[i], inv_mass[i], h, drag_viscosity),
                                v_fluid);
            bound_v[s] = speed_bound(vx[i], vy[i], vz[i], v_fluid);
          }
        }
      } else if (ghost) {  // the runs of owned particles between the ghosts, whose owners compute their forces
        for (std::size_t s = 0; s < len;) {
          if (ghost[b0 + s]) {
            bound_k[s] = bound_v[s] = bound_a[s] = 0.0;
            ++s;
            continue;
          }
          std::size_t e = s + 1;
          while (e < len && !ghost[b0 + e]) ++e;
          finish(s, e - s);
          s = e;
        }
      } else {
        finish(0, len);
      }
      acc[0] = block_max(bound_k, len, acc[0]);
      acc[1] = block_max(bound_v, len, acc[1]);
      acc[2] = block_max(bound_a, len, acc[2]);
    }
    for (int c = 0; c < 3; ++c) acc_out[c] = acc[c];
  };
  const auto maxima = parallel::max_reduce_range<3>(
      n, {0.0, 0.0, 0.0}, [&](std::size_t begin, std::size_t end, std::array<double, 3>& acc) {
        sparse ? gather.template operator()<true>(begin, end, acc) : gather.template operator()<false>(begin, end, acc);
      });
  sum_piston(st, m, domain);
  return {maxima[0], maxima[1], maxima[2]};
}

void ForcePass::sum_piston(State& st, const Model& m, Domain* domain) const {
  const Particles& p = st.particles;
  const std::size_t n = p.size();
  const bool piston = m.planes.has(kPiston);
  walls::PistonState& ps = st.piston;
  if (piston && domain) {  // the same sums over all processes, in global-id order
    std::vector<Domain::Contribution> parts;
    for (std::size_t i = 0; i < n; ++i)
      if (piston_force_[i] != 0 || piston_stiffness_[i] != 0)
        parts.push_back({p.id[i], {piston_force_[i], piston_stiffness_[i], piston_stiffness_[i] > 0 ? 1.0 : 0.0}});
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
}

}  // namespace sedem
