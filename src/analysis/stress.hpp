// Slab-averaged stress from the contact forces (Love–Weber), PHYSICS.md §10: sigma_zz(z) = V_slab^-1 sum F_z l_z.
#pragma once
#include <vector>

#include "core/contact_record.hpp"
#include "core/particles.hpp"

namespace sedem::analysis {

// sigma_zz in horizontal slabs [k h, (k+1) h), k = 0 .. ceil(z_max / h) - 1, over the full width W^2 [Pa], summed
// one contact at a time (no list of the contacts is kept). Each contact contributes F_z l_z, F the contact force on
// i and l the branch vector to i's centre (from j's centre, or from the contact point on a plane), shared among the
// slabs in proportion to the part of l inside each, so that the sum over slabs is exact; parts above z_max are
// dropped. Compression is positive. In a static packing under gravity with frictionless side walls the slab value
// is the mean over the slab of (buoyant weight of the particles with centres above z) / W^2. add() takes the
// engine's contact records (System::for_each_contact) of the particles `p` in a box of width W.
class SlabStressZz {
 public:
  SlabStressZz(const Particles& p, double width, double slab_thickness, double z_max);
  void add(const ContactRecord& c);
  std::vector<double> result() const;  // sigma_zz per slab [Pa]

 private:
  const Particles& p_;
  double width_, slab_thickness_, z_max_;
  std::vector<double> sum_;  // sum of F_z l_z per slab [N m]
};

}  // namespace sedem::analysis
