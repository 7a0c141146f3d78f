// Setup of the species tables, the force loop over the full pair list and the planes, and the
// velocity-Verlet step: half-kick -> drift -> contact detection -> forces -> half-kick (PHYSICS.md §2).
#include "integrate/system.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "analysis/diagnostics.hpp"
#include "core/error.hpp"

#include "physics/body/drag.hpp"
#include "parallel/for_each.hpp"
#include "physics/contact/effective.hpp"

namespace sedem {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Unlike-species mixing of B, k_fr and K_ad: geometric mean (equal species keep their own value).
double mix(double a, double b) { return a == b ? a : std::sqrt(a * b); }

}  // namespace

System::System(const Scenario& s, Particles particles) : p_(std::move(particles)) {
  const std::size_t n = p_.size();
  box_ = {s.width, s.lateral == "periodic"};
  ns_ = std::max<int>(1, static_cast<int>(s.species.size()));
  auto material = [&](int a) -> const Material& {
    return s.species.empty() ? s.material : s.species[static_cast<std::size_t>(a)].material;
  };

  // Masses from the species densities.
  for (std::size_t i = 0; i < n; ++i) {
    const double r = p_.radius[i];
    p_.mass[i] = material(p_.species[i]).density * (4.0 / 3.0) * units::pi * r * r * r;
    p_.inv_mass[i] = 1.0 / p_.mass[i];
  }

  // Pair and wall tables (§3).
  e_eff_.resize(ns_ * ns_);
  g8_eff_ = restitution_ = friction_ = adhesion_ = e_eff_;
  wall_e_eff_.resize(ns_);
  wall_g8_eff_ = species_restitution_ = weight_factor_ = wall_e_eff_;
  for (int a = 0; a < ns_; ++a) {
    const Material& ma = material(a);
    for (int b = 0; b < ns_; ++b) {
      const Material& mb = material(b);
      const int k = a * ns_ + b;
      e_eff_[k] = physics::effective_youngs(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio);
      g8_eff_[k] = 8 * physics::effective_shear(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio);
      restitution_[k] = mix(ma.restitution_energy, mb.restitution_energy);
      friction_[k] = mix(ma.friction, mb.friction);
      adhesion_[k] = mix(ma.adhesion, mb.adhesion);
    }
    const double e = ma.youngs_modulus, nu = ma.poisson_ratio;
    if (s.rigid_walls) {
      wall_e_eff_[a] = e / (1 - nu * nu);
      wall_g8_eff_[a] = 8 * physics::shear_modulus(e, nu) / (2 - nu);
    } else {
      wall_e_eff_[a] = physics::effective_youngs(e, nu, e, nu);
      wall_g8_eff_[a] = 8 * physics::effective_shear(e, nu, e, nu);
    }
    species_restitution_[a] = ma.restitution_energy;
    weight_factor_[a] = s.buoyancy ? (ma.density - s.fluid_density) / ma.density : 1.0;
  }
  paper_hertz_ = s.hertz == "paper";
  bottom_adhesion_ = s.bottom_adhesion;
  const bool piston = s.piston_mode != "none";
  wall_active_ = {true, !box_.periodic, !box_.periodic, !box_.periodic, !box_.periodic, piston};
  wall_friction_ = {s.bottom_friction, s.side_wall_friction, s.side_wall_friction, s.side_wall_friction,
                    s.side_wall_friction, std::max(0.0, s.piston_friction)};
  for (int w = 0; w < kWallCount; ++w) {
    if (!wall_active_[w]) continue;
    walls_[w].unloading.assign(n, 0);
    if (wall_friction_[w] > 0) {
      walls_[w].xi_x.assign(n, 0.0);
      walls_[w].xi_y.assign(n, 0.0);
      walls_[w].xi_z.assign(n, 0.0);
    }
  }

  // Piston (§8): starts at rest at z_p(0).
  piston_mode_ = s.piston_mode;
  press_ = s.piston_pressure;
  outlet_ = s.outlet_pressure;
  filter_resistance_ = s.filter_resistance;
  piston_mass_ = s.piston_mass;
  cake_interval_ = s.cake_interval;
  piston_.position = piston ? s.piston_start : kInf;
  if (piston) {
    piston_force_.assign(n, 0.0);
    piston_stiffness_.assign(n, 0.0);
  }

  // Fluid (§7): domain-average concentration (below the piston, if any) unless fixed, Krieger–Dougherty viscosity.
  solid_volume_ = 0;
  double r2 = 0, r3 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    solid_volume_ += p_.mass[i] / material(p_.species[i]).density;
    r2 += p_.radius[i] * p_.radius[i];
    r3 += p_.radius[i] * p_.radius[i] * p_.radius[i];
  }
  sauter_radius_ = r2 > 0 ? r3 / r2 : 0.0;  // r_s of Kozeny–Carman: r, or r32 for several sizes
  mu0_ = s.viscosity;
  base_viscosity_ = s.viscosity;
  concentration_cap_ = s.concentration_cap;
  krieger_ = s.viscosity_model != "constant";
  domain_concentration_ = !s.fixed_concentration;
  concentration_ = s.fixed_concentration ? *s.fixed_concentration
                                         : solid_volume_ / (s.width * s.width * (piston ? s.piston_start : s.height));
  viscosity_ = krieger_ ? physics::krieger_dougherty(s.viscosity, concentration_, s.concentration_cap) : s.viscosity;
  fluid_vz_ = s.fluid_velocity_z;
  exact_drag_ = s.exact_drag;
  gx_ = s.g * std::sin(s.tilt);
  gz_ = -s.g * std::cos(s.tilt);

  // Reference settling speed (largest particle) sets the switch dead band v_h = switch_band * v_t (§4).
  max_radius_ = 0;
  std::vector<double> species_rmax(ns_, 0.0), species_rmin(ns_, kInf);
  for (std::size_t i = 0; i < n; ++i) {
    const int a = p_.species[i];
    species_rmax[a] = std::max(species_rmax[a], p_.radius[i]);
    species_rmin[a] = std::min(species_rmin[a], p_.radius[i]);
    max_radius_ = std::max(max_radius_, p_.radius[i]);
  }
  v_settle_ = 0;
  for (int a = 0; a < ns_; ++a) {
    if (species_rmax[a] <= 0 || viscosity_ <= 0) continue;
    const Material& m = material(a);
    const double drho = s.buoyancy ? m.density - s.fluid_density : m.density;
    v_settle_ = std::max(v_settle_, physics::stokes_velocity(species_rmax[a], drho, s.g, viscosity_));
  }
  law_.switch_velocity = s.switch_band * v_settle_;
  switch_band_on_ = s.switch_band > 0;
  min_restitution_ = 1;
  for (int a = 0; a < ns_; ++a) min_restitution_ = std::min(min_restitution_, species_restitution_[a]);
  tangential_damping_ = s.tangential_damping;
  chatter_guard_ = s.switch_band > 0 ? s.chatter_guard : 0.0;  // switch_band = 0 is the paper's literal switch
  law_.regularized_friction = s.friction_model == "regularized";
  law_.regularization_velocity = s.regularization_velocity;
  skin_ = s.skin;

  // Constants of the time-step criteria (§9): smallest m*, stiffest k_H over pair types and planes.
  double m_min = kInf;
  tau_factor_min_ = kInf;  // min m / (6 pi r): tau_min = tau_factor_min / mu(C)
  for (std::size_t i = 0; i < n; ++i) {
    m_min = std::min(m_min, p_.mass[i]);
    tau_factor_min_ = std::min(tau_factor_min_, p_.mass[i] / physics::stokes_coefficient(1.0, p_.radius[i]));
  }
  tau_min_ = viscosity_ > 0 ? tau_factor_min_ / viscosity_ : kInf;
  m_eff_min_ = 0.5 * m_min;
  k_hertz_max_ = 0;
  for (int a = 0; a < ns_; ++a) {
    if (species_rmax[a] <= 0) continue;
    k_hertz_max_ = std::max(k_hertz_max_, physics::hertz_stiffness(wall_e_eff_[a], species_rmax[a], paper_hertz_));
    for (int b = 0; b < ns_; ++b) {
      if (species_rmax[b] <= 0) continue;
      const double r_eff = physics::effective_radius(species_rmax[a], species_rmax[b]);
      k_hertz_max_ = std::max(k_hertz_max_, physics::hertz_stiffness(e_eff_[a * ns_ + b], r_eff, paper_hertz_));
    }
  }
  // Contact parameters of species with a single radius are fixed: tabulate them once.
  species_radius_.assign(ns_, 0.0);
  for (int a = 0; a < ns_; ++a)
    if (species_rmax[a] == species_rmin[a]) species_radius_[a] = species_rmax[a];
  pair_table_.resize(ns_ * ns_);
  wall_table_.resize(ns_ * kWallCount);
  for (int a = 0; a < ns_; ++a) {
    const double ra = species_radius_[a];
    if (ra <= 0) continue;
    const double ma = material(a).density * (4.0 / 3.0) * units::pi * ra * ra * ra;
    for (int b = 0; b < ns_; ++b) {
      const double rb = species_radius_[b];
      if (rb <= 0) continue;
      const double mb = material(b).density * (4.0 / 3.0) * units::pi * rb * rb * rb;
      const int k = a * ns_ + b;
      pair_table_[k] = make_params(e_eff_[k], g8_eff_[k], physics::effective_radius(ra, rb),
                                   physics::effective_mass(ma, mb), restitution_[k], friction_[k], adhesion_[k]);
    }
    for (int w = 0; w < kWallCount; ++w)
      wall_table_[a * kWallCount + w] = make_params(wall_e_eff_[a], wall_g8_eff_[a], ra, ma, species_restitution_[a],
                                                    wall_friction_[w], w == kBottom ? bottom_adhesion_ : 0.0);
  }
  adaptive_ = s.dt_mode != "fixed";
  k_collision_ = s.collision_fraction;
  c_stiffness_ = s.stiffness_fraction;
  drag_fraction_ = s.drag_fraction;
  max_growth_ = s.max_growth;

  rebuild();
  compute_forces(0.0);
  update_motion_bounds();
  if (piston) {
    update_cake();
    if (!(piston_.resistance > 0))
      throw InputError(fmt::format("[piston] filter_resistance = {:g}: with no cake yet (cake height {:g} m) the total "
                                   "resistance R_tot is 0 and the piston speed is unbounded; expected R_m > 0 (1/m), "
                                   "e.g. 4.4e11 for the paper case",
                                   filter_resistance_, piston_.cake_height));
  }
  if (adaptive_) {
    dt_ = 0;
    choose_dt();
  } else {
    dt_ = s.dt_value;
  }
}

