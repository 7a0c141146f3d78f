// Scenario -> SystemConfig: species materials, planes' friction and adhesion, fluid, piston mode, law and time step.
#include "scenario/build_system.hpp"

#include <algorithm>

namespace sedem {

SystemConfig system_config(const Scenario& s) {
  SystemConfig c;
  c.box = {s.width, s.lateral == "periodic"};
  c.height = s.height;
  auto species_material = [](const Material& m) {
    return physics::SpeciesMaterial{m.density,  m.youngs_modulus, m.poisson_ratio,      m.restitution_energy,
                                    m.friction, m.adhesion,       m.rolling_friction, m.twisting_friction};
  };
  if (s.species.empty()) c.material.species.push_back(species_material(s.material));
  for (const Species& sp : s.species) c.material.species.push_back(species_material(sp.material));
  c.material.rigid_walls = s.rigid_walls;
  c.material.paper_hertz = s.hertz == "paper";
  c.material.buoyancy = s.buoyancy;
  c.material.fluid_density = s.fluid_density;
  c.material.bottom_adhesion = s.bottom_adhesion;
  c.material.tangential_damping = s.tangential_damping;
  c.material.chatter_guard = s.switch_band > 0 ? s.chatter_guard : 0.0;  // switch_band = 0: the literal switch
  c.material.wall_friction = {s.bottom_friction,    s.side_wall_friction, s.side_wall_friction,
                              s.side_wall_friction, s.side_wall_friction, std::max(0.0, s.piston_friction)};

  c.fluid.viscosity = s.viscosity;
  c.fluid.concentration_cap = s.concentration_cap;
  c.fluid.krieger = s.viscosity_model != "constant";
  c.fluid.domain_concentration = !s.fixed_concentration;
  c.fluid.velocity_z = s.fluid_velocity_z;
  c.fixed_concentration = s.fixed_concentration;
  if (s.fluid_coupling == "column") {  // mu0 in the correlation; mu(C) of the paper's model plays no part
    c.fluid.coupling = physics::FluidCoupling::kColumn;
    c.fluid.krieger = false;
    c.fluid.column = {.correlation = s.drag_correlation == "di-felice" ? physics::DragCorrelation::kDiFelice
                                                                        : physics::DragCorrelation::kBeetstra,
                      .slab_height = s.slab_height,
                      .viscosity = s.viscosity,
                      .fluid_density = s.fluid_density};
  }

  c.piston.mode = s.piston_mode == "darcy"     ? walls::PistonMode::kDarcy
                  : s.piston_mode == "massive" ? walls::PistonMode::kMassive
                                               : walls::PistonMode::kNone;
  c.piston.pressure = s.piston_pressure;
  c.piston.outlet_pressure = s.outlet_pressure;
  c.piston.filter_resistance = s.filter_resistance;
  c.piston.mass = s.piston_mass;
  c.piston.start = s.piston_start;
  c.piston.cake_interval = s.cake_interval;
  c.piston.switch_band = s.switch_band > 0;
  c.piston.ramp = s.piston_ramp;  // from 0 at t = 0 (a stage sets where its ramp starts)

  c.g = s.g;
  c.tilt = s.tilt;
  c.exact_drag = s.exact_drag;
  c.switch_band = s.switch_band;
  c.regularized_friction = s.friction_model == "regularized";
  c.regularization_velocity = s.regularization_velocity;
  c.friction_cap = s.friction_cap == "net"        ? physics::FrictionCap::kNet
                   : s.friction_cap == "thornton" ? physics::FrictionCap::kThornton
                                                  : physics::FrictionCap::kElastic;
  c.rotation = s.rotation;
  c.rolling_model = s.rolling_model == "cdt" ? physics::RollingModel::kCdt : physics::RollingModel::kEpsd;
  c.rolling_damping = s.rolling_damping;
  c.skin = s.skin;
  c.dt.adaptive = s.dt_mode != "fixed";
  c.dt.paper = s.dt_mode == "paper";
  c.dt.paper_factor = s.paper_factor;
  c.dt.fixed = s.dt_value;
  c.dt.collision_fraction = s.collision_fraction;
  c.dt.stiffness_fraction = s.stiffness_fraction;
  c.dt.drag_fraction = s.drag_fraction;
  c.dt.max_growth = s.max_growth;
  return c;
}

}  // namespace sedem
