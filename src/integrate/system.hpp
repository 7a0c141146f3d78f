// The simulated system: particles, walls, pair list with contact history, and the translation-only
// velocity-Verlet step with the adaptive time step (PHYSICS.md §2, §9).
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/particles.hpp"
#include "integrate/domain.hpp"
#include "neighbor/pair_list.hpp"
#include "physics/contact/contact_law.hpp"
#include "scenario/scenario.hpp"

namespace sedem {

namespace parallel {
class MpiDomain;
}

// Planes of the box. The bottom is z = 0 with normal +z; side walls are absent with periodic laterals; the piston
// (PHYSICS.md §8) is the plane z = z_p(t) with normal -z, present only with [piston] mode != "none".
enum Wall : int { kBottom = 0, kXLow, kXHigh, kYLow, kYHigh, kPiston, kWallCount };

// The piston and the cake it squeezes (§8). Forces are those of the last force evaluation.
struct PistonState {
  double position = 0;        // z_p [m]
  double velocity = 0;        // v_p [m/s] of the last step (the liquid velocity v_l in the drag)
  double particle_force = 0;  // F_part = sum over piston contacts of (f_el - F_ad) [N], pushing the piston up
  double stiffness = 0;       // k_p = sum dF/d delta over piston contacts [N/m]
  std::int64_t contacts = 0;  // particles touching the piston
  double cake_height = 0;     // h_L: the sediment height (§10) [m]
  double cake_porosity = 0;   // phi_L = 1 - V_s,cake / (S h_L) [1]; 0 without a cake
  double resistance = 0;      // R_tot = h_L / k_D(phi_L) + R_m [1/m] (cake term omitted while h_L < 2 r_max)
  std::int64_t cake_step = -1;  // step of the last cake update
};

// Per particle and plane: hysteresis state and tangential spring (springs only on planes with friction).
struct WallHistory {
  std::vector<std::uint8_t> unloading;
  std::vector<double> xi_x, xi_y, xi_z;
};

// Wall time spent per phase of the step [s].
struct PhaseTimes {
  double neighbors = 0, forces = 0, integration = 0;
};

// Per-particle contact information computed on demand from the current state (for output and analysis).
struct ContactSummary {
  std::vector<std::int32_t> contacts;   // contacts of each particle, walls included
  std::vector<double> elastic_sum;      // sum of |f_el| over its contacts [N]
  std::int64_t pair_contacts = 0;       // particle-particle contacts, each counted once
  std::int64_t wall_contacts = 0;       // particle-plane contacts
  double floor_force = 0;               // total normal force on the bottom plane [N] (f_el - F_ad summed)
  double max_overlap_ratio = 0;         // max delta / r over all contacts
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;  // touching particle pairs (i < j), in index order
};

// One touching contact at the current state, seen from particle i (for analysis: stress, force networks).
struct ContactRecord {
  std::uint32_t i = 0;
  std::int32_t j = -1;   // the other particle, or -1 for a plane
  int wall = -1;         // the plane (Wall) for a particle-plane contact, -1 for a pair
  double nx = 0, ny = 0, nz = 0;  // unit normal from j (or the plane) to i
  double overlap = 0;             // delta [m]
  double lx = 0, ly = 0, lz = 0;  // branch vector to i's centre from j's centre (minimum image) or from the
                                  // contact point on the plane [m]
  double elastic = 0;             // f_el = beta k_H delta^1.5 on the stored branch [N]
  double normal = 0;              // f_el - F_ad, along n [N]
  double fx = 0, fy = 0, fz = 0;  // total contact force on i, normal plus tangential [N] (j gets the negative)
};

struct EnergyBudget {
  double kinetic = 0;        // sum m v^2 / 2 [J]
  double elastic = 0;        // Hertz energy on the current branches [J]
  double gravitational = 0;  // -F_g . x summed [J]
};

// Everything of a System that evolves during a run. A System built from the same scenario and particles and then
// given this state continues the run bit for bit (checkpoint and resume).
struct SystemState {
  Particles particles;  // positions, velocities, forces, radius, id, species (masses follow from the scenario)
  neighbor::PairList pairs;
  std::array<WallHistory, kWallCount> walls;
  std::vector<double> x_built, y_built, z_built;
  double dt = 0, time = 0;
  std::int64_t steps = 0, neighbor_builds = 0;
  double step_vmax = 0, step_amax = 0, step_ratio_min = 0;  // the dt controller's inputs from the last step
  PistonState piston;
};

class System {
 public:
  System(const Scenario& scenario, Particles particles);

