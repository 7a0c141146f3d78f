// The box: lateral width and boundary kind (walls or periodic), the minimum image, and the names of its planes.
#pragma once

namespace sedem {

// Lateral geometry of the box: [0, W]^2, walls or periodic in x and y; z is open above the floor.
struct Box {
  double width = 0;       // W [m]
  bool periodic = false;  // lateral periodic boundaries instead of side walls
};

// Minimum-image separation along a periodic lateral axis (identity for walls).
inline double wrap_delta(double d, const Box& box) {
  if (!box.periodic) return d;
  const double half = 0.5 * box.width;
  return d > half ? d - box.width : (d < -half ? d + box.width : d);
}

// Planes of the box. The bottom is z = 0 with normal +z; side walls are absent with periodic laterals; the piston
// is the plane z = z_p(t) with normal -z, present only with a piston.
enum Wall : int { kBottom = 0, kXLow, kXHigh, kYLow, kYHigh, kPiston, kWallCount };

// The name of each plane in output files (checkpoint groups, wall geometry, contact records).
inline const char* wall_name(int w) {
  constexpr const char* names[kWallCount] = {"bottom", "x_low", "x_high", "y_low", "y_high", "piston"};
  return w >= 0 && w < kWallCount ? names[w] : "none";
}

}  // namespace sedem
