// The contact network, the walls' geometry and the particle stresses from the engine's contact records.
#include "app/contact_network.hpp"

#include <algorithm>
#include <cmath>

#include "core/units.hpp"

namespace sedem::app {
namespace {

// The hysteresis state of the contact of i with j (pair list entry of row i) or with plane w.
std::int64_t contact_state(const System& sys, const ContactRecord& c) {
  if (c.j < 0) return sys.wall_history(static_cast<Wall>(c.wall)).unloading[c.i];
  const auto& list = sys.pairs();
  const auto& history = sys.pair_history();
  for (std::uint32_t k = list.offsets[c.i]; k < list.offsets[c.i + 1]; ++k)
    if (list.neighbors[k] == static_cast<std::uint32_t>(c.j)) return history.unloading[k];
  return -1;  // not reached: every touching pair is in the list
}

void add_square(io::PolyData& d, const double (&corners)[4][3]) {
  const auto first = static_cast<std::int64_t>(d.points.size() / 3);
  for (const auto& c : corners) d.points.insert(d.points.end(), {c[0], c[1], c[2]});
  for (std::int64_t k = 0; k < 4; ++k) d.connectivity.push_back(first + k);
  d.offsets.push_back(static_cast<std::int64_t>(d.connectivity.size()));
}

}  // namespace

ContactNetwork contact_network(const System& sys, double height) {
  const Particles& p = sys.particles();
  const std::size_t n = p.size();
  ContactNetwork net;
  net.stress.assign(9 * n, 0.0);
  io::DataArray i_id{"i", 1, {}, {}}, j_id{"j", 1, {}, {}}, wall{"wall", 1, {}, {}}, state{"state", 1, {}, {}};
  io::DataArray force{"force", 3, {}, {}}, f_n{"F_n", 1, {}, {}}, f_t{"F_t", 3, {}, {}};
  io::DataArray f_t_magnitude{"F_t_magnitude", 1, {}, {}}, overlap{"overlap", 1, {}, {}};
  double wall_force[kWallCount][3] = {};
  io::PolyData& lines = net.contacts;
  auto add_stress = [&](std::size_t k, double sign, const ContactRecord& c, double arm) {
    const double f[3] = {sign * c.fx, sign * c.fy, sign * c.fz}, nv[3] = {sign * c.nx, sign * c.ny, sign * c.nz};
    const double volume = 4.0 / 3.0 * units::pi * p.radius[k] * p.radius[k] * p.radius[k];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) net.stress[9 * k + 3 * a + b] += f[a] * arm * nv[b] / volume;
  };
  sys.for_each_contact([&](const ContactRecord& c) {
    const auto first = static_cast<std::int64_t>(lines.points.size() / 3);
    lines.points.insert(lines.points.end(),
                        {p.x[c.i], p.y[c.i], p.z[c.i], p.x[c.i] - c.lx, p.y[c.i] - c.ly, p.z[c.i] - c.lz});
    lines.connectivity.insert(lines.connectivity.end(), {first, first + 1});
    lines.offsets.push_back(first + 2);
    i_id.integers.push_back(p.id[c.i]);
    j_id.integers.push_back(c.j >= 0 ? p.id[static_cast<std::size_t>(c.j)] : -1);
    wall.integers.push_back(c.wall);
    state.integers.push_back(contact_state(sys, c));
    const double fn = c.fx * c.nx + c.fy * c.ny + c.fz * c.nz;
    const double t[3] = {c.fx - fn * c.nx, c.fy - fn * c.ny, c.fz - fn * c.nz};
    force.values.insert(force.values.end(), {c.fx, c.fy, c.fz});
    f_n.values.push_back(fn);
    f_t.values.insert(f_t.values.end(), {t[0], t[1], t[2]});
    f_t_magnitude.values.push_back(std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]));
    overlap.values.push_back(c.overlap);
    add_stress(c.i, 1.0, c, p.radius[c.i] - 0.5 * c.overlap);
    if (c.j >= 0) {
      const auto j = static_cast<std::size_t>(c.j);
      add_stress(j, -1.0, c, p.radius[j] - 0.5 * c.overlap);
    } else {
      wall_force[c.wall][0] -= c.fx;
      wall_force[c.wall][1] -= c.fy;
      wall_force[c.wall][2] -= c.fz;
    }
  });
  lines.cell_data = {i_id, j_id, wall, force, f_n, f_t, f_t_magnitude, overlap, state};

  const double w = sys.box().width;
  double top = sys.has_piston() ? sys.piston().position : 0.0;
  for (std::size_t k = 0; k < n; ++k) top = std::max(top, p.z[k] + p.radius[k]);
  top = std::max(top, height);
  io::DataArray wall_index{"wall", 1, {}, {}}, plane_force{"force", 3, {}, {}};
  for (int q = 0; q < kWallCount; ++q) {
    if (!sys.model().planes.has(static_cast<Wall>(q))) continue;
    const double zp = q == kPiston ? sys.piston().position : 0.0;
    switch (q) {
      case kBottom:
      case kPiston:
        add_square(net.walls, {{0, 0, zp}, {w, 0, zp}, {w, w, zp}, {0, w, zp}});
        break;
      case kXLow:
      case kXHigh: {
        const double x = q == kXLow ? 0.0 : w;
        add_square(net.walls, {{x, 0, 0}, {x, w, 0}, {x, w, top}, {x, 0, top}});
        break;
      }
      default: {
        const double y = q == kYLow ? 0.0 : w;
        add_square(net.walls, {{0, y, 0}, {w, y, 0}, {w, y, top}, {0, y, top}});
      }
    }
    wall_index.integers.push_back(q);
    plane_force.values.insert(plane_force.values.end(), {wall_force[q][0], wall_force[q][1], wall_force[q][2]});
  }
  net.walls.polygons = true;
  net.walls.cell_data = {wall_index, plane_force};
  return net;
}

}  // namespace sedem::app