  // One velocity-Verlet step with the current dt, then the next dt is chosen (adaptive mode).
  void step();

  double time() const { return time_; }
  std::int64_t steps() const { return steps_; }
  double dt() const { return dt_; }
  const Particles& particles() const { return p_; }
  const neighbor::Box& box() const { return box_; }
  const neighbor::PairList& pairs() const { return pairs_; }
  const WallHistory& wall_history(Wall w) const { return walls_[w]; }
  std::int64_t neighbor_builds() const { return builder_.builds(); }
  const PhaseTimes& phase_times() const { return times_; }

  // Model quantities: fixed at setup, except C and mu(C), which follow the piston.
  double concentration() const { return concentration_; }      // C used in mu(C)
  double viscosity() const { return viscosity_; }              // mu(C) [Pa s]
  bool has_piston() const { return wall_active_[kPiston]; }
  const PistonState& piston() const { return piston_; }
  double piston_area() const { return box_.width * box_.width; }  // S = W^2 [m^2]
  // Permeability k_D(phi) = r_s^2 phi^3 / (37.5 (1 - phi)^2) of a packing of porosity phi (Blake–Kozeny) [m^2].
  double cake_permeability(double porosity) const;
  double switch_velocity() const { return law_.switch_velocity; }  // v_h [m/s]
  double reference_settling_velocity() const { return v_settle_; }  // v_t of the largest particle [m/s]
  double skin() const { return skin_; }

  // Time-step criteria at the current state (§9) [s]; infinite where a criterion does not apply.
  struct DtCriteria { double collision, stiffness, drag, motion; };
  DtCriteria dt_criteria() const;

  SystemState state() const;
  // Restores a state saved from a System of the same scenario and particle count; throws RuntimeError otherwise.
  void restore(const SystemState& state);

  ContactSummary contact_summary() const;
  // Calls visit once per touching pair (with i < j) and once per particle-plane contact, in a fixed order.
  // Const and side-effect free: the hysteresis state is the stored one (no switch) and the tangential force
  // is -k_t xi - gamma_t v_t capped at k_fr f_el with the stored spring and the current velocities, so at rest
  // it is the force of the last step; in motion its damping part uses full- instead of half-step velocities.
  void for_each_contact(const std::function<void(const ContactRecord&)>& visit) const;
  EnergyBudget energy() const;
  double kinetic_energy() const;
  double max_speed() const;

  // Test and analysis hooks.
  void set_fixed_dt(double dt);
  Particles& mutable_particles() { return p_; }  // callers must call refresh() after moving particles
  void refresh();                                // rebuild the list and recompute forces at the current state
  void set_frozen(bool frozen) { frozen_ = frozen; }  // particles keep their positions (the piston still moves)
  std::vector<double> external_fx, external_fy, external_fz;  // extra force per particle [N] (empty = none)

  // Distributed runs: the decomposition this System's particles belong to (null: serial), and which local particles
  // are ghosts (copies owned by another process; empty: none). Set by parallel::MpiDomain::attach.
  Domain* domain() const { return domain_; }
  const std::vector<std::uint8_t>& ghosts() const { return ghost_; }
  double max_radius() const { return max_radius_; }

