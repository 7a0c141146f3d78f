// The app's side of checkpoints: the record written from a System and the run's progress, the System rebuilt from
// one on resume, and the resolved scenario a run directory holds.
#pragma once
#include <filesystem>
#include <string>

#include "integrate/system.hpp"
#include "io/checkpoint.hpp"
#include "scenario/scenario.hpp"

namespace sedem::app {

// The scenario as run into `dir` (its [run] output set to dir), as TOML.
std::string resolved_toml(const Scenario& scenario, const std::filesystem::path& dir);

// Writes dir/scenario.resolved.toml.
void write_resolved_scenario(const Scenario& scenario, const std::filesystem::path& dir);

// Writes dir/checkpoint.h5: the resolved scenario, the run loop's progress and the system's state.
void write_checkpoint(const std::filesystem::path& dir, const Scenario& scenario, const io::RunProgress& progress,
                      const System& sys);

// The particles of a saved state by slot (positions, radii, ids, species), as a System is built from them.
Particles particles_of(const State& state);

// The system of `scenario` with the particles and the whole evolving state of the checkpoint.
System restore_system(const Scenario& scenario, const io::Checkpoint& checkpoint);

}  // namespace sedem::app
