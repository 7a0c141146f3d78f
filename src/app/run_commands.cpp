// The entry points `sedem run` and `sedem resume`: the output directory (normalised path, guard, lock), the
// checkpoint's checks on resume (--until, a finished run, the resolved scenario), then the run itself.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "app/check.hpp"
#include "app/checkpointing.hpp"
#include "app/outputs.hpp"
#include "app/ranks_run.hpp"
#include "app/run_dir.hpp"
#include "app/runner.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "parallel/team.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

namespace sedem::app {
namespace fs = std::filesystem;
namespace {

std::string read_text(const fs::path& path) {
  std::string text;
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    char buffer[1 << 14];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, f)) > 0;) text.append(buffer, n);
    std::fclose(f);
  }
  return text;
}

// On resume: dir/scenario.resolved.toml is compared with the checkpoint's copy, which is what runs: restored from it
// when deleted; when it differs (edited, or left by an interrupted `resume --until`), kept as
// scenario.resolved.toml.edited with a warning and restored.
void check_resolved_scenario(const fs::path& dir, const std::string& checkpoint_copy) {
  const fs::path file = dir / "scenario.resolved.toml";
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    fmt::print(stderr, "sedem: warning: {} was missing; restored from the checkpoint's copy\n", file.string());
  } else if (read_text(file) != checkpoint_copy) {
    fs::path kept = file;
    kept += ".edited";
    fs::rename(file, kept, ec);
    fmt::print(stderr,
               "sedem: warning: {} differs from the copy in checkpoint.h5 (edited, or left by an interrupted "
               "`resume --until`); the checkpoint's scenario is what runs, and the file is {}\n",
               file.string(), ec ? "replaced by it" : "kept as " + kept.filename().string() + " and replaced by it");
  } else {
    return;
  }
  io::write_file_atomic(file, checkpoint_copy);
}

// `run --from DIR`: the checkpoint of DIR (finished or not), checked against the new scenario: the same box, species
// that exist, a piston that starts above the particles. Every problem in one InputError; nothing is written.
io::Checkpoint start_state(const Scenario& s, const fs::path& given) {
  const fs::path dir = run_directory(given, "--from");
  const fs::path file = dir / "checkpoint.h5";
  if (!fs::exists(file))
    throw InputError(
        fmt::format("--from {}: no checkpoint.h5 there; expected the directory of a run sedem wrote "
                    "(finished or interrupted)",
                    given.string()));
  io::Checkpoint c = io::read_checkpoint(file);
  const Scenario old = load_scenario_string(c.scenario_toml, (dir / "scenario.resolved.toml").string()).scenario;
  const Particles& p = c.system.particles;
  std::vector<std::string> problems;
  if (old.width != s.width)
    problems.push_back(
        fmt::format("{}: [domain] width = {:g} m: the run in {} has a box of width {:g} m; expected "
                    "the same box to start from its particles",
                    location(s, "domain.width"), s.width, given.string(), old.width));
  if (old.lateral != s.lateral)
    problems.push_back(fmt::format("{}: [domain] lateral = \"{}\": the run in {} has \"{}\"; expected the same box",
                                   location(s, "domain.lateral"), s.lateral, given.string(), old.lateral));
  if (old.rotation != s.rotation)
    problems.push_back(fmt::format(
        "{}: [contact] rotation = {}: the run in {} has rotation = {}; expected the same "
        "(its state {} spins)",
        location(s, "contact.rotation"), s.rotation, given.string(), old.rotation, old.rotation ? "has" : "has no"));
  const std::int32_t species = static_cast<std::int32_t>(std::max<std::size_t>(1, s.species.size()));
  std::int32_t largest = 0;
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    largest = std::max(largest, p.species[i]);
    top = std::max(top, p.z[i] + p.radius[i]);
  }
  if (largest >= species)
    problems.push_back(
        fmt::format("{}: [[species]]: {} species; the particles of {} use species 0..{}: expected at "
                    "least {} [[species]] tables (their materials apply by index)",
                    s.source_file, species, given.string(), largest, largest + 1));
  if (s.piston_mode != "none" && s.piston_start < top)
    problems.push_back(
        fmt::format("{}: [piston] start_height = {:g} m: below the top of the particles of {} ({:g} "
                    "m); expected a height of at least {:g} m",
                    location(s, "piston.start_height"), s.piston_start, given.string(), top, top));
  if (!problems.empty()) throw InputError(problems);
  // A finished run's checkpoint holds the state before its last step (run_loop.cpp): take that step, so that the new
  // run starts from the final state, bit for bit.
  if (c.system.time < old.duration && c.system.time + c.system.dt >= old.duration) {
    System last = restore_system(old, c);
    last.step_to(old.duration);
    c.system = last.state();
  }
  return c;
}

