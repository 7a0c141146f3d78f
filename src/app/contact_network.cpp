// The contact network, the walls' geometry and the particle stresses from the engine's contact records.
#include "app/contact_network.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/units.hpp"

namespace sedem::app {
namespace {

// The hysteresis state of the contact of i with j (pair list entry of row i) or with plane w.
std::int64_t contact_state(const System& sys, const ContactRecord& c) {
  if (c.j < 0) return sys.plane_history(static_cast<Wall>(c.wall)).value(&physics::ContactHistory::unloading, c.i);
  const auto& list = sys.pairs();
  const auto& history = sys.pair_history();
  for (std::uint32_t k = list.offsets[c.i]; k < list.offsets[c.i + 1]; ++k)
    if (list.neighbors[k] == static_cast<std::uint32_t>(c.j)) return history.unloading[list.slot[k]];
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
  double wall_force[kWallCount][3] = {};
  auto add_stress = [&](std::size_t k, double sign, const ContactRecord& c, double arm) {
    const double f[3] = {sign * c.fx, sign * c.fy, sign * c.fz}, nv[3] = {sign * c.nx, sign * c.ny, sign * c.nz};
    const double volume = 4.0 / 3.0 * units::pi * p.radius[k] * p.radius[k] * p.radius[k];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) net.stress[9 * k + 3 * a + b] += f[a] * arm * nv[b] / volume;
  };
  sys.for_each_contact([&](const ContactRecord& c) {
    ++net.contacts;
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
  net.walls.cell_data.push_back(std::move(wall_index));
  net.walls.cell_data.push_back(std::move(plane_force));
  return net;
}

void write_contacts(const std::filesystem::path& path, const System& sys, std::size_t contacts,
                    const io::FieldData& field) {
  const Particles& p = sys.particles();
  using Put = io::StreamedArray::Put;
  using PutInteger = io::StreamedArray::PutInteger;
  // A Float64 array of `components` values per contact, and an Int64 one.
  auto values = [&sys](std::string name, int components, auto value) {
    io::StreamedArray a{std::move(name), components, false, {}, {}};
    a.produce = [&sys, value](const Put& put) { sys.for_each_contact([&](const ContactRecord& c) { value(c, put); }); };
    return a;
  };
  auto integers = [&sys](std::string name, auto value) {
    io::StreamedArray a{std::move(name), 1, true, {}, {}};
    a.produce_integers = [&sys, value](const PutInteger& put) {
      sys.for_each_contact([&](const ContactRecord& c) { put(value(c)); });
    };
    return a;
  };
  auto normal_force = [](const ContactRecord& c) { return c.fx * c.nx + c.fy * c.ny + c.fz * c.nz; };
  io::StreamedPolyData d;
  d.points = 2 * contacts;
  d.cells = contacts;
  d.connections = 2 * contacts;
  d.points_xyz = values("Points", 3, [&p](const ContactRecord& c, const Put& put) {
    for (const double v : {p.x[c.i], p.y[c.i], p.z[c.i], p.x[c.i] - c.lx, p.y[c.i] - c.ly, p.z[c.i] - c.lz}) put(v);
  });
  d.connectivity = {"connectivity", 1, true, {}, [contacts](const PutInteger& put) {
                      for (std::size_t k = 0; k < 2 * contacts; ++k) put(static_cast<std::int64_t>(k));
                    }};
  d.offsets = {"offsets", 1, true, {}, [contacts](const PutInteger& put) {
                 for (std::size_t k = 1; k <= contacts; ++k) put(static_cast<std::int64_t>(2 * k));
               }};
  d.cell_data.push_back(integers("i", [&p](const ContactRecord& c) { return p.id[c.i]; }));
  d.cell_data.push_back(integers("j", [&p](const ContactRecord& c) -> std::int64_t {
    return c.j >= 0 ? p.id[static_cast<std::size_t>(c.j)] : -1;
  }));
  d.cell_data.push_back(integers("wall", [](const ContactRecord& c) -> std::int64_t { return c.wall; }));
  d.cell_data.push_back(
      values("force", 3, [](const ContactRecord& c, const Put& put) { put(c.fx), put(c.fy), put(c.fz); }));
  d.cell_data.push_back(
      values("F_n", 1, [normal_force](const ContactRecord& c, const Put& put) { put(normal_force(c)); }));
  d.cell_data.push_back(values("F_t", 3, [normal_force](const ContactRecord& c, const Put& put) {
    const double fn = normal_force(c);
    put(c.fx - fn * c.nx), put(c.fy - fn * c.ny), put(c.fz - fn * c.nz);
  }));
  d.cell_data.push_back(values("F_t_magnitude", 1, [normal_force](const ContactRecord& c, const Put& put) {
    const double fn = normal_force(c);
    const double t[3] = {c.fx - fn * c.nx, c.fy - fn * c.ny, c.fz - fn * c.nz};
    put(std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]));
  }));
  d.cell_data.push_back(values("overlap", 1, [](const ContactRecord& c, const Put& put) { put(c.overlap); }));
  d.cell_data.push_back(integers("state", [&sys](const ContactRecord& c) { return contact_state(sys, c); }));
  io::write_vtp(path, d, field);
}

}  // namespace sedem::app
