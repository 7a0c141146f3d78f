// Species x species contact parameters (PHYSICS.md §3): mixing of unlike materials, the pair and plane parameter
// tables of single-size species, and the per-contact parameters of size distributions.
#pragma once
#include <array>
#include <cmath>
#include <vector>

#include "core/box.hpp"
#include "core/particles.hpp"
#include "physics/contact/contact_law.hpp"
#include "physics/contact/effective.hpp"

namespace sedem::physics {

// One species' material, in SI units.
struct SpeciesMaterial {
  double density = 0;         // rho_p [kg/m^3]
  double youngs_modulus = 0;  // E [Pa]
  double poisson_ratio = 0;   // nu [1]
  double restitution = 1;     // B [1]
  double friction = 0;        // k_fr [1]
  double adhesion = 0;        // K_ad [N/m]
  double rolling_friction = 0;   // mu_r [1] (rotating runs)
  double twisting_friction = 0;  // mu_tw [1] (rotating runs)
};

struct MaterialConfig {
  std::vector<SpeciesMaterial> species;  // by species index; at least one
  bool rigid_walls = false;              // walls of infinite stiffness (E* = E/(1 - nu^2)) instead of the material's
  bool paper_hertz = false;              // the paper's k_H with R = 2R* (E1)
  bool buoyancy = true;                  // weight reduced by the fluid's density
  double fluid_density = 0;              // rho_f [kg/m^3]
  double bottom_adhesion = 0;            // K_ad of the floor [N/m]
  double tangential_damping = 0;         // zeta_t [1]
  double chatter_guard = 0;              // dead band >= guard x (1 - B) f_el dt / m* (0 with the literal switch)
  std::array<double, kWallCount> wall_friction{};  // k_fr of each plane
};

class MaterialTables {
 public:
  MaterialTables() = default;
  // Tables for the species and radii present in `p`.
  MaterialTables(const MaterialConfig& config, const Particles& p);

  // Parameters of the contact of particles i and j, and of particle i with plane w.
  PairParams pair(const Particles& p, std::size_t i, std::size_t j) const {
    const int a = p.species[i], b = p.species[j], k = a * ns_ + b;
    if (species_radius_[a] > 0 && species_radius_[b] > 0) return pair_table_[k];  // both species of one size
    return make_params(e_eff_[k], g8_eff_[k], effective_radius(p.radius[i], p.radius[j]),
                       effective_mass(p.mass[i], p.mass[j]), restitution_[k], friction_[k], adhesion_[k],
                       {rolling_[k], twisting_[k], rolling_inertia(p.mass[i], p.radius[i], p.mass[j], p.radius[j])});
  }
  PairParams wall(const Particles& p, std::size_t i, Wall w) const {
    const int a = p.species[i];
    if (species_radius_[a] > 0) return wall_table_[a * kWallCount + w];
    const double adhesion = w == kBottom ? bottom_adhesion_ : 0.0;  // adhesion only at the floor (§5)
    return make_params(wall_e_eff_[a], wall_g8_eff_[a], p.radius[i], p.mass[i], species_restitution_[a],
                       wall_friction_[w], adhesion, wall_rolling(a, w, p.mass[i], p.radius[i]));
  }

  // The parameters of every pair when there is one species of one size; null otherwise.
  const PairParams* uniform_pair() const {
    return ns_ == 1 && !species_radius_.empty() && species_radius_[0] > 0 ? &pair_table_[0] : nullptr;
  }

  int species_count() const { return ns_; }
  double density(int species) const { return density_[species]; }
  // F_g = mass * weight_factor * g_vec: (rho_p - rho_f) / rho_p with buoyancy, 1 without.
  const std::vector<double>& weight_factors() const { return weight_factor_; }
  double min_restitution() const { return min_restitution_; }  // smallest B of the species
  double k_hertz_max() const { return k_hertz_max_; }          // stiffest k_H over pair types and planes

 private:
  struct Rolling {
    double friction = 0, twisting = 0, inertia = 0;  // mu_r, mu_tw [1], I_r [kg m^2]
  };
  // A plane resists rolling and twisting only where it has friction (it keeps springs only there).
  Rolling wall_rolling(int a, int w, double m, double r) const {
    if (!(wall_friction_[w] > 0)) return {};
    return {species_rolling_[a], species_twisting_[a], rolling_inertia(m, r)};
  }
  PairParams make_params(double e_eff, double g8_eff, double r_eff, double m_eff, double restitution, double friction,
                         double adhesion, const Rolling& rolling) const {
    const double sqrt_r = std::sqrt(r_eff);
    const double k_shear = g8_eff * sqrt_r;
    return {hertz_stiffness(e_eff, r_eff, paper_hertz_),
            k_shear,
            2 * tangential_damping_ * std::sqrt(m_eff * k_shear),
            restitution,
            friction,
            adhesion * adhesion_radius(r_eff),
            chatter_guard_ * (1 - restitution) / m_eff,
            rolling.friction,
            rolling.twisting,
            r_eff,
            rolling.inertia};
  }

  int ns_ = 1;
  std::vector<double> e_eff_, g8_eff_, restitution_, friction_, adhesion_, rolling_, twisting_;    // ns x ns
  std::vector<double> wall_e_eff_, wall_g8_eff_, species_restitution_, density_, weight_factor_;  // ns
  std::vector<double> species_rolling_, species_twisting_;                                       // ns
  std::array<double, kWallCount> wall_friction_{};
  double bottom_adhesion_ = 0, tangential_damping_ = 0, chatter_guard_ = 0, min_restitution_ = 1, k_hertz_max_ = 0;
  bool paper_hertz_ = false;
  std::vector<double> species_radius_;               // the radius of single-size species, 0 for distributions
  std::vector<PairParams> pair_table_, wall_table_;  // for single-size species
};

}  // namespace sedem::physics