physics::PairParams System::make_params(double e_eff, double g8_eff, double r_eff, double m_eff, double restitution,
                                        double friction, double adhesion) const {
  const double sqrt_r = std::sqrt(r_eff);
  const double k_shear = g8_eff * sqrt_r;
  return {physics::hertz_stiffness(e_eff, r_eff, paper_hertz_),
          k_shear,
          2 * tangential_damping_ * std::sqrt(m_eff * k_shear),
          restitution,
          friction,
          adhesion * physics::adhesion_radius(r_eff),
          chatter_guard_ * (1 - restitution) / m_eff};
}

physics::PairParams System::pair_params(std::size_t i, std::size_t j) const {
  const int a = p_.species[i], b = p_.species[j], k = a * ns_ + b;
  if (species_radius_[a] > 0 && species_radius_[b] > 0) return pair_table_[k];  // both species of one size
  return make_params(e_eff_[k], g8_eff_[k], physics::effective_radius(p_.radius[i], p_.radius[j]),
                     physics::effective_mass(p_.mass[i], p_.mass[j]), restitution_[k], friction_[k], adhesion_[k]);
}

physics::PairParams System::wall_params(std::size_t i, Wall w) const {
  const int a = p_.species[i];
  if (species_radius_[a] > 0) return wall_table_[a * kWallCount + w];
  const double adhesion = w == kBottom ? bottom_adhesion_ : 0.0;  // adhesion only at the floor (§5)
  return make_params(wall_e_eff_[a], wall_g8_eff_[a], p_.radius[i], p_.mass[i], species_restitution_[a],
                     wall_friction_[w], adhesion);
}