// A run over ranks (MPI processes or --ranks threads) takes one of them and no feed.
void check_ranks(const Scenario& scenario, const RunOptions& options) {
  if (options.ranks > 1 && distributed())
    throw InputError(
        fmt::format("--ranks {}: this run already has {} MPI ranks; split it either with mpirun -np or "
                    "with --ranks",
                    options.ranks, mpi_ranks()));
  if (options.ranks > 1 && options.threads > 1)
    throw InputError(
        fmt::format("--ranks {} --threads {}: each rank steps on one thread of its own; leave --threads "
                    "out (or give 1)",
                    options.ranks, options.threads));
  if ((distributed() || options.ranks > 1) && (scenario.feed_rate > 0 || scenario.feed_filtration))
    throw InputError(
        fmt::format("{}: [feed]: a feed adds particles during the run, which a run over ranks (mpirun "
                    "or --ranks) cannot take yet; run it on one rank (and use --threads)",
                    location(scenario, scenario.feed_filtration ? "feed.filtration" : "feed.rate")));
}

}  // namespace

int run_scenario(const Scenario& scenario, const RunOptions& options) {
  const fs::path dir = options.output_dir.empty() ? run_directory(scenario.output, "[run] output")
                                                  : run_directory(options.output_dir, "--output");
  const bool root = is_root();                 // in a distributed run only rank 0 touches the output directory
  if (root) check_output(dir, options.force);  // refused early, before the particles are placed
  check_ranks(scenario, options);
  if (options.threads > 0) parallel::set_threads(options.threads);
  std::string dense_report;
  std::optional<io::Checkpoint> from;
  if (!options.from.empty()) from = start_state(scenario, options.from);  // may throw InputError, likewise
  // may throw InputError: nothing written or removed yet
  Particles initial = from ? particles_of(from->system) : build_particles(scenario, &dense_report);
  tracked_slots(scenario, initial);                           // likewise
  report_sanity(scenario, initial, root ? stderr : nullptr);  // likewise (impossible input); warnings once
  if (root && !dense_report.empty() && !options.quiet) fmt::print(stderr, "sedem: {}\n", dense_report);
  const bool drawn = !from && (scenario.insertion_mode == "random" || scenario.insertion_mode == "dense");
  const std::string sizes = drawn ? size_distribution_csv(scenario, initial) : std::string();
  System system = build_system(scenario, std::move(initial));  // likewise (e.g. a piston without any resistance)
  if (from) {
    system.continue_from(from->system);
    if (root && !options.quiet)
      fmt::print(stderr,
                 "sedem: starting from the state of {} at its t = {:.6g} s (positions, velocities, contact "
                 "history); this run's clock starts at 0\n",
                 options.from.string(), from->system.time);
  }
  if (!root) return run_system(scenario, dir, options, std::move(system), nullptr);
  const DirLock lock(dir);                                      // held to the end; a second writer gets exit 2
  if (check_output(dir, options.force)) remove_run_files(dir);  // checked again under the lock
  std::error_code ec;
  fs::create_directories(dir / "snapshots", ec);
  if (ec) throw RuntimeError(fmt::format("cannot create output directory {}: {}", dir.string(), ec.message()));
  write_resolved_scenario(scenario, dir);  // also proves it is writable
  if (drawn) io::write_file_atomic(dir / "size_distribution.csv", sizes);
  return run_system(scenario, dir, options, std::move(system), nullptr);
}

int resume_run(const fs::path& given, std::optional<double> until, const RunOptions& options) {
  const fs::path dir = run_directory(given, "resume DIR");
  const fs::path file = dir / "checkpoint.h5";
  auto no_checkpoint = [&] {
    return InputError(fmt::format("{}: no checkpoint.h5 here; `sedem resume` continues a run that `sedem run` started",
                                  given.string()));
  };
  if (!fs::is_directory(dir)) throw no_checkpoint();
  std::optional<DirLock> lock;
  if (is_root()) lock.emplace(dir);  // before anything is read or written: another writer is named first
  if (!fs::exists(file)) throw no_checkpoint();
  const io::Checkpoint c = io::read_checkpoint(file);
  Scenario scenario = load_scenario_string(c.scenario_toml, (dir / "scenario.resolved.toml").string()).scenario;
  if (until) {
    if (!std::isfinite(*until) || !(*until > c.system.time))
      throw InputError(fmt::format("--until {}: expected a finite time [s] after the checkpoint's t = {:.6g} s", *until,
                                   c.system.time));
    scenario.duration = *until;
  } else if (c.system.time + c.system.dt >= scenario.duration) {  // at or before the last step (run_loop.cpp)
    if (outputs_complete(dir))
      throw InputError(fmt::format("{}: the run is finished (t = {:.6g} s); pass --until T to extend it",
                                   given.string(), scenario.duration));
    if (is_root() && !options.quiet)
      fmt::print(stderr, "sedem: {}: the run is finished but its final outputs are incomplete; writing them\n",
                 dir.string());
  }
  check_ranks(scenario, options);
  if (options.threads > 0) parallel::set_threads(options.threads);
  System sys = restore_system(scenario, c);
  if (is_root()) {
    check_resolved_scenario(dir, c.scenario_toml);
    if (until) write_resolved_scenario(scenario, dir);  // the resolved scenario records the new duration
  }
  return run_system(scenario, dir, options, std::move(sys), &c.progress);
}

}  // namespace sedem::app
