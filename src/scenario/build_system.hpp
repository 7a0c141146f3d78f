// From a validated Scenario to the engine: its mode strings become enums and its sections the configuration structs
// of the models (integrate/system.hpp), so that nothing below scenario/ sees a Scenario or a mode string.
#pragma once
#include "core/particles.hpp"
#include "integrate/system.hpp"
#include "scenario/scenario.hpp"

namespace sedem {

SystemConfig system_config(const Scenario& scenario);

// The System of the scenario with these particles (from build_particles, a file or a checkpoint).
inline System build_system(const Scenario& scenario, Particles particles) {
  return System(system_config(scenario), std::move(particles));
}

}  // namespace sedem
