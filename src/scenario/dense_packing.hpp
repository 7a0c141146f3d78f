// Dense initial packings (C up to 0.6): random centres, radii grown from a fraction of their size while a Jacobi
// relaxation of a soft harmonic repulsion removes the overlaps, as in O'Hern et al., Phys. Rev. E 68, 011306 (2003).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace sedem {

class Rng;

struct DenseBox {
  double width = 0, height = 0;  // [0, W]^2 x [0, H] [m]
  bool periodic = false;         // lateral sides
  double gap = 0;                // surface gap aimed at; at least gap / 2 is kept [m]
  std::int64_t max_sweeps = 0;   // relaxation sweeps before giving up
};

struct DensePacking {
  std::vector<double> x, y, z;  // centres [m], in the order of the radii
  std::int64_t sweeps = 0;      // relaxation sweeps used
  double max_overlap = 0;       // largest overlap at the true radii / the smaller radius (walls: / r) [1]
  double min_gap = 0;           // smallest surface gap between two particles [m]
  double concentration = 0;     // solids volume / W^2 H [1]
  bool converged = false;       // every pair and wall at least gap / 2 apart
};

// Places spheres of `radii` in the box without overlap: centres uniform in the box (drawn from `rng`, three
// uniforms per particle), every radius scaled by s0 = (0.2 / C)^(1/3) (at most 1), then each sweep moves every
// particle by 0.9 of each of its overlaps at once (an over-relaxed Jacobi step: the result does not depend on the
// visiting order), clamps it inside the walls, and raises s by 0.2 % while the largest overlap is below 5 % of a
// radius, until s = 1 and no pair is closer than gap / 2. The sweeps run on the thread team (parallel/for_each.hpp):
// the same particles for a seed on any thread count.
DensePacking dense_packing(const std::vector<double>& radii, const DenseBox& box, Rng& rng);

}  // namespace sedem
