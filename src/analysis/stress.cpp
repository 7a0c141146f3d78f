// sigma_zz per slab: each contact's F_z l_z is split over the slabs crossed by its branch vector.
#include "analysis/stress.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace sedem::analysis {

std::vector<double> slab_stress_zz(const Particles& p, double width, const std::vector<ContactRecord>& contacts,
                                   double slab_thickness, double z_max) {
  assert(slab_thickness > 0 && z_max > 0);
  const auto slabs = static_cast<std::size_t>(std::ceil(z_max / slab_thickness));
  std::vector<double> sigma(slabs, 0.0);
  for (const ContactRecord& c : contacts) {
    if (c.lz == 0) continue;  // horizontal branch: F_z l_z = 0
    // F_z l_z spread uniformly along the branch's z extent: F_z sign(l_z) per unit of z inside each slab.
    const double top = p.z[c.i], bottom = top - c.lz;
    const double lo = std::max(0.0, std::min(top, bottom)), hi = std::min(z_max, std::max(top, bottom));
    if (hi <= lo) continue;
    const double per_length = c.lz > 0 ? c.fz : -c.fz;
    const auto first = static_cast<std::size_t>(lo / slab_thickness);
    for (std::size_t k = first; k < slabs; ++k) {
      const double a = std::max(lo, static_cast<double>(k) * slab_thickness);
      const double b = std::min(hi, static_cast<double>(k + 1) * slab_thickness);
      if (b > a) sigma[k] += per_length * (b - a);
      if (static_cast<double>(k + 1) * slab_thickness >= hi) break;
    }
  }
  for (double& s : sigma) s /= width * width * slab_thickness;
  return sigma;
}

}  // namespace sedem::analysis
