// The species tables of MaterialTables: effective moduli of every species pair and plane, mixed B, k_fr and K_ad,
// and the parameters of species of one size, tabulated once.
#include "physics/contact/material_tables.hpp"

#include <algorithm>
#include <limits>

#include "core/units.hpp"

namespace sedem::physics {
namespace {

// Unlike-species mixing of B, k_fr and K_ad: geometric mean (equal species keep their own value).
double mix(double a, double b) { return a == b ? a : std::sqrt(a * b); }

}  // namespace

MaterialTables::MaterialTables(const MaterialConfig& c, const Particles& p) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  ns_ = std::max<int>(1, static_cast<int>(c.species.size()));
  const auto material = [&](int a) -> const SpeciesMaterial& { return c.species[static_cast<std::size_t>(a)]; };
  e_eff_.resize(ns_ * ns_);
  g8_eff_ = restitution_ = friction_ = adhesion_ = rolling_ = twisting_ = e_eff_;
  wall_e_eff_.resize(ns_);
  wall_g8_eff_ = species_restitution_ = weight_factor_ = density_ = species_rolling_ = species_twisting_ = wall_e_eff_;
  for (int a = 0; a < ns_; ++a) {
    const SpeciesMaterial& ma = material(a);
    for (int b = 0; b < ns_; ++b) {
      const SpeciesMaterial& mb = material(b);
      const int k = a * ns_ + b;
      e_eff_[k] = effective_youngs(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio);
      g8_eff_[k] = 8 * effective_shear(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio);
      restitution_[k] = mix(ma.restitution, mb.restitution);
      friction_[k] = mix(ma.friction, mb.friction);
      adhesion_[k] = mix(ma.adhesion, mb.adhesion);
      rolling_[k] = mix(ma.rolling_friction, mb.rolling_friction);
      twisting_[k] = mix(ma.twisting_friction, mb.twisting_friction);
    }
    species_rolling_[a] = ma.rolling_friction;
    species_twisting_[a] = ma.twisting_friction;
    const double e = ma.youngs_modulus, nu = ma.poisson_ratio;
    if (c.rigid_walls) {
      wall_e_eff_[a] = e / (1 - nu * nu);
      wall_g8_eff_[a] = 8 * shear_modulus(e, nu) / (2 - nu);
    } else {
      wall_e_eff_[a] = effective_youngs(e, nu, e, nu);
      wall_g8_eff_[a] = 8 * effective_shear(e, nu, e, nu);
    }
    species_restitution_[a] = ma.restitution;
    density_[a] = ma.density;
    weight_factor_[a] = c.buoyancy ? (ma.density - c.fluid_density) / ma.density : 1.0;
  }
  paper_hertz_ = c.paper_hertz;
  bottom_adhesion_ = c.bottom_adhesion;
  tangential_damping_ = c.tangential_damping;
  chatter_guard_ = c.chatter_guard;
  wall_friction_ = c.wall_friction;
  min_restitution_ = 1;
  for (int a = 0; a < ns_; ++a) min_restitution_ = std::min(min_restitution_, species_restitution_[a]);

  std::vector<double> species_rmax(ns_, 0.0), species_rmin(ns_, kInf);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int a = p.species[i];
    species_rmax[a] = std::max(species_rmax[a], p.radius[i]);
    species_rmin[a] = std::min(species_rmin[a], p.radius[i]);
  }
  // The stiffest k_H over pair types and planes, for the collision criterion of the time step (§9).
  k_hertz_max_ = 0;
  for (int a = 0; a < ns_; ++a) {
    if (species_rmax[a] <= 0) continue;
    k_hertz_max_ = std::max(k_hertz_max_, hertz_stiffness(wall_e_eff_[a], species_rmax[a], paper_hertz_));
    for (int b = 0; b < ns_; ++b) {
      if (species_rmax[b] <= 0) continue;
      const double r_eff = effective_radius(species_rmax[a], species_rmax[b]);
      k_hertz_max_ = std::max(k_hertz_max_, hertz_stiffness(e_eff_[a * ns_ + b], r_eff, paper_hertz_));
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
      pair_table_[k] = make_params(e_eff_[k], g8_eff_[k], effective_radius(ra, rb), effective_mass(ma, mb),
                                   restitution_[k], friction_[k], adhesion_[k],
                                   {rolling_[k], twisting_[k], rolling_inertia(ma, ra, mb, rb)});
    }
    for (int w = 0; w < kWallCount; ++w)
      wall_table_[a * kWallCount + w] =
          make_params(wall_e_eff_[a], wall_g8_eff_[a], ra, ma, species_restitution_[a], wall_friction_[w],
                      w == kBottom ? bottom_adhesion_ : 0.0, wall_rolling(a, w, ma, ra));
  }
}

}  // namespace sedem::physics
