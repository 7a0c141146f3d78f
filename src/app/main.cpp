// sedem command line: run, resume, sweep, check, soften, validate, plot, view, help. Exit status: 0 done, 1 a fault
// during the run, 2 bad input (nothing written), 3 stopped by SIGINT/SIGTERM/SIGHUP after writing a checkpoint.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <CLI/CLI.hpp>

#include <sedem_commit.hpp>  // SEDEM_COMMIT, generated at build time (cmake/commit_stamp.cmake)
#include "app/check.hpp"
#include "app/ranks_run.hpp"
#include "app/runner.hpp"
#include "app/soften.hpp"
#include "app/sweep.hpp"
#include "app/validate.hpp"
#include "core/edit_distance.hpp"
#include "core/error.hpp"
#include "scenario/loader.hpp"

namespace {

namespace fs = std::filesystem;

// The Python scripts (sedem_plot.py, sedem_view.py) are copied beside the binary at build time (build/python/).
fs::path python_script(const char* name) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (const fs::path& candidate :
       {exe.parent_path() / "python" / name, exe.parent_path().parent_path() / "python" / name})
    if (fs::exists(candidate)) return candidate;
  return {};
}

// Runs /usr/bin/python3 SCRIPT ARGS... (each argument single-quoted for the shell); its exit status.
int run_python(const char* command, const char* name, const std::vector<std::string>& args) {
  const fs::path script = python_script(name);
  if (script.empty()) {
    fmt::print(stderr, "sedem: {}: cannot find python/{} beside the sedem binary\n", command, name);
    return 1;
  }
  std::string cmd = "/usr/bin/python3 '" + script.string() + "'";
  for (const std::string& a : args) {
    std::string quoted;
    for (char c : a) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    cmd += " '" + quoted + "'";
  }
  const int rc = std::system(cmd.c_str());
  return rc == 0 ? 0 : (WIFEXITED(rc) ? WEXITSTATUS(rc) : 1);
}

constexpr int kMaxThreads = 1024;  // --threads beyond this is a typo, not a machine

// "unknown command 'rnu'; did you mean 'run'?" when the first argument is neither an option nor a command.
std::string unknown_command(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return {};
  const std::string word = argv[1];
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    names.push_back(sub->get_name());
  if (std::find(names.begin(), names.end(), word) != names.end()) return {};
  const auto best = std::min_element(names.begin(), names.end(), [&](const auto& a, const auto& b) {
    return sedem::edit_distance(word, a) < sedem::edit_distance(word, b);
  });
  if (best != names.end() && sedem::edit_distance(word, *best) <= 2)
    return fmt::format("unknown command '{}'; did you mean '{}'? (see sedem --help)", word, *best);
  return fmt::format("unknown command '{}'; expected one of {} (see sedem --help)", word, fmt::join(names, ", "));
}

// --seed-list a,b,c: every item a non-negative integer ("1,,2" is refused, not read as 1,2).
std::vector<std::int64_t> parse_seed_list(const std::string& text) {
  std::vector<std::int64_t> seeds;
  std::size_t start = 0, item = 1;
  for (;; ++item) {
    const std::size_t comma = text.find(',', start);
    const std::string part = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
    if (part.empty() || ec != std::errc{} || end != part.data() + part.size() || v < 0)
      throw sedem::InputError(
          fmt::format("--seed-list {}: item {} is {}; expected comma-separated integers >= 0, "
                      "e.g. 3,7,9",
                      text, item, part.empty() ? "empty" : "'" + part + "'"));
    seeds.push_back(v);
    if (comma == std::string::npos) return seeds;
    start = comma + 1;
  }
}

sedem::Scenario load(const std::string& file, const std::vector<std::string>& sets) {
  auto result = sedem::load_scenario(file, sets);
  for (const auto& w : result.warnings) fmt::print(stderr, "sedem: warning: {}\n", w);
  return std::move(result.scenario);
}

// --until T of `sedem resume`: empty when not given; InputError unless T is a finite number (resume_run checks
// that it lies after the checkpoint).
std::optional<double> parse_until(const CLI::App& resume, const std::string& text) {
  if (resume.count("--until") == 0) return std::nullopt;
  char* end = nullptr;
  const double t = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(t))
    throw sedem::InputError(fmt::format("--until {}: expected a finite time [s] after the checkpoint's time", text));
  return t;
}