 private:
  friend class parallel::MpiDomain;
  physics::PairParams make_params(double e_eff, double g8_eff, double r_eff, double m_eff, double restitution,
                                  double friction, double adhesion) const;
  physics::PairParams pair_params(std::size_t i, std::size_t j) const;
  physics::PairParams wall_params(std::size_t i, Wall w) const;
  // Distance from particle i to plane w and its inward normal (n points from the plane to the particle).
  void plane_geometry(std::size_t i, Wall w, double& dist, double& nx, double& ny, double& nz) const {
    nx = ny = nz = 0;
    switch (w) {
      case kBottom: dist = p_.z[i]; nz = 1; break;
      case kXLow: dist = p_.x[i]; nx = 1; break;
      case kXHigh: dist = box_.width - p_.x[i]; nx = -1; break;
      case kYLow: dist = p_.y[i]; ny = 1; break;
      case kYHigh: dist = box_.width - p_.y[i]; ny = -1; break;
      case kPiston: dist = piston_.position - p_.z[i]; nz = -1; break;
      default: dist = 1e300;
    }
  }
  void compute_forces(double dt);
  void rebuild();
  void choose_dt();
  void update_motion_bounds();  // largest |v - v_l| and |a| for the dt criteria
  void update_cake();           // h_L, phi_L and R_tot from the current particles
  void move_piston(double dt);  // the semi-implicit Darcy update (or the massive piston), then C and mu(C)
  void piston_load(double& force, double& stiffness) const;  // F_part and k_p at the current positions
  void update_fluid();          // C from the solid volume below the piston, mu(C), tau_min

  Particles p_;
  Domain* domain_ = nullptr;
  std::vector<std::uint8_t> ghost_;  // 1 for a ghost (distributed runs), empty when every particle is owned
  neighbor::Box box_;
  neighbor::PairList pairs_;
  neighbor::PairListBuilder builder_;
  std::array<WallHistory, kWallCount> walls_;
  std::array<bool, kWallCount> wall_active_{};
  std::array<double, kWallCount> wall_friction_{};
  std::vector<double> x_built_, y_built_, z_built_;  // positions at the last list build
  std::vector<double> pair_fx_, pair_fy_, pair_fz_, pair_k_;  // per entry of a lower-index row: force on i, k_n + k_t

  // Species tables (ns x ns for pairs; ns for walls) and per-species body-force factors.
  int ns_ = 1;
  std::vector<double> e_eff_, g8_eff_, restitution_, friction_, adhesion_;
  std::vector<double> wall_e_eff_, wall_g8_eff_, species_restitution_;
  std::vector<double> weight_factor_;  // F_g = mass * weight_factor * g_vec
  double bottom_adhesion_ = 0;         // K_ad of the floor [N/m]
  double tangential_damping_ = 0;      // zeta_t [1]
  double chatter_guard_ = 0;           // dead band >= guard x (1 - B) f_el dt / m*
  std::vector<double> species_radius_;  // the radius of single-size species, 0 for size distributions
  std::vector<physics::PairParams> pair_table_, wall_table_;  // for single-size species
  bool paper_hertz_ = false;
  physics::LawSettings law_;

  double gx_ = 0, gy_ = 0, gz_ = 0;  // gravity vector [m/s^2]
  double fluid_vz_ = 0;              // v_l [m/s]
  double concentration_ = 0, viscosity_ = 0, v_settle_ = 0, skin_ = 0, max_radius_ = 0;
  bool exact_drag_ = false;
  bool frozen_ = false;

  // Piston (§8).
  PistonState piston_;
  std::string piston_mode_;
  double press_ = 0, outlet_ = 0, filter_resistance_ = 0, piston_mass_ = 0, mu0_ = 0, sauter_radius_ = 0;
  double solid_volume_ = 0, base_viscosity_ = 0, concentration_cap_ = 0, tau_factor_min_ = 0;
  bool domain_concentration_ = false, krieger_ = false;
  std::int64_t cake_interval_ = 50;
  double piston_band_ = 0;       // the piston contacts' L/U dead band [m/s], set each step
  double min_restitution_ = 1;   // smallest B of the species
  bool switch_band_on_ = true;   // false with the paper's literal switch (switch_band = 0)
  std::vector<double> piston_force_, piston_stiffness_;  // per particle, summed in index order (deterministic)

  // Time step.
  bool adaptive_ = true;
  double dt_ = 0, time_ = 0;
  std::int64_t steps_ = 0;
  double k_collision_ = 0.02, c_stiffness_ = 0.2, drag_fraction_ = 0.05, max_growth_ = 0.02;
  double m_eff_min_ = 0, k_hertz_max_ = 0, tau_min_ = 0;
  double step_vmax_ = 0, step_amax_ = 0, step_ratio_min_ = 0;  // from the last step
  double stiffness_max_ = 0;  // largest sum(k) / m of this process's particles at the last force evaluation
  PhaseTimes times_;
};

}  // namespace sedem