void System::rebuild() {
  const auto t0 = std::chrono::steady_clock::now();
  x_built_ = p_.x;
  y_built_ = p_.y;
  z_built_ = p_.z;
  if (domain_) domain_->rebuild(*this);  // migration and ghosts first: the list is over the new local particles
  else builder_.build(p_, box_, skin_, max_radius_, pairs_);
  times_.neighbors += seconds_since(t0);
}

void System::compute_forces(double dt) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = p_.size();
  const bool has_external = !external_fx.empty();
  const bool piston = wall_active_[kPiston];
  physics::LawSettings piston_law = law_;
  piston_law.switch_velocity = std::max(law_.switch_velocity, piston_band_);
  const double drag_mu = exact_drag_ ? 0.0 : viscosity_;
  // Each pair once, from its lower index; its mirror entry gets the same history (xi odd, state equal).
  pair_fx_.resize(pairs_.entries());
  pair_fy_.resize(pairs_.entries());
  pair_fz_.resize(pairs_.entries());
  pair_k_.resize(pairs_.entries());
  parallel::for_each(n, [&](std::size_t i) {
    const double xi = p_.x[i], yi = p_.y[i], zi = p_.z[i], ri = p_.radius[i];
    const double vxi = p_.vx[i], vyi = p_.vy[i], vzi = p_.vz[i];
    for (std::uint32_t k = pairs_.upper[i]; k < pairs_.offsets[i + 1]; ++k) {
      const std::uint32_t j = pairs_.neighbors[k];
      const std::uint32_t m = pairs_.mirror[k];
      const double dx = neighbor::wrap_delta(xi - p_.x[j], box_), dy = neighbor::wrap_delta(yi - p_.y[j], box_),
                   dz = zi - p_.z[j];
      const double d2 = dx * dx + dy * dy + dz * dz, touch = ri + p_.radius[j];
      if (d2 >= touch * touch) {  // apart: the contact's history is reset (written only if set: most entries are)
        pair_fx_[k] = pair_fy_[k] = pair_fz_[k] = pair_k_[k] = 0.0;
        if (pairs_.unloading[k] || pairs_.xi_x[k] != 0 || pairs_.xi_y[k] != 0 || pairs_.xi_z[k] != 0) {
          pairs_.xi_x[k] = pairs_.xi_y[k] = pairs_.xi_z[k] = 0.0;
          pairs_.xi_x[m] = pairs_.xi_y[m] = pairs_.xi_z[m] = 0.0;
          pairs_.unloading[k] = pairs_.unloading[m] = 0;
        }
        continue;
      }
      const double dist = std::sqrt(d2), inv = 1.0 / dist;
      const auto c = physics::contact_force(
          dx * inv, dy * inv, dz * inv, touch - dist, vxi - p_.vx[j], vyi - p_.vy[j], vzi - p_.vz[j], dt,
          pair_params(i, j), law_, {pairs_.xi_x[k], pairs_.xi_y[k], pairs_.xi_z[k], pairs_.unloading[k]});
      pair_fx_[k] = c.fx;
      pair_fy_[k] = c.fy;
      pair_fz_[k] = c.fz;
      pair_k_[k] = c.stiffness;
      pairs_.xi_x[m] = -pairs_.xi_x[k];
      pairs_.xi_y[m] = -pairs_.xi_y[k];
      pairs_.xi_z[m] = -pairs_.xi_z[k];
      pairs_.unloading[m] = pairs_.unloading[k];
    }
  });

  // Largest sum(k_n + k_t) / m_i over particles, for the stiffness criterion. Arrays are read through local
  // pointers: through the members the compiler must reload them after every store (possible aliasing).
  const double* __restrict radius = p_.radius.data();
  const double* __restrict mass = p_.mass.data();
  const double* __restrict inv_mass = p_.inv_mass.data();
  const double* __restrict vx = p_.vx.data();
  const double* __restrict vy = p_.vy.data();
  const double* __restrict vz = p_.vz.data();
  const std::int32_t* __restrict species = p_.species.data();
  const double* __restrict weight_factor = weight_factor_.data();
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
  std::array<int, kWallCount> planes{};
  int plane_count = 0;
  for (int w = 0; w < kWallCount; ++w)
    if (wall_active_[w]) planes[plane_count++] = w;
  const double gx = gx_, gy = gy_, gz = gz_, fluid_vz = fluid_vz_;
  const std::uint8_t* __restrict ghost = ghost_.empty() ? nullptr : ghost_.data();
  const auto [stiffness_max] = parallel::max_reduce<1>(n, {0.0}, [&](std::size_t i, std::array<double, 1>& acc) {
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
      fx += external_fx[i];
      fy += external_fy[i];
      fz += external_fz[i];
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
    for (int q = 0; q < plane_count; ++q) {
      const int w = planes[q];
      double dist, nx, ny, nz;
      plane_geometry(i, static_cast<Wall>(w), dist, nx, ny, nz);
      WallHistory& h = walls_[w];
      if (dist >= ri) {  // apart: reset the history (written only if set)
        if (h.unloading[i]) h.unloading[i] = 0;
        if (!h.xi_x.empty() && (h.xi_x[i] != 0 || h.xi_y[i] != 0 || h.xi_z[i] != 0)) h.xi_x[i] = h.xi_y[i] = h.xi_z[i] = 0.0;
        continue;
      }
      double none_x = 0, none_y = 0, none_z = 0;
      const bool spring = !h.xi_x.empty();
      const bool at_piston = w == kPiston;  // the piston face moves; its dead band covers its reply to a switch
      const auto c = physics::contact_force(nx, ny, nz, ri - dist, vxi, vyi, vzi - (at_piston ? piston_.velocity : 0.0),
                                            dt, wall_params(i, static_cast<Wall>(w)), at_piston ? piston_law : law_,
                                            {spring ? h.xi_x[i] : none_x, spring ? h.xi_y[i] : none_y,
                                             spring ? h.xi_z[i] : none_z, h.unloading[i]});
      fx += c.fx;
      fy += c.fy;
      fz += c.fz;
      stiffness += c.stiffness;
      if (w == kPiston) {
        piston_force_[i] = -c.fz;  // f_el - F_ad: the plane's normal is -z and friction is horizontal
        piston_stiffness_[i] = 1.5 * c.elastic / (ri - dist);  // dF/d delta of Hertz on the current branch
      }
    }

    out_fx[i] = fx;
    out_fy[i] = fy;
    out_fz[i] = fz;
    acc[0] = std::max(acc[0], stiffness * inv_mass[i]);
  });
  stiffness_max_ = stiffness_max;  // over all processes: reduced with the motion bounds (one reduction per step)
  if (!domain_) step_ratio_min_ = stiffness_max > 0 ? 1.0 / stiffness_max : kInf;
  if (piston && domain_) {  // the same sums over all processes, in global-id order
    std::vector<Domain::Contribution> parts;
    for (std::size_t i = 0; i < n; ++i)
      if (piston_force_[i] != 0 || piston_stiffness_[i] != 0)
        parts.push_back({p_.id[i], {piston_force_[i], piston_stiffness_[i], piston_stiffness_[i] > 0 ? 1.0 : 0.0}});
    const auto sums = domain_->sum_by_id(parts);
    piston_.particle_force = sums[0];
    piston_.stiffness = sums[1];
    piston_.contacts = static_cast<std::int64_t>(sums[2]);
  } else if (piston) {  // sums in index order: the same for every thread count
    piston_.particle_force = piston_.stiffness = 0;
    piston_.contacts = 0;
    for (std::size_t i = 0; i < n; ++i) {
      piston_.particle_force += piston_force_[i];
      piston_.stiffness += piston_stiffness_[i];
      piston_.contacts += piston_stiffness_[i] > 0;
    }
  }
  times_.forces += seconds_since(t0);
}

