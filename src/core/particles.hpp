// Particle storage: structure of arrays indexed by local slot i; id is the stable tag.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sedem {

struct Particles {
  std::vector<double> x, y, z;        // position [m]
  std::vector<double> vx, vy, vz;     // velocity [m/s]
  std::vector<double> fx, fy, fz;     // total force [N]
  std::vector<double> radius, mass;   // [m], [kg]
  std::vector<double> inv_mass;       // [1/kg]
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> species;

  std::size_t size() const { return x.size(); }

  void resize(std::size_t n) {
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &fx, &fy, &fz, &radius, &mass, &inv_mass}) v->assign(n, 0.0);
    id.assign(n, 0);
    species.assign(n, 0);
  }
};

}  // namespace sedem
