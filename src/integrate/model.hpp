// The fixed parts of a System and the models a step consults: the box, the material tables, the planes, the piston,
// the fluid, the contact-law settings and the body forces. Built once from a SystemConfig.
#pragma once
#include "core/box.hpp"
#include "physics/body/fluid.hpp"
#include "physics/contact/contact_law.hpp"
#include "physics/contact/material_tables.hpp"
#include "walls/piston.hpp"
#include "walls/planes.hpp"

namespace sedem {

struct Model {
  Box box;
  physics::MaterialTables tables;
  walls::Planes planes;
  walls::Piston piston;
  physics::Fluid fluid;
  physics::LawSettings law;
  double gx = 0, gy = 0, gz = 0;  // gravity vector [m/s^2]
  bool simd_law = true;           // pairs through the vectorized law; false: the scalar law lane by lane (tests)
  bool exact_drag = false;        // exponential drag decay around the half-kicks instead of drag in the force
  bool rotation = false;          // rotating spheres (contact.rotation): omega, torques, rolling and twisting
  double skin = 0;                // pair-list skin [m]
  double max_radius = 0;          // largest radius [m]
  double v_settle = 0;            // v_t of the largest particle with mu(C) at the start [m/s]
};

}  // namespace sedem