double System::cake_permeability(double porosity) const {
  return physics::kozeny_carman(sauter_radius_, std::clamp(porosity, 1e-6, 1.0 - 1e-12));
}

void System::update_cake() {
  // h_L is the sediment height of §10 (C(z) >= 0.3 on slabs of one largest diameter) below the piston. A distributed
  // run computes it from all particles, gathered in id order (the serial order of the sums).
  Particles gathered;
  if (domain_) gathered = domain_->all_particles(*this);
  const Particles& p = domain_ ? gathered : p_;
  const double bin = 2 * max_radius_;
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.z[i] + p.radius[i]);
  top = std::min(top, piston_.position);
  double h = 0;
  if (bin > 0 && top > 0) {
    const auto bins = static_cast<std::size_t>(std::ceil(top / bin)) + 1;  // a slab above the top: C < C* there
    h = analysis::sediment_height(analysis::concentration_profile(p, box_.width, bin, std::max<std::size_t>(1, bins), ns_),
                                  0.3);
  }
  piston_.cake_height = h;
  piston_.resistance = filter_resistance_;
  piston_.cake_porosity = 0;
  if (h > 0 && h >= bin) {  // the cake term is omitted while h_L < 2 r_max
    const double solids = analysis::solid_volume(p, {0, box_.width, 0, box_.width, 0, h}, true);
    piston_.cake_porosity = 1 - solids / (piston_area() * h);
    piston_.resistance += h / cake_permeability(piston_.cake_porosity);
  }
  piston_.cake_step = steps_;
}

