// The contact law over a batch of touching contacts at once (structure of arrays), vectorized with Google Highway and
// dispatched at run time to the widest SIMD unit of the machine (SSE4, AVX2, AVX-512, NEON, SVE ...). Each lane
// gives bitwise the result of the scalar law (contact_law.hpp) on the same contact: the same IEEE operations in the
// same order, branches replaced by selects, no fused multiply-add. contact_forces_scalar is the reference, lane by
// lane through contact_force; the two are compared by the unit tests on every target this build carries.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

#include "physics/contact/contact_law.hpp"

namespace sedem::physics {

struct ContactBatch {
  static constexpr std::size_t kLanes = 64;  // contacts per batch; a multiple of every vector length
  // Inputs of a pair: the separation d = x_i - x_j [m], |d|^2 [m^2] and the reach r_i + r_j [m]; pair_forces turns
  // them into the geometry below. A plane contact sets the geometry directly.
  alignas(64) double dx[kLanes], dy[kLanes], dz[kLanes], d2[kLanes], reach[kLanes];
  // Geometry: unit normal from j (or the plane) to i and the overlap delta > 0 [m].
  alignas(64) double nx[kLanes], ny[kLanes], nz[kLanes], delta[kLanes];
  alignas(64) double vx[kLanes], vy[kLanes], vz[kLanes];  // relative velocity v_i - v_j [m/s]
  // History in and out: the tangential spring [m] and the hysteresis state (0.0 = L, 1.0 = U).
  alignas(64) double xi_x[kLanes], xi_y[kLanes], xi_z[kLanes], unloading[kLanes];
  // Parameters per lane (when `uniform` is null).
  alignas(64) double k_hertz[kLanes], k_shear[kLanes], c_shear[kLanes], restitution[kLanes], friction[kLanes],
      adhesion_force[kLanes], switch_kick[kLanes];
  const PairParams* uniform = nullptr;  // one parameter set for every lane
  // Outputs: the force on i [N], f_el [N] and k_n + k_t [N/m].
  alignas(64) double fx[kLanes], fy[kLanes], fz[kLanes], elastic[kLanes], stiffness[kLanes];

  void set_params(std::size_t l, const PairParams& p) {
    k_hertz[l] = p.k_hertz;
    k_shear[l] = p.k_shear;
    c_shear[l] = p.c_shear;
    restitution[l] = p.restitution;
    friction[l] = p.friction;
    adhesion_force[l] = p.adhesion_force;
    switch_kick[l] = p.switch_kick;
  }
  PairParams params(std::size_t l) const {
    if (uniform) return *uniform;
    return {k_hertz[l], k_shear[l], c_shear[l], restitution[l], friction[l], adhesion_force[l], switch_kick[l]};
  }
  // Copies the last lane into lanes [count, round_up(count)) of the arrays the law reads (separations for `pairs`,
  // otherwise the geometry), so that whole vectors hold valid contacts.
  std::size_t pad(std::size_t count, bool pairs);
};

// Lanes [0, count) (count <= kLanes) of pairs, from their separations: the normal and overlap (written to the
// geometry arrays), then the law advancing the history over dt where d2 < reach^2; lanes apart give zero force and a
// reset history (what the force pass stores for a pair apart).
void pair_forces(ContactBatch& batch, std::size_t count, const LawSettings& law, double dt);
// Lanes [0, count) of touching contacts with their geometry set (planes): the law (contact_force for each lane).
void contact_forces(ContactBatch& batch, std::size_t count, const LawSettings& law, double dt);
// The same, one lane at a time through the scalar law: the references of the vectorized ones.
void pair_forces_scalar(ContactBatch& batch, std::size_t count, const LawSettings& law, double dt);
void contact_forces_scalar(ContactBatch& batch, std::size_t count, const LawSettings& law, double dt);

// The SIMD target the dispatch chose on this machine (e.g. "AVX3"), for the run's summary.
std::string simd_target();

}  // namespace sedem::physics
