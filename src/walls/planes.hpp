// The planes of the box (bottom, four side walls, piston): which are present, their friction, and the distance and
// inward normal of a particle to each. Each plane keeps one contact-history entry per particle, with the fields of a
// pair contact (physics/contact/contact_history.hpp), springs only where the plane has friction.
#pragma once
#include <array>

#include "core/box.hpp"
#include "core/particles.hpp"

namespace sedem::walls {

struct Planes {
  std::array<bool, kWallCount> present{};
  std::array<double, kWallCount> friction{};  // k_fr of each plane
  std::array<int, kWallCount> active{};       // the present planes, in Wall order
  int active_count = 0;

  Planes() = default;
  Planes(const Box& box, bool piston, const std::array<double, kWallCount>& plane_friction) {
    present = {true, !box.periodic, !box.periodic, !box.periodic, !box.periodic, piston};
    friction = plane_friction;
    for (int w = 0; w < kWallCount; ++w)
      if (present[w]) active[active_count++] = w;
  }
  bool has(Wall w) const { return present[w]; }
};

// Distance from particle i to plane w and its inward normal (n points from the plane to the particle).
inline void plane_geometry(const Particles& p, std::size_t i, Wall w, const Box& box, double piston_position,
                           double& dist, double& nx, double& ny, double& nz) {
  nx = ny = nz = 0;
  switch (w) {
    case kBottom:
      dist = p.z[i];
      nz = 1;
      break;
    case kXLow:
      dist = p.x[i];
      nx = 1;
      break;
    case kXHigh:
      dist = box.width - p.x[i];
      nx = -1;
      break;
    case kYLow:
      dist = p.y[i];
      ny = 1;
      break;
    case kYHigh:
      dist = box.width - p.y[i];
      ny = -1;
      break;
    case kPiston:
      dist = piston_position - p.z[i];
      nz = -1;
      break;
    default:
      dist = 1e300;
  }
}

}  // namespace sedem::walls