void System::update_fluid() {
  if (domain_concentration_ && wall_active_[kPiston] && piston_.position > 0) {
    concentration_ = solid_volume_ / (piston_area() * piston_.position);
    viscosity_ = krieger_ ? physics::krieger_dougherty(base_viscosity_, concentration_, concentration_cap_) : base_viscosity_;
    tau_min_ = viscosity_ > 0 ? tau_factor_min_ / viscosity_ : kInf;
  }
  if (wall_active_[kPiston]) fluid_vz_ = piston_.velocity;  // the liquid leaves through the filter at v_p
}

void System::piston_load(double& force, double& stiffness) const {
  force = stiffness = 0;
  std::vector<Domain::Contribution> parts;
  for (std::size_t i = 0; i < p_.size(); ++i) {  // in index order: deterministic
    if (!ghost_.empty() && ghost_[i]) continue;
    const double delta = p_.radius[i] - (piston_.position - p_.z[i]);
    if (delta <= 0) continue;
    const physics::PairParams pp = wall_params(i, kPiston);
    const double beta = walls_[kPiston].unloading[i] ? pp.restitution : 1.0;
    const double f_el = beta * pp.k_hertz * delta * std::sqrt(delta);
    if (domain_) {
      parts.push_back({p_.id[i], {f_el - pp.adhesion_force, 1.5 * f_el / delta, 0.0}});
      continue;
    }
    force += f_el - pp.adhesion_force;
    stiffness += 1.5 * f_el / delta;
  }
  if (domain_) {  // the same sums over all processes, in global-id order
    const auto sums = domain_->sum_by_id(parts);
    force = sums[0];
    stiffness = sums[1];
  }
}

void System::move_piston(double dt) {
  if (!(piston_.resistance > 0))
    throw RuntimeError(fmt::format("piston at t = {:g} s: total resistance R_tot = {:g} (no cake and R_m = 0); the "
                                   "piston speed is unbounded",
                                   time_, piston_.resistance));
  const double area = piston_area();
  const double damping = mu0_ * piston_.resistance * area;  // liquid drag on the piston [N s/m]
  if (piston_mode_ == "massive") {
    // M dv/dt = -S (P_press - P0) + F_part - mu0 R_tot S v, damping implicit.
    const double drive = -area * (press_ - outlet_) + piston_.particle_force;
    piston_.velocity = (piston_.velocity + dt * drive / piston_mass_) / (1 + dt * damping / piston_mass_);
    piston_.position += dt * piston_.velocity;
  } else {
    // Massless quasi-static Darcy law, semi-implicit in the contact force: unconditionally stable (§8). The contact
    // force and stiffness are those at the particles' new positions (after the drift): with the forces of the
    // step's start the piston would answer one step late, and that lag sustains a period-2 oscillation of the
    // piston against the top particles.
    piston_load(piston_.particle_force, piston_.stiffness);
    const double dp = press_ - outlet_ - piston_.particle_force / area;
    const double dz = -dt * area * dp / (damping + dt * piston_.stiffness);
    piston_.position += dz;
    piston_.velocity = dz / dt;
  }
  // The piston contacts switch L/U together (they share the piston's motion): that changes F_part by up to
  // (1 - B) F_part, to which the piston replies with the speed (1 - B) F_part / (k_p dt + mu0 R_tot S). The reply
  // reverses the overlap rate of every piston contact and switches them back: a period-2 chatter like E12's. Their
  // dead band is therefore at least twice that speed.
  piston_band_ = switch_band_on_ ? 2 * (1 - min_restitution_) * std::abs(piston_.particle_force) /
                                       (dt * piston_.stiffness + damping)
                                 : 0.0;
  update_fluid();
}

