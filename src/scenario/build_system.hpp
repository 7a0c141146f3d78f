// From a validated Scenario to the engine: its mode strings become enums and its sections the configuration structs
// of the models (integrate/system.hpp), so that nothing below scenario/ sees a Scenario or a mode string.
#pragma once
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "integrate/system.hpp"
#include "scenario/scenario.hpp"

namespace sedem {

SystemConfig system_config(const Scenario& scenario);

// The System of the scenario with these particles (from build_particles, a file or a checkpoint). The engine's
// input errors (a piston without any resistance) get the location of the key they name.
// settling_reference: the v_t of the dead band saved by a resumed run with a feed (0: from the particles).
inline System build_system(const Scenario& scenario, Particles particles, double settling_reference = 0) {
  try {
    SystemConfig config = system_config(scenario);
    config.settling_reference = settling_reference;
    return System(config, std::move(particles));
  } catch (const InputError& e) {
    std::vector<std::string> located;
    for (const std::string& m : e.messages())
      located.push_back(m.starts_with("[piston] filter_resistance")
                            ? location(scenario, "piston.filter_resistance") + ": " + m
                            : m);
    throw InputError(located);
  }
}

}  // namespace sedem
