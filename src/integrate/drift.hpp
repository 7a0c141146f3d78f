// The opening half-kick and the drift of a step (PHYSICS.md §2), with the largest displacement since the list build.
#pragma once
#include <cstdint>

#include "core/box.hpp"
#include "core/particles.hpp"

namespace sedem {

// v += dt/2 F/m (with exact_drag, after the drag decay over dt/2 towards v_l = (0, 0, fluid_vz) at the viscosity
// [Pa s]), then x += dt v, wrapped laterally in a periodic box; ghosts (ghost[i] = 1, or none if null) stay. Returns
// the largest |x - x_built|^2 over the moved particles [m^2] (a NaN counts as 0).
double kick_and_drift(Particles& p, const Box& box, const std::uint8_t* ghost, double dt, bool exact_drag,
                      double viscosity, double fluid_vz);

}  // namespace sedem