void System::step() {
  const std::size_t n = p_.size();
  const double dt = dt_, half = 0.5 * dt;
  auto t0 = std::chrono::steady_clock::now();

  // Exact split drag (optional): v <- v_l + (v - v_l) exp(-h/tau) around each half-kick.
  auto decay = [&](std::size_t i, double h) {
    const double f = std::exp(-h * physics::stokes_coefficient(viscosity_, p_.radius[i]) * p_.inv_mass[i]);
    p_.vx[i] *= f;
    p_.vy[i] *= f;
    p_.vz[i] = fluid_vz_ + (p_.vz[i] - fluid_vz_) * f;
  };

  // Half-kick and drift; track the largest displacement since the last list build.
  const double trigger = 0.25 * skin_ * skin_;  // (skin/2)^2
  const std::uint8_t* ghost = ghost_.empty() ? nullptr : ghost_.data();  // ghosts move with their owners
  auto [max_shift2] = parallel::max_reduce<1>(frozen_ ? 0 : n, {0.0}, [&](std::size_t i, std::array<double, 1>& acc) {
    if (ghost && ghost[i]) return;
    if (exact_drag_) decay(i, half);
    const double a = half * p_.inv_mass[i];
    p_.vx[i] += a * p_.fx[i];
    p_.vy[i] += a * p_.fy[i];
    p_.vz[i] += a * p_.fz[i];
    p_.x[i] += dt * p_.vx[i];
    p_.y[i] += dt * p_.vy[i];
    p_.z[i] += dt * p_.vz[i];
    if (box_.periodic) {
      if (p_.x[i] < 0) p_.x[i] += box_.width; else if (p_.x[i] >= box_.width) p_.x[i] -= box_.width;
      if (p_.y[i] < 0) p_.y[i] += box_.width; else if (p_.y[i] >= box_.width) p_.y[i] -= box_.width;
    }
    const double ux = neighbor::wrap_delta(p_.x[i] - x_built_[i], box_),
                 uy = neighbor::wrap_delta(p_.y[i] - y_built_[i], box_), uz = p_.z[i] - z_built_[i];
    acc[0] = std::max(acc[0], ux * ux + uy * uy + uz * uz);
  });
  if (wall_active_[kPiston]) {  // the piston moves with the forces at the start of the step, like the particles
    if (steps_ - piston_.cake_step >= cake_interval_) update_cake();
    move_piston(dt);
  }
  times_.integration += seconds_since(t0);

  if (domain_) domain_->max(&max_shift2, 1);  // every process rebuilds at the same steps (those of a serial run)
  if (max_shift2 > trigger) rebuild();
  else if (domain_) domain_->update_ghosts(*this);
  compute_forces(dt);

  t0 = std::chrono::steady_clock::now();
  const std::size_t local = p_.size();  // a distributed rebuild changes the local particles
  ghost = ghost_.empty() ? nullptr : ghost_.data();
  parallel::for_each(frozen_ ? 0 : local, [&](std::size_t i) {
    if (ghost && ghost[i]) return;
    const double a = half * p_.inv_mass[i];
    p_.vx[i] += a * p_.fx[i];
    p_.vy[i] += a * p_.fy[i];
    p_.vz[i] += a * p_.fz[i];
    if (exact_drag_) decay(i, half);
  });
  update_motion_bounds();
  time_ += dt;
  ++steps_;
  if (adaptive_) choose_dt();
  times_.integration += seconds_since(t0);
}

void System::update_motion_bounds() {
  const std::uint8_t* ghost = ghost_.empty() ? nullptr : ghost_.data();
  auto bounds = parallel::max_reduce<2>(p_.size(), {0.0, 0.0}, [&](std::size_t i, std::array<double, 2>& acc) {
    if (ghost && ghost[i]) return;
    const double wz = p_.vz[i] - fluid_vz_;
    acc[0] = std::max(acc[0], p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + wz * wz);
    const double f2 = p_.fx[i] * p_.fx[i] + p_.fy[i] * p_.fy[i] + p_.fz[i] * p_.fz[i];
    acc[1] = std::max(acc[1], f2 * p_.inv_mass[i] * p_.inv_mass[i]);
  });
  if (domain_) {
    double values[3] = {bounds[0], bounds[1], stiffness_max_};
    domain_->step_maxima(values, 3);
    bounds = {values[0], values[1]};
    step_ratio_min_ = values[2] > 0 ? 1.0 / values[2] : kInf;
  }
  step_vmax_ = std::sqrt(bounds[0]);
  step_amax_ = std::sqrt(bounds[1]);
}

