// Which particles each plane keeps a contact history for (physics::PlaneHistory): those that may touch it before the
// next refresh, and those whose history is set. The System refreshes every plane at each list build and the piston
// also when it has moved a quarter of the skin since its last refresh.
#pragma once
#include <cstdint>
#include <vector>

#include "integrate/model.hpp"
#include "integrate/state.hpp"

namespace sedem {

// The near margin of a refresh [m]: between two list builds a particle moves at most skin/2 from where it was built,
// so at most one skin from where a refresh between the builds finds it; the piston at most a quarter of the skin
// more. A particle farther than r + margin from a plane cannot touch it before the next refresh.
inline double plane_margin(double skin) { return 1.5 * skin; }
// How far the piston may move between two refreshes of its list [m].
inline double piston_travel(double skin) { return 0.25 * skin; }

// The planes in `planes` (bit w: plane w) keep the owned particles within r + margin of them (plane_geometry's
// distance) and those whose history with them is set; every other entry is dropped (it holds the initial state).
// `scratch` holds the arrays a refresh reuses (kept between refreshes by the caller: no allocation once grown).
struct PlaneScratch {
  std::vector<std::uint32_t> near;
  physics::ContactHistory history;
};
void refresh_plane_histories(State& state, const Model& model, double margin, PlaneScratch& scratch,
                             unsigned planes = ~0u);

}  // namespace sedem
