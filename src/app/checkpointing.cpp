// Checkpoint assembly from the run's state and progress, and the System rebuilt from a checkpoint on resume.
#include "app/checkpointing.hpp"

#include <utility>

#include "app/stages.hpp"
#include "io/atomic_file.hpp"
#include "scenario/build_system.hpp"
#include "scenario/loader.hpp"

namespace sedem::app {
namespace fs = std::filesystem;

std::string resolved_toml(const Scenario& scenario, const fs::path& dir) {
  Scenario resolved = scenario;
  resolved.output = dir.string();  // where this run actually went
  return to_resolved_toml(resolved);
}

void write_resolved_scenario(const Scenario& scenario, const fs::path& dir) {
  io::write_file_atomic(dir / "scenario.resolved.toml", resolved_toml(scenario, dir));
}

void write_checkpoint(const fs::path& dir, const Scenario& scenario, const io::RunProgress& progress,
                      const System& sys) {
  // From the live arrays: no copy of the state.
  io::write_checkpoint(dir / "checkpoint.h5", resolved_toml(scenario, dir), progress, sys.live_state());
}

Particles particles_of(const State& state) {
  Particles p;
  p.resize(state.particles.size());
  p.x = state.particles.x;
  p.y = state.particles.y;
  p.z = state.particles.z;
  p.radius = state.particles.radius;
  p.id = state.particles.id;
  p.species = state.particles.species;
  return p;
}

System restore_system(const Scenario& scenario, const io::Checkpoint& c) {
  System sys = build_system(scenario, particles_of(c.system), c.progress.settling_reference);
  StagePlan(scenario, c.progress).resume_on(sys);  // the running stage's parameters, then its state
  sys.restore(c.system);
  return sys;
}

}  // namespace sedem::app
