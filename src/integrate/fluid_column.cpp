// The column coupling's one update (MODEL.md §17): slab sums over the particles' exact sphere–slab parts, continuity,
// the drag of each particle at its share-weighted phi and fluid velocity, the slab momentum balance for dp'/dz, and
// the pressure force -sum_k V_ik dp'/dz_k. Every sum runs in particle index order, then slab order.
#include "integrate/fluid_column.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "analysis/diagnostics.hpp"
#include "core/units.hpp"

namespace sedem {

void FluidColumn::update(const Particles& p, double area, double net_flux) {
  const std::size_t n = p.size();
  const double h = config_.slab_height, mu = config_.viscosity, rho = config_.fluid_density;
  net_flux_ = net_flux;
  double top = 0;
  for (std::size_t i = 0; i < n; ++i) top = std::max(top, p.z[i] + p.radius[i]);
  const std::size_t slabs = n > 0 && top > 0 ? std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(top / h))) : 0;
  const double slab_volume = area * h;  // [m^3]

  // 1. Each particle's parts in the slabs, and the slab sums of solid volume and solid volume flux.
  std::vector<double>& solid = solid_fraction_;
  std::vector<double>& flux = solid_flux_;
  solid.assign(slabs, 0.0);
  flux.assign(slabs, 0.0);
  part_first_.assign(n + 1, 0);
  part_slab_.clear();
  part_volume_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const double vz = p.vz[i];
    analysis::for_each_slab_part(p.z[i], p.radius[i], h, slabs, [&](std::size_t k, double v) {
      part_slab_.push_back(static_cast<std::uint32_t>(k));
      part_volume_.push_back(v);
      solid[k] += v;
      flux[k] += v * vz;
    });
    part_first_[i + 1] = static_cast<std::uint32_t>(part_slab_.size());
  }
  // Continuity: j_s + j_f = J in every slab; the fluid's interstitial velocity u_f = j_f / (1 - phi).
  fluid_flux_.assign(slabs, 0.0);
  interstitial_.assign(slabs, 0.0);
  for (std::size_t k = 0; k < slabs; ++k) {
    solid[k] /= slab_volume;
    flux[k] /= slab_volume;
    fluid_flux_[k] = net_flux - flux[k];
    interstitial_[k] = fluid_flux_[k] / (1 - std::min(solid[k], kMaxSolidFraction));
  }

  // 2. The drag on each particle, F_d = c_i (u_f,i z - v_i), c_i = 3 pi mu0 d_i (1 - phi_i) F(phi_i, Re_i), at its
  // share-weighted phi_i and u_f,i; its z part goes to the fluid of its slabs by the same shares.
  fx_.assign(n, 0.0);
  fy_.assign(n, 0.0);
  fz_.assign(n, 0.0);
  drag_.assign(slabs, 0.0);
  double coefficient_sum = 0;  // sum_i c_i g_i^2 [kg/s]
  tau_min_ = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t b = part_first_[i], e = part_first_[i + 1];
    double counted = 0;
    for (std::uint32_t q = b; q < e; ++q) counted += part_volume_[q];
    if (!(counted > 0)) continue;  // wholly below the floor: no fluid there
    double phi = 0, uf = 0, g = 0;
    for (std::uint32_t q = b; q < e; ++q) {
      const std::size_t k = part_slab_[q];
      const double w = part_volume_[q] / counted;
      const double phi_k = std::min(solid[k], kMaxSolidFraction);
      phi += w * phi_k;
      uf += w * interstitial_[k];
      g += w / (1 - phi_k);
    }
    const double sx = -p.vx[i], sy = -p.vy[i], sz = uf - p.vz[i];  // slip u_f - v [m/s]
    const double d = 2 * p.radius[i];
    const double superficial = (1 - phi) * std::sqrt(sx * sx + sy * sy + sz * sz);  // U [m/s]
    const double re = mu > 0 ? rho * d * superficial / mu : 0.0;
    const double c = 3 * units::pi * mu * d * (1 - phi) * physics::drag_factor(config_.correlation, phi, re);  // [kg/s]
    fx_[i] = c * sx;
    fy_[i] = c * sy;
    fz_[i] = c * sz;
    for (std::uint32_t q = b; q < e; ++q) drag_[part_slab_[q]] += part_volume_[q] / counted * fz_[i];
    coefficient_sum += c * g * g;
    if (c > 0) tau_min_ = std::min(tau_min_, p.mass[i] / c);
  }

  // 3. The slab's fluid at rest in the mean (its inertia neglected): (1 - phi) S h dp'/dz = -(drag on the particles);
  // p' integrated up from the floor.
  gradient_.assign(slabs, 0.0);
  pressure_.assign(slabs + 1, 0.0);
  for (std::size_t k = 0; k < slabs; ++k) {
    gradient_[k] = -drag_[k] / ((1 - std::min(solid[k], kMaxSolidFraction)) * slab_volume);
    pressure_[k + 1] = pressure_[k] + gradient_[k] * h;
  }

  // 4. The pressure force -sum_k V_ik dp'/dz_k: the particles of a slab carry S h dp'/dz in all, drag included.
  total_fz_ = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double push = 0;
    for (std::uint32_t q = part_first_[i]; q < part_first_[i + 1]; ++q) push += part_volume_[q] * gradient_[part_slab_[q]];
    fz_[i] -= push;
    total_fz_ += fz_[i];
  }
  resistance_ = mu > 0 && area > 0 ? coefficient_sum / (mu * area) : 0.0;
  offset_ = pressure_difference() + coefficient_sum / area * net_flux;
}

double FluidColumn::pressure_at(double z) const {
  if (pressure_.empty() || !(z > 0)) return 0.0;
  const double h = config_.slab_height;
  const auto k = static_cast<std::size_t>(z / h);
  if (k >= gradient_.size()) return pressure_.back();
  return pressure_[k] + gradient_[k] * (z - static_cast<double>(k) * h);
}

double FluidColumn::fluid_flux_at(double z) const {
  const double h = config_.slab_height;
  if (fluid_flux_.empty() || z >= static_cast<double>(fluid_flux_.size()) * h) return net_flux_;
  return fluid_flux_[z > 0 ? static_cast<std::size_t>(z / h) : 0];
}

}  // namespace sedem
