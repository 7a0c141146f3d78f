// One touching contact at the current state, as the engine reports it to analysis and output.
#pragma once
#include <cstdint>

namespace sedem {

// A contact seen from particle i (for analysis: stress, force networks).
struct ContactRecord {
  std::uint32_t i = 0;
  std::int32_t j = -1;            // the other particle, or -1 for a plane
  int wall = -1;                  // the plane (Wall) for a particle-plane contact, -1 for a pair
  double nx = 0, ny = 0, nz = 0;  // unit normal from j (or the plane) to i
  double overlap = 0;             // delta [m]
  double lx = 0, ly = 0, lz = 0;  // branch vector to i's centre from j's centre (minimum image) or from the
                                  // contact point on the plane [m]
  double elastic = 0;             // f_el = beta k_H delta^1.5 on the stored branch [N]
  double normal = 0;              // f_el - F_ad, along n [N]
  double fx = 0, fy = 0, fz = 0;  // total contact force on i, normal plus tangential [N] (j gets the negative)
};

}  // namespace sedem
