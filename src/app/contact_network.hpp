// The contact network at a snapshot: every contact as a line with its forces (contacts_<k>.vtp), the planes and the
// piston as polygons (walls_<k>.vtp), and the Love-Weber stress of each particle, from one pass of the engine's
// contact visitor (System::for_each_contact): no force is computed here.
#pragma once
#include <cstddef>
#include <filesystem>
#include <vector>

#include "integrate/system.hpp"
#include "io/vtk.hpp"

namespace sedem::app {

struct ContactNetwork {
  // Contacts in contacts_<k>.vtp (write_contacts).
  std::size_t contacts = 0;
  // The present planes as squares (the side walls up to the highest of `height`, the piston and the particles; the
  // piston at z_p), with cell data wall (Wall index) and force (of the particles on the plane, N, x3).
  io::PolyData walls;
  // Per particle slot, sigma_ab = (1/V_p) sum_c f_a l_b [Pa], row-major (9 values): f the contact force on the
  // particle, l = (r - delta/2) n from the contact point (the middle of the overlap) to its centre, V_p = 4/3 pi r^3.
  // Compression is positive (as for sigma_zz of the profiles).
  std::vector<double> stress;
};

// `height`: L0, the least height of the side walls drawn [m]. One pass of the contact visitor.
ContactNetwork contact_network(const System& sys, double height);

// contacts_<k>.vtp: one line per contact, from the centre of i to the centre of j's image across a periodic side
// (x_i - l) or to the contact point on a plane. Cell data: i, j (particle ids; j = -1 on a plane), wall (the plane's
// Wall index, -1 for a pair), force (on i, N, x3), F_n (f . n, N; positive pushes i away from j), F_t (f - F_n n,
// N, x3), F_t_magnitude (N), overlap (m), state (hysteresis branch: 0 loading, 1 unloading). Each array is made in a
// pass of the contact visitor of its own while the file is written, so no copy of the network is held: its records
// are the largest output of a packed bed. `contacts`: ContactNetwork::contacts of the same state.
void write_contacts(const std::filesystem::path& path, const System& sys, std::size_t contacts,
                    const io::FieldData& field);

}  // namespace sedem::app
