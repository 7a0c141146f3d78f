// The force pass of a step (PHYSICS.md §2–§7): each pair evaluated once, then every particle gathers its body
// forces, its row's pair forces and its planes; and the same contacts seen from outside the step (for_each_contact,
// contact_summary, energy), through the one pair and plane evaluation below.
#pragma once
#include <cmath>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "core/contact_record.hpp"
#include "integrate/domain.hpp"
#include "integrate/fluid_column.hpp"
#include "integrate/model.hpp"
#include "integrate/state.hpp"
#include "physics/body/drag.hpp"

namespace sedem {

// Per-particle contact information computed on demand from the current state (for output and analysis).
struct ContactSummary {
  std::vector<std::int32_t> contacts;  // contacts of each particle, walls included
  std::vector<double> elastic_sum;     // sum of |f_el| over its contacts [N]
  std::int64_t pair_contacts = 0;      // particle-particle contacts, each counted once
  std::int64_t wall_contacts = 0;      // particle-plane contacts
  double floor_force = 0;              // total normal force on the bottom plane [N] (f_el - F_ad summed)
  double max_overlap_ratio = 0;        // max delta / r over all contacts
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;  // touching particle pairs (i < j), in index order
};

struct EnergyBudget {
  double kinetic = 0;        // sum m v^2 / 2 [J]
  double elastic = 0;        // Hertz energy on the current branches [J]
  double gravitational = 0;  // -F_g . x summed [J]
};

// Separation of particle i (at xi, yi, zi, radius ri) from particle j, minimum image laterally.
struct PairGeometry {
  double dx, dy, dz, d2, touch;  // i - j [m], its square [m^2], r_i + r_j [m]
  bool touching() const { return d2 < touch * touch; }
};
inline PairGeometry pair_geometry(double xi, double yi, double zi, double ri, const Particles& p, std::size_t j,
                                  const Box& box) {
  const double dx = wrap_delta(xi - p.x[j], box), dy = wrap_delta(yi - p.y[j], box), dz = zi - p.z[j];
  return {dx, dy, dz, dx * dx + dy * dy + dz * dz, ri + p.radius[j]};
}
// The law on a touching pair: normal from j to i, overlap, relative velocity (vxi - v_j, ...).
inline physics::ContactForce evaluate_pair(const PairGeometry& g, double vxi, double vyi, double vzi,
                                           const Particles& p, std::size_t j, double dt, const physics::PairParams& pp,
                                           const physics::LawSettings& law, physics::History h) {
  const double dist = std::sqrt(g.d2), inv = 1.0 / dist;
  return physics::contact_force({g.dx * inv, g.dy * inv, g.dz * inv, g.touch - dist},
                                {vxi - p.vx[j], vyi - p.vy[j], vzi - p.vz[j]}, dt, pp, law, h);
}

// The contact-point term of a rotating run, (a_i omega_i + a_j omega_j) x n, with the arms a = r - delta/2 of a pair;
// j = size_t(-1): a plane (arm r - delta, at rest) [m/s]. The contact point moves at v_i - v_j - this.
struct SpinVelocity {
  double x = 0, y = 0, z = 0;
};
inline SpinVelocity spin_velocity(const Particles& p, std::size_t i, std::size_t j, double nx, double ny, double nz,
                                  double delta) {
  const bool plane = j == static_cast<std::size_t>(-1);
  const double a_i = plane ? p.radius[i] - delta : p.radius[i] - 0.5 * delta;
  double sx = a_i * p.wx[i], sy = a_i * p.wy[i], sz = a_i * p.wz[i];
  if (!plane) {
    const double a_j = p.radius[j] - 0.5 * delta;
    sx += a_j * p.wx[j];
    sy += a_j * p.wy[j];
    sz += a_j * p.wz[j];
  }
  return {sy * nz - sz * ny, sz * nx - sx * nz, sx * ny - sy * nx};
}

// The exact split drag around a half-kick (optional): v <- v_l + (v - v_l) exp(-h/tau), tau = m / (6 pi mu r): its
// factor exp(-h/tau) and its update of one velocity (the loops that hold the arrays through restrict pointers call
// these two, since a write through Particles would alias them), and both for particle i.
inline double drag_decay_factor(double radius, double inv_mass, double h, double viscosity) {
  return std::exp(-h * physics::stokes_coefficient(viscosity, radius) * inv_mass);
}
inline void decay_towards_fluid(double& vx, double& vy, double& vz, double factor, double fluid_vz) {
  vx *= factor;
  vy *= factor;
  vz = fluid_vz + (vz - fluid_vz) * factor;
}
inline void drag_decay(Particles& p, std::size_t i, double h, double viscosity, double fluid_vz) {
  decay_towards_fluid(p.vx[i], p.vy[i], p.vz[i], drag_decay_factor(p.radius[i], p.inv_mass[i], h, viscosity), fluid_vz);
}
// The same for the spin of a rotating run: omega <- omega exp(-h/tau_r), tau_r = I / (8 pi mu r^3) (the fluid does
// not rotate).
inline void spin_drag_decay(Particles& p, std::size_t i, double h, double viscosity) {
  const double r = p.radius[i];
  const double f = std::exp(-h * physics::rotational_stokes_coefficient(viscosity, r) * 2.5 * p.inv_mass[i] / (r * r));
  p.wx[i] *= f;
  p.wy[i] *= f;
  p.wz[i] *= f;
}
// The half-kick of the spin: omega += h tau / I, I = (2/5) m r^2.
inline void spin_kick(Particles& p, std::size_t i, double h) {
  const double r = p.radius[i];
  const double a = h * 2.5 * p.inv_mass[i] / (r * r);
  p.wx[i] += a * p.tqx[i];
  p.wy[i] += a * p.tqy[i];
  p.wz[i] += a * p.tqz[i];
}

// The closing half-kick of a step, done by the force pass as soon as a particle's force is complete:
// v += (dt/2) F / m, then the exact drag decay (if on).
struct HalfKick {
  double half = 0;  // dt/2 [s]
};

// What the pass found over this process's owned particles, for the time-step criteria (§9).
struct PassMaxima {
  double stiffness = 0;  // largest sum(k_n + k_t) / m [1/s^2]
  double v2 = 0;         // largest |v - v_l|^2 after the kick [m^2/s^2] (+inf if not finite)
  double a2 = 0;         // largest |F/m|^2 [m^2/s^4] (+inf if not finite)
};

// How the pass stores the pair forces between its two sweeps: kAuto follows the previous pass's share of touching
// pairs (sparse below a quarter); kDense and kSparse force one path (a test hook: both give the same bits).
enum class PairStorage { kAuto, kDense, kSparse };

class ForcePass {
 public:
  ForcePass() = default;
  void set_pair_storage(PairStorage storage) { storage_ = storage; }
  // Forces on every owned particle at the current positions and (half-step) velocities, advancing the contact
  // history over dt (0: no slip increment), then the half-kick (if given). Sets the piston's F_part, k_p and
  // contacts.
  // column: the fluid's force on each particle under the column coupling (null: the paper's Stokes drag).
  PassMaxima compute(State& state, const Model& model, const ExternalLoads& loads, Domain* domain, double dt,
                     const HalfKick* kick = nullptr, const FluidColumn* column = nullptr);
  // Frees the per-pair and per-particle buffers, which every pass sizes anew (their contents live within a pass).
  void release_buffers() { *this = ForcePass{storage_, touching_pairs_}; }