// The command line of one process; rank and ranks > 1 under mpirun.
int sedem_main(int argc, char** argv, int rank, int ranks) {
  // A file-size limit (or a full quota) must surface as a write error that stops the run cleanly, not as a kill.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"sedem: discrete element simulation of suspension sedimentation and filter-cake consolidation"};
  app.set_version_flag("--version", fmt::format("sedem {} ({}, {})", SEDEM_VERSION, SEDEM_COMMIT, SEDEM_COMPILER));
  app.require_subcommand(1);

  std::string file;
  std::vector<std::string> sets;
  std::string output;
  int threads = 0, thread_ranks = 0;
  bool force = false, quiet = false, fixed_threads = false;
  constexpr const char* kFixedThreadsHelp =
      "use exactly --threads threads (default: up to --threads, as many as step fastest here, measured every few "
      "seconds; the results are the same bit for bit)";
  constexpr const char* kRanksHelp =
      "split the box over N ranks, each on a thread of its own with memory of its own (the decomposition of "
      "`mpirun -np N`, without MPI; the results are the same bit for bit); 1: one team of --threads threads; "
      "default: ranks for small systems (fewer than 4096 particles per thread), one team otherwise";

  auto* run = app.add_subcommand("run", "run a scenario file");
  run->add_option("file", file, "scenario file (TOML)")->required();
  run->add_option("--set", sets, "override a key, e.g. --set material.adhesion=100 (repeatable)");
  run->add_option("--output,-o", output, "output directory (default: [run] output)");
  run->add_option("--threads,-j", threads, "OpenMP threads (default: all cores)")->check(CLI::Range(0, kMaxThreads));
  run->add_flag("--fixed-threads", fixed_threads, kFixedThreadsHelp);
  run->add_option("--ranks", thread_ranks, kRanksHelp)->check(CLI::Range(1, kMaxThreads));
  run->add_flag("--force", force, "replace an existing run in the output directory");
  run->add_flag("--quiet,-q", quiet, "no progress line");
  std::string from;
  run->add_option("--from", from,
                  "start from the state of another run (DIR/checkpoint.h5: positions, velocities, contact history; "
                  "the box and the particles must agree), at t = 0 with this scenario's keys");
  double imbalance = 1.1;
  run->add_option("--imbalance", imbalance,
                  "MPI runs: rebalance the decomposition when max/mean particles per rank exceeds this (default 1.1)")
      ->check(CLI::Range(1.0, 1e9));

  std::string resume_dir;
  std::string until;
  auto* resume = app.add_subcommand("resume", "continue a run from its checkpoint (or extend a finished one)");
  resume->add_option("dir", resume_dir, "run directory holding checkpoint.h5")->required();
  resume->add_option("--until", until, "new end time [s] (default: the scenario's duration)");
  resume->add_option("--threads,-j", threads, "OpenMP threads (default: all cores)")->check(CLI::Range(0, kMaxThreads));
  resume->add_flag("--fixed-threads", fixed_threads, kFixedThreadsHelp);
  resume->add_option("--ranks", thread_ranks, kRanksHelp)->check(CLI::Range(1, kMaxThreads));
  resume->add_flag("--quiet,-q", quiet, "no progress line");
  resume->add_option("--imbalance", imbalance, "MPI runs: rebalance threshold (as for run)")
      ->check(CLI::Range(1.0, 1e9));

  sedem::app::SweepOptions sweep_options;
  auto* sweep = app.add_subcommand("sweep", "run a scenario over --set value lists x seeds and aggregate the results");
  sweep->add_option("file", sweep_options.scenario_file, "scenario file (TOML)")->required();
  sweep->add_option("--set", sweep_options.sets, "swept key and values, e.g. --set material.adhesion=0,100")
      ->allow_extra_args(false);
  auto* seeds =
      sweep->add_option("--seeds", sweep_options.seeds, "run seeds 1..N of every point")->check(CLI::PositiveNumber);
  std::string seed_list;
  sweep->add_option("--seed-list", seed_list, "run these seeds instead, e.g. 3,7,9")->excludes(seeds);
  sweep->add_option("--jobs", sweep_options.jobs, "members run at once (default 1)")->check(CLI::PositiveNumber);
  sweep
      ->add_option("--threads-per-job", sweep_options.threads_per_job,
                   "OpenMP threads per member (default: cores / jobs)")
      ->check(CLI::Range(1, kMaxThreads));
  sweep->add_option("--output,-o", sweep_options.output_dir, "sweep directory")->required();
  sweep->add_flag("--force", sweep_options.force, "replace a sweep of another definition; use a non-empty directory");

  auto* check = app.add_subcommand("check", "validate a scenario and print its characteristic numbers");
  check->add_option("file", file, "scenario file (TOML)")->required();
  check->add_option("--set", sets, "override a key (repeatable)");

  sedem::app::SoftenOptions soften_options;
  auto* soften = app.add_subcommand(
      "soften",
      "write a scenario at another Young's modulus with the rescalings the physics needs (K_ad, piston, "
      "fixed dt) and print its dimensionless groups before and after");
  soften->add_option("file", soften_options.file, "scenario file (TOML)")->required();
  soften->add_option("--modulus", soften_options.modulus, "the new Young's modulus E_soft [Pa]")->required();
  soften->add_option("--output,-o", soften_options.output,
                     "the softened scenario (default: FILE's stem + -E<E_soft>.toml beside FILE)");
  soften->add_flag("--force", soften_options.force, "replace an existing output file");

  auto* validate = app.add_subcommand("validate", "run the built-in physics checks and print a table");
  validate->add_option("--threads,-j", threads, "OpenMP threads")->check(CLI::Range(0, kMaxThreads));

  std::string plot_dir;
  auto* plot = app.add_subcommand("plot", "draw the figures of a run directory (matplotlib)");
  plot->add_option("dir", plot_dir, "run directory")->required();
  bool render = false;
  plot->add_flag("--render", render,
                 "also render the snapshots as shaded spheres in a slab (figures/render_*.png) and the series as "
                 "figures/movie.mp4 (ffmpeg)");
  std::string colour = "contacts";
  plot->add_option("--color", colour, "what colours the rendered spheres: contacts, pressure, stress or species")
      ->check(CLI::IsMember({"contacts", "pressure", "stress", "species"}));
  std::string slab = "0.25";
  plot->add_option("--slab", slab, "thickness of the rendered slab around y = W/2, a fraction of the width (0.25)");

  std::string view_dir, max_frames = "100";
  auto* view = app.add_subcommand("view", "write DIR/view.html: the snapshots in a browser (three.js, one file)");
  view->add_option("dir", view_dir, "run directory")->required();
  view->add_option("--max-frames", max_frames, "at most this many snapshots, evenly spread (default 100)");
  std::string three;
  view->add_option("--three", three, "three.module.min.js to embed (default: the one the build vendored from npm)");

  bool scenario_reference = false;
  auto* help = app.add_subcommand("help", "print this help");
  help->add_flag("--scenario", scenario_reference, "print the scenario file reference (markdown)");

  if (const std::string unknown = unknown_command(app, argc, argv); !unknown.empty()) {
    if (rank == 0) fmt::print(stderr, "sedem: error: {}\n", unknown);
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (rank != 0) return e.get_exit_code() == 0 ? 0 : 2;  // rank 0 prints it
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (ranks > 1 && !*run && !*resume) {
    if (rank == 0)
      fmt::print(stderr,
                 "sedem: error: only `sedem run` and `sedem resume` run over MPI ranks ({} were started); "
                 "start the other commands without mpirun\n",
                 ranks);
    return 2;
  }

  try {
    if (*help) {
      // The whole command list (app.help() would describe the selected subcommand, `help` itself).
      std::cout << (scenario_reference ? sedem::scenario_reference_markdown()
                                       : app.get_formatter()->make_help(&app, "sedem", CLI::AppFormatMode::Normal));
      return 0;
    }
    if (*run) {
      if (run->count("--output") > 0 && output.empty())
        throw sedem::InputError(
            "--output is empty: expected the directory for the run's outputs (write . to mean "
            "the current directory)");
      sedem::app::RunOptions options{output,    threads, force,         quiet || rank != 0,
                                     imbalance, from,    fixed_threads, thread_ranks};
      return sedem::app::run_scenario(load(file, sets), options);
    }
    if (*resume) {
      sedem::app::RunOptions options{resume_dir, threads, false,         quiet || rank != 0,
                                     imbalance,  {},      fixed_threads, thread_ranks};
      return sedem::app::resume_run(resume_dir, parse_until(*resume, until), options);
    }
    if (*sweep) {
      if (!seed_list.empty() || sweep->count("--seed-list")) sweep_options.seed_list = parse_seed_list(seed_list);
      sweep_options.executable = sedem::app::self_executable(argv[0]);
      return sedem::app::run_sweep(sweep_options);
    }
    if (*check) {
      sedem::app::print_check(load(file, sets));
      fmt::print("scenario is valid\n");
      return 0;
    }
    if (*soften) {
      if (soften->count("--output") > 0 && soften_options.output.empty())
        throw sedem::InputError("--output is empty: expected the path of the softened scenario file (NEW.toml)");
      return sedem::app::soften_scenario(soften_options);
    }
    if (*validate) return sedem::app::run_validation(threads, std::cout) ? 0 : 1;
    if (*plot) {
      std::vector<std::string> args = {plot_dir};
      if (render) args.insert(args.end(), {"--render", "--color", colour, "--slab", slab});
      return run_python("plot", "sedem_plot.py", args);
    }
    if (*view) {
      std::vector<std::string> args = {view_dir, "--max-frames", max_frames};
      if (!three.empty()) args.insert(args.end(), {"--three", three});
      return run_python("view", "sedem_view.py", args);
    }
  } catch (const sedem::InputError& e) {
    if (rank == 0)  // every rank reads the same input: one report
      for (const auto& m : e.messages()) fmt::print(stderr, "sedem: error: {}\n", m);
    return 2;
  } catch (const std::exception& e) {
    if (ranks > 1)
      fmt::print(stderr, "sedem: error (rank {} of {}): {}\n", rank, ranks, e.what());
    else
      fmt::print(stderr, "sedem: error: {}\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return sedem::app::run_processes(argc, argv, sedem_main); }
