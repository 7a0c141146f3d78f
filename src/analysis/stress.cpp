// sigma_zz per slab: each contact's F_z l_z is split over the slabs crossed by its branch vector.
#include "analysis/stress.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace sedem::analysis {

SlabStressZz::SlabStressZz(const Particles& p, double width, double slab_thickness, double z_max)
    : p_(p), width_(width), slab_thickness_(slab_thickness), z_max_(z_max) {
  assert(slab_thickness > 0 && z_max > 0);
  sum_.assign(static_cast<std::size_t>(std::ceil(z_max / slab_thickness)), 0.0);
}

void SlabStressZz::add(const ContactRecord& c) {
  if (c.lz == 0) return;  // horizontal branch: F_z l_z = 0
  // F_z l_z spread uniformly along the branch's z extent: F_z sign(l_z) per unit of z inside each slab.
  const double top = p_.z[c.i], bottom = top - c.lz;
  const double lo = std::max(0.0, std::min(top, bottom)), hi = std::min(z_max_, std::max(top, bottom));
  if (hi <= lo) return;
  const double per_length = c.lz > 0 ? c.fz : -c.fz;
  const std::size_t slabs = sum_.size();
  for (auto k = static_cast<std::size_t>(lo / slab_thickness_); k < slabs; ++k) {
    const double a = std::max(lo, static_cast<double>(k) * slab_thickness_);
    const double b = std::min(hi, static_cast<double>(k + 1) * slab_thickness_);
    if (b > a) sum_[k] += per_length * (b - a);
    if (static_cast<double>(k + 1) * slab_thickness_ >= hi) break;
  }
}

std::vector<double> SlabStressZz::result() const {
  std::vector<double> sigma = sum_;
  for (double& s : sigma) s /= width_ * width_ * slab_thickness_;
  return sigma;
}

}  // namespace sedem::analysis