 private:
  ForcePass(PairStorage storage, std::size_t touching) : touching_pairs_(touching), storage_(storage) {}
  struct PairForce {
    double fx, fy, fz, k;  // force on i [N], k_n + k_t [N/m]
  };
  struct PairTorque {
    double ti_x, ti_y, ti_z, tj_x, tj_y, tj_z;  // torque on i and on j [N m] (rotating runs)
  };
  // compute() of a rotating run (force_pass_rotation.cpp): each pair once through the scalar law with the spins,
  // then each particle's forces and torques and its half-kicks of v and omega.
  PassMaxima compute_rotating(State& state, const Model& model, const ExternalLoads& loads, double dt,
                              const HalfKick* kick);
  // The piston's F_part, k_p and contacts from the per-particle sums of the pass, in index (or global-id) order.
  void sum_piston(State& state, const Model& model, Domain* domain) const;
  std::vector<PairForce> pair_force_;            // per pair (PairList::slot), as seen from its lower index
  std::vector<std::uint8_t> pair_touching_;      // per pair: touching at this pass (sparse passes only)
  std::vector<std::uint8_t> particle_touching_;  // per particle: a pair of its row touches (sparse; 0 after)
  std::size_t touching_pairs_ = 0;               // pairs touching at the last pass
  PairStorage storage_ = PairStorage::kAuto;
  std::vector<PairTorque> pair_torque_;                  // per pair, rotating runs only
  std::vector<double> piston_force_, piston_stiffness_;  // per particle, summed in index order (deterministic)
};

// Calls visit once per touching pair (with i < j) and once per particle-plane contact, in a fixed order.
// Side-effect free: the hysteresis state is the stored one (no switch) and the tangential force is -k_t xi -
// gamma_t v_t capped at k_fr f_el with the stored spring and the current velocities, so at rest it is the force of
// the last step; in motion its damping part uses full- instead of half-step velocities.
void for_each_contact(const State& state, const Model& model, const std::function<void(const ContactRecord&)>& visit);
ContactSummary contact_summary(const State& state, const Model& model);
EnergyBudget energy(const State& state, const Model& model);

}  // namespace sedem
