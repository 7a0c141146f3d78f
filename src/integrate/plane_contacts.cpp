// The near particles of each plane, found by plane_geometry's distance at the current positions.
#include "integrate/plane_contacts.hpp"

#include <cstdint>
#include <vector>

#include "walls/planes.hpp"

namespace sedem {

void refresh_plane_histories(State& st, const Model& m, double margin, PlaneScratch& scratch, unsigned planes) {
  const Particles& p = st.particles;
  const std::size_t n = p.size();
  for (int q = 0; q < m.planes.active_count; ++q) {
    const int w = m.planes.active[q];
    physics::PlaneHistory& h = st.walls[w];
    if (!(planes & (1u << w)) || !h.present) continue;
    std::vector<std::uint32_t>& near = scratch.near;
    near.clear();
    std::size_t e = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (st.is_ghost(i)) continue;  // its owner computes its plane contacts
      while (e < h.particle.size() && h.particle[e] < i) ++e;
      const bool set = e < h.particle.size() && h.particle[e] == i && h.history.is_set(e);
      double dist, nx, ny, nz;
      walls::plane_geometry(p, i, static_cast<Wall>(w), m.box, st.piston.position, dist, nx, ny, nz);
      if (set || dist < p.radius[i] + margin) near.push_back(static_cast<std::uint32_t>(i));
    }
    h.set_particles(near, scratch.history);
  }
}

}  // namespace sedem