System::DtCriteria System::dt_criteria() const {
  DtCriteria c{kInf, kInf, kInf, kInf};
  // Stiffness: c_s sqrt(m_i / sum_c (k_n + k_t)), the smallest over particles (the bound of §9 per particle).
  if (std::isfinite(step_ratio_min_)) c.stiffness = c_stiffness_ * std::sqrt(step_ratio_min_);
  if (piston_mode_ == "massive" && piston_.stiffness > 0)  // the massive piston on its contacts is explicit
    c.stiffness = std::min(c.stiffness, c_stiffness_ * std::sqrt(piston_mass_ / piston_.stiffness));
  if (std::isfinite(tau_min_)) c.drag = drag_fraction_ * tau_min_;
  // Guard (not a physics criterion): no particle moves more than a tenth of the skin in one step.
  const double reach = 0.1 * skin_;
  if (step_vmax_ > 0 || step_amax_ > 0) {
    const double by_speed = step_vmax_ > 0 ? reach / step_vmax_ : kInf;
    const double by_accel = step_amax_ > 0 ? std::sqrt(2 * reach / step_amax_) : kInf;
    c.motion = std::min(by_speed, by_accel);
  }
  // Collision: k_c t_c, t_c = 2.9432 delta_max / v_c, with the conservative v_c = 2 max|v - v_l| raised by
  // what the largest acceleration adds within the step (a particle at rest next to a contact still hits it).
  // v_c grows with dt, so dt is found by a short fixed-point iteration from above.
  if (k_hertz_max_ > 0 && (step_vmax_ > 0 || step_amax_ > 0)) {
    double dt = std::min({c.stiffness, c.drag, c.motion});
    if (!std::isfinite(dt)) dt = 1.0;
    for (int iteration = 0; iteration < 4; ++iteration) {
      const double v_c = 2 * (step_vmax_ + step_amax_ * dt);
      const double delta_max = physics::hertz_max_overlap(m_eff_min_, k_hertz_max_, v_c);
      c.collision = k_collision_ * physics::kContactTimeFactor * delta_max / v_c;
      dt = std::min(dt, c.collision);
    }
  }
  return c;
}

void System::choose_dt() {
  const auto c = dt_criteria();
  double dt = std::min({c.collision, c.stiffness, c.drag, c.motion});
  if (!std::isfinite(dt)) dt = 1e-6;  // nothing moves and nothing acts: any step is exact
  if (dt_ > 0) dt = std::min(dt, (1 + max_growth_) * dt_);
  dt_ = dt;
}

void System::set_fixed_dt(double dt) {
  adaptive_ = false;
  dt_ = dt;
}

void System::refresh() {
  rebuild();
  compute_forces(0.0);
  update_motion_bounds();
}

SystemState System::state() const {
  SystemState s;
  s.particles = p_;
  s.pairs = pairs_;
  s.walls = walls_;
  s.x_built = x_built_;
  s.y_built = y_built_;
  s.z_built = z_built_;
  s.dt = dt_;
  s.time = time_;
  s.steps = steps_;
  s.neighbor_builds = builder_.builds();
  s.step_vmax = step_vmax_;
  s.step_amax = step_amax_;
  s.step_ratio_min = step_ratio_min_;
  s.piston = piston_;
  return s;
}

void System::restore(const SystemState& s) {
  const std::size_t n = p_.size();
  const bool pairs_ok = s.pairs.offsets.size() == n + 1 && s.pairs.neighbors.size() == s.pairs.offsets.back() &&
                        s.pairs.xi_x.size() == s.pairs.entries() && s.pairs.xi_y.size() == s.pairs.entries() &&
                        s.pairs.xi_z.size() == s.pairs.entries() && s.pairs.unloading.size() == s.pairs.entries();
  bool walls_ok = true;
  for (int w = 0; w < kWallCount; ++w) {
    walls_ok = walls_ok && s.walls[w].unloading.size() == walls_[w].unloading.size() &&
               s.walls[w].xi_x.size() == walls_[w].xi_x.size();
  }
  if (s.particles.size() != n || !pairs_ok || !walls_ok || s.x_built.size() != n)
    throw RuntimeError(fmt::format("checkpoint state does not match the scenario ({} particles saved, {} built)",
                                   s.particles.size(), n));
  using Field = std::vector<double> Particles::*;
  for (Field v : {&Particles::x, &Particles::y, &Particles::z, &Particles::vx, &Particles::vy, &Particles::vz,
                  &Particles::fx, &Particles::fy, &Particles::fz})
    p_.*v = s.particles.*v;
  pairs_ = s.pairs;
  neighbor::link_mirrors(pairs_);
  walls_ = s.walls;
  x_built_ = s.x_built;
  y_built_ = s.y_built;
  z_built_ = s.z_built;
  dt_ = s.dt;
  time_ = s.time;
  steps_ = s.steps;
  builder_.set_builds(s.neighbor_builds);
  step_vmax_ = s.step_vmax;
  step_amax_ = s.step_amax;
  step_ratio_min_ = s.step_ratio_min;
  if (wall_active_[kPiston]) {
    piston_ = s.piston;
    update_fluid();
  }
}

