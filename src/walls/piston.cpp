// The piston's motion (massless Darcy law, semi-implicit in the contact force, or a massive piston), its contacts'
// dead band, and the cake update (h_L from the §10 sediment height, phi_L from exact volumes, R_tot).
#include "walls/piston.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "analysis/diagnostics.hpp"
#include "core/error.hpp"
#include "physics/body/drag.hpp"

namespace sedem::walls {

Piston::Piston(const PistonConfig& config, const Box& box, double sauter_radius, double min_restitution)
    : config_(config),
      width_(box.width),
      area_(box.width * box.width),
      sauter_radius_(sauter_radius),
      min_restitution_(min_restitution) {}

PistonState Piston::initial_state() const {
  PistonState ps;
  ps.position = present() ? config_.start : std::numeric_limits<double>::infinity();
  return ps;
}

double Piston::cake_permeability(double porosity) const {
  return physics::kozeny_carman(sauter_radius_, std::clamp(porosity, 1e-6, 1.0 - 1e-12));
}

void Piston::update_cake(PistonState& ps, const Particles& p, double max_radius, int species, std::int64_t step) const {
  // h_L is the sediment height of §10 (C(z) >= 0.3 on slabs of one largest diameter) below the piston.
  const double width = width_;
  const double bin = 2 * max_radius;
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.z[i] + p.radius[i]);
  top = std::min(top, ps.position);
  double h = 0;
  if (bin > 0 && top > 0) {
    const auto bins = static_cast<std::size_t>(std::ceil(top / bin)) + 1;  // a slab above the top: C < C* there
    h = analysis::sediment_height(
        analysis::concentration_profile(p, width, bin, std::max<std::size_t>(1, bins), species), 0.3);
  }
  ps.cake_height = h;
  ps.resistance = config_.filter_resistance;
  ps.cake_porosity = 0;
  if (h > 0 && h >= bin) {  // the cake term is omitted while h_L < 2 r_max
    const double solids = analysis::solid_volume(p, {0, width, 0, width, 0, h}, true);
    ps.cake_porosity = 1 - solids / (area_ * h);
    ps.resistance += h / cake_permeability(ps.cake_porosity);
  }
  ps.cake_step = step;
}

void Piston::move(PistonState& ps, double dt, double time, double mu0, const PistonLoad& drifted_load) {
  if (!(ps.resistance > 0))
    throw RuntimeError(
        fmt::format("piston at t = {:g} s: total resistance R_tot = {:g} (no cake and R_m = 0); the "
                    "piston speed is unbounded",
                    time, ps.resistance));
  const double area = area_;
  const double damping = mu0 * ps.resistance * area;  // liquid drag on the piston [N s/m]
  if (config_.mode == PistonMode::kMassive) {
    // M dv/dt = -S (P_press - P0) + F_part - mu0 R_tot S v, damping implicit.
    // The column coupling adds its pressure difference A + B v_p: B v_p is in R_tot, A here (0 under the paper's model).
    const double drive = -area * (pressure(time) - config_.outlet_pressure - ps.column_pressure) + ps.particle_force;
    ps.velocity = (ps.velocity + dt * drive / config_.mass) / (1 + dt * damping / config_.mass);
    ps.position += dt * ps.velocity;
  } else {
    // Massless quasi-static Darcy law, semi-implicit in the contact force: unconditionally stable (§8). The contact
    // force and stiffness are those at the particles' new positions (after the drift): with the forces of the
    // step's start the piston would answer one step late, and that lag sustains a period-2 oscillation of the
    // piston against the top particles.
    ps.particle_force = drifted_load.force;
    ps.stiffness = drifted_load.stiffness;
    const double dp = pressure(time) - config_.outlet_pressure - ps.particle_force / area - ps.column_pressure;
    const double dz = -dt * area * dp / (damping + dt * ps.stiffness);
    ps.position += dz;
    ps.velocity = dz / dt;
  }
  // The piston contacts switch L/U together (they share the piston's motion): that changes F_part by up to
  // (1 - B) F_part, to which the piston replies with the speed (1 - B) F_part / (k_p dt + mu0 R_tot S). The reply
  // reverses the overlap rate of every piston contact and switches them back: a period-2 chatter like E12's. Their
  // dead band is therefore at least twice that speed.
  band_ = config_.switch_band ? 2 * (1 - min_restitution_) * std::abs(ps.particle_force) / (dt * ps.stiffness + damping)
                              : 0.0;
}

}  // namespace sedem::walls
