// The column coupling's one update (MODEL.md §17): slab sums over the particles' exact sphere–slab parts, continuity,
// the drag of each particle at its share-weighted phi and fluid velocity, the slab momentum balance for dp'/dz, and
// the pressure force -sum_k V_ik dp'/dz_k. Every sum over particles is in fixed point (exact: independent of the order,
// the thread count and the rank count), reduced over the processes of a distributed run; sums over slabs run in slab
// order.
#include "integrate/fluid_column.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "analysis/diagnostics.hpp"
#include "core/units.hpp"
#include "integrate/domain.hpp"

namespace sedem {

void FluidColumn::update(const Particles& p, const std::vector<std::uint8_t>& ghost, double area, double net_flux,
                         Domain* domain) {
  const std::size_t n = p.size();
  const double h = config_.slab_height, mu = config_.viscosity, rho = config_.fluid_density;
  auto owned = [&](std::size_t i) { return ghost.empty() || ghost[i] == 0; };
  net_flux_ = net_flux;
  // 0. What every process must agree on before the sums: the highest particle top (the slabs), and bounds on the
  // terms of the volume and flux sums (their fixed-point scales): a part's volume is at most its sphere's.
  std::array<double, 3> bound{0, 0, 0};  // top [m], max V_i [m^3], max V_i |v_z,i| [m^4/s]
  for (std::size_t i = 0; i < n; ++i) {
    if (!owned(i)) continue;
    const double r = p.radius[i], volume = 4.0 / 3.0 * units::pi * r * r * r;
    bound[0] = std::max(bound[0], p.z[i] + r);
    bound[1] = std::max(bound[1], volume);
    bound[2] = std::max(bound[2], volume * std::abs(p.vz[i]));
  }
  if (domain) domain->max(bound.data(), 3);
  const double top = bound[0];
  const std::size_t slabs = top > 0 ? std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(top / h))) : 0;
  const double slab_volume = area * h;  // [m^3]
  const int e_volume = parallel::fixed_exponent(bound[1]), e_flux = parallel::fixed_exponent(bound[2]);

  // 1. Each particle's parts in the slabs, and the slab sums of solid volume and solid volume flux.
  sums_.assign(2 * slabs, 0);  // volume of slab k at k, flux at slabs + k
  part_first_.assign(n + 1, 0);
  part_slab_.clear();
  part_volume_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (owned(i)) {
      const double vz = p.vz[i];
      analysis::for_each_slab_part(p.z[i], p.radius[i], h, slabs, [&](std::size_t k, double v) {
        part_slab_.push_back(static_cast<std::uint32_t>(k));
        part_volume_.push_back(v);
        sums_[k] += parallel::to_fixed(v, e_volume);
        sums_[slabs + k] += parallel::to_fixed(v * vz, e_flux);
      });
    }
    part_first_[i + 1] = static_cast<std::uint32_t>(part_slab_.size());
  }
  if (domain) domain->sum_fixed(sums_);
  // Continuity: j_s + j_f = J in every slab; the fluid's interstitial velocity u_f = j_f / (1 - phi).
  std::vector<double>& solid = solid_fraction_;
  solid.assign(slabs, 0.0);
  solid_flux_.assign(slabs, 0.0);
  fluid_flux_.assign(slabs, 0.0);
  interstitial_.assign(slabs, 0.0);
  for (std::size_t k = 0; k < slabs; ++k) {
    solid[k] = parallel::from_fixed(sums_[k], e_volume) / slab_volume;
    solid_flux_[k] = parallel::from_fixed(sums_[slabs + k], e_flux) / slab_volume;
    fluid_flux_[k] = net_flux - solid_flux_[k];
    interstitial_[k] = fluid_flux_[k] / (1 - std::min(solid[k], kMaxSolidFraction));
  }

  // 2. The drag on each particle, F_d = c_i (u_f,i z - v_i), c_i = 3 pi mu0 d_i (1 - phi_i) F(phi_i, Re_i), at its
  // share-weighted phi_i and u_f,i; its z part goes to the fluid of its slabs by the same shares.
  fx_.assign(n, 0.0);
  fy_.assign(n, 0.0);
  fz_.assign(n, 0.0);
  part_drag_.assign(part_slab_.size(), 0.0);
  coefficient_.assign(n, 0.0);
  std::array<double, 3> most{0, 0, -std::numeric_limits<double>::infinity()};  // max |part drag|, max c g^2, -tau_min
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t b = part_first_[i], e = part_first_[i + 1];
    double counted = 0;
    for (std::uint32_t q = b; q < e; ++q) counted += part_volume_[q];
    if (!(counted > 0)) continue;  // a ghost, or wholly below the floor: no fluid there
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
    for (std::uint32_t q = b; q < e; ++q) {
      part_drag_[q] = part_volume_[q] / counted * fz_[i];
      most[0] = std::max(most[0], std::abs(part_drag_[q]));
    }
    coefficient_[i] = c * g * g;
    most[1] = std::max(most[1], coefficient_[i]);
    if (c > 0) most[2] = std::max(most[2], -p.mass[i] / c);
  }
  if (domain) domain->max(most.data(), 3);
  tau_min_ = -most[2];
  const int e_drag = parallel::fixed_exponent(most[0]), e_coefficient = parallel::fixed_exponent(most[1]);
  sums_.assign(slabs + 1, 0);  // the drag on the fluid of slab k at k, sum_i c_i g_i^2 at slabs
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t q = part_first_[i]; q < part_first_[i + 1]; ++q)
      sums_[part_slab_[q]] += parallel::to_fixed(part_drag_[q], e_drag);
    sums_[slabs] += parallel::to_fixed(coefficient_[i], e_coefficient);
  }
  if (domain) domain->sum_fixed(sums_);
  drag_.assign(slabs, 0.0);
  for (std::size_t k = 0; k < slabs; ++k) drag_[k] = parallel::from_fixed(sums_[k], e_drag);
  const double coefficient_sum = parallel::from_fixed(sums_[slabs], e_coefficient);  // sum_i c_i g_i^2 [kg/s]

  // 3. The slab's fluid at rest in the mean (its inertia neglected): (1 - phi) S h dp'/dz = -(drag on the particles);
  // p' integrated up from the floor. The particles' fluid force sums per slab to drag - (solid volume) dp'/dz.
  gradient_.assign(slabs, 0.0);
  pressure_.assign(slabs + 1, 0.0);
  total_fz_ = 0;
  for (std::size_t k = 0; k < slabs; ++k) {
    gradient_[k] = -drag_[k] / ((1 - std::min(solid[k], kMaxSolidFraction)) * slab_volume);
    pressure_[k + 1] = pressure_[k] + gradient_[k] * h;
    total_fz_ += drag_[k] - solid[k] * slab_volume * gradient_[k];
  }

  // 4. The pressure force -sum_k V_ik dp'/dz_k on each owned particle: those of a slab carry S h dp'/dz in all, drag
  // included.
  for (std::size_t i = 0; i < n; ++i) {
    double push = 0;
    for (std::uint32_t q = part_first_[i]; q < part_first_[i + 1]; ++q) push += part_volume_[q] * gradient_[part_slab_[q]];
    fz_[i] -= push;
  }
  resistance_ = mu > 0 && area > 0 ? coefficient_sum / (mu * area) : 0.0;
  offset_ = pressure_difference() + coefficient_sum / area * net_flux;
}

void FluidColumn::take_slabs(const FluidColumn& other) {
  *this = other;
  for (auto* v : {&fx_, &fy_, &fz_, &part_volume_, &part_drag_, &coefficient_}) v->clear();
  part_first_.clear();
  part_slab_.clear();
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