ContactSummary System::contact_summary() const {
  const std::size_t n = p_.size();
  ContactSummary out;
  out.contacts.assign(n, 0);
  out.elastic_sum.assign(n, 0.0);
  for_each_contact([&](const ContactRecord& c) {
    ++out.contacts[c.i];
    out.elastic_sum[c.i] += c.elastic;
    double r_min = p_.radius[c.i];
    if (c.j >= 0) {
      const auto j = static_cast<std::size_t>(c.j);
      ++out.contacts[j];
      out.elastic_sum[j] += c.elastic;
      ++out.pair_contacts;
      out.pairs.emplace_back(c.i, static_cast<std::uint32_t>(j));
      r_min = std::min(r_min, p_.radius[j]);
    } else {
      ++out.wall_contacts;
      if (c.wall == kBottom) out.floor_force += c.normal;
    }
    out.max_overlap_ratio = std::max(out.max_overlap_ratio, c.overlap / r_min);
  });
  return out;
}

void System::for_each_contact(const std::function<void(const ContactRecord&)>& visit) const {
  // The law on copies of the history with dt = 0 (no slip increment) and an infinite dead band (no switch).
  physics::LawSettings frozen = law_;
  frozen.switch_velocity = kInf;
  const std::size_t n = p_.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t k = pairs_.offsets[i]; k < pairs_.offsets[i + 1]; ++k) {
      const std::uint32_t j = pairs_.neighbors[k];
      if (j < i) continue;
      const double dx = neighbor::wrap_delta(p_.x[i] - p_.x[j], box_), dy = neighbor::wrap_delta(p_.y[i] - p_.y[j], box_),
                   dz = p_.z[i] - p_.z[j];
      const double touch = p_.radius[i] + p_.radius[j], dist = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (dist >= touch) continue;
      const auto pp = pair_params(i, j);
      double xi_x = pairs_.xi_x[k], xi_y = pairs_.xi_y[k], xi_z = pairs_.xi_z[k];
      std::uint8_t unloading = pairs_.unloading[k];
      const double inv = 1.0 / dist;
      const auto c = physics::contact_force(dx * inv, dy * inv, dz * inv, touch - dist, p_.vx[i] - p_.vx[j],
                                            p_.vy[i] - p_.vy[j], p_.vz[i] - p_.vz[j], 0.0, pp, frozen,
                                            {xi_x, xi_y, xi_z, unloading});
      visit({.i = static_cast<std::uint32_t>(i), .j = static_cast<std::int32_t>(j), .wall = -1, .nx = dx * inv,
             .ny = dy * inv, .nz = dz * inv, .overlap = touch - dist, .lx = dx, .ly = dy, .lz = dz,
             .elastic = c.elastic, .normal = c.elastic - pp.adhesion_force, .fx = c.fx, .fy = c.fy, .fz = c.fz});
    }
    for (int w = 0; w < kWallCount; ++w) {
      if (!wall_active_[w]) continue;
      double dist, nx, ny, nz;
      plane_geometry(i, static_cast<Wall>(w), dist, nx, ny, nz);
      if (dist >= p_.radius[i]) continue;
      const WallHistory& h = walls_[w];
      const bool spring = !h.xi_x.empty();
      double xi_x = spring ? h.xi_x[i] : 0.0, xi_y = spring ? h.xi_y[i] : 0.0, xi_z = spring ? h.xi_z[i] : 0.0;
      std::uint8_t unloading = h.unloading[i];
      const auto pp = wall_params(i, static_cast<Wall>(w));
      const double wall_vz = w == kPiston ? piston_.velocity : 0.0;
      const auto c = physics::contact_force(nx, ny, nz, p_.radius[i] - dist, p_.vx[i], p_.vy[i], p_.vz[i] - wall_vz,
                                            0.0, pp, frozen, {xi_x, xi_y, xi_z, unloading});
      visit({.i = static_cast<std::uint32_t>(i), .j = -1, .wall = w, .nx = nx, .ny = ny, .nz = nz,
             .overlap = p_.radius[i] - dist, .lx = dist * nx, .ly = dist * ny, .lz = dist * nz,
             .elastic = c.elastic, .normal = c.elastic - pp.adhesion_force, .fx = c.fx, .fy = c.fy, .fz = c.fz});
    }
  }
}

EnergyBudget System::energy() const {
  EnergyBudget e;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    e.kinetic += 0.5 * p_.mass[i] * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    const double weight = p_.mass[i] * weight_factor_[p_.species[i]];
    e.gravitational -= weight * (gx_ * p_.x[i] + gy_ * p_.y[i] + gz_ * p_.z[i]);
  }
  // Hertz energy on the current branch: (2/5) beta k_H delta^2.5 = (2/5) delta f_el.
  for_each_contact([&](const ContactRecord& c) { e.elastic += 0.4 * c.overlap * c.elastic; });
  return e;
}

double System::kinetic_energy() const { return energy().kinetic; }

double System::max_speed() const {
  double v2 = 0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    v2 = std::max(v2, p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
  return std::sqrt(v2);
}

}  // namespace sedem
