// `sedem sweep`: the steps in order (the definition and every member validated, the sweep directory, the members
// `jobs` at a time as child processes, the aggregates); sweep_*.cpp hold the parts (see sweep_internal.hpp).
#include "app/sweep.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <deque>
#include <map>
#include <thread>

#include <fmt/format.h>

#include "app/run_dir.hpp"
#include "app/runner.hpp"
#include "app/sweep_internal.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "parallel/team.hpp"

namespace sedem::app {
namespace {

using namespace sweep_detail;

std::string plural(std::size_t n, std::string_view word) { return fmt::format("{} {}{}", n, word, n == 1 ? "" : "s"); }

enum class Action { skip, resume, start };

}  // namespace

fs::path self_executable(const char* argv0) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && !exe.empty()) return exe;
  const fs::path given = argv0 ? fs::path(argv0) : fs::path("sedem");
  return given.has_parent_path() ? fs::absolute(given) : given;
}

int run_sweep(const SweepOptions& o) {
  const auto sweep_start = std::chrono::steady_clock::now();
  // 1. The definition and every member's scenario, validated before anything is written.
  const std::vector<Parameter> params = parse_parameters(o.sets);
  const std::vector<std::int64_t> seeds = sweep_seeds(o);
  if (o.jobs < 1) throw InputError(fmt::format("--jobs {}: expected an integer >= 1", o.jobs));
  if (o.threads_per_job < 0)
    throw InputError(fmt::format("--threads-per-job {}: expected an integer >= 1", o.threads_per_job));
  if (o.output_dir.empty()) throw InputError("sweep: no --output DIR given: expected the sweep directory");
  std::error_code ec;
  if (!fs::is_regular_file(o.scenario_file, ec))
    throw InputError(fmt::format("{}: cannot read the scenario file: no such file", o.scenario_file.string()));
  const fs::path scenario = fs::weakly_canonical(fs::absolute(o.scenario_file));
  const std::vector<Member> members = enumerate_members(params, seeds);
  const std::size_t point_count = members.size() / seeds.size();
  validate_members(scenario, params, members);
  const Json definition = make_definition(scenario, read_text(scenario), params, seeds);
  const fs::path dir = fs::absolute(o.output_dir);
  const DirPlan plan = check_sweep_dir(dir, definition, o.force);
  // A member still held by another process (an earlier sweep's member left running, a run by hand) is never
  // removed, restarted or continued beside it: the sweep is refused before anything is written.
  for (const Member& m : members) {
    std::string holder;
    if (lock_held(dir / m.dir, &holder))
      throw InputError(
          fmt::format("sweep: member {} ({}) is being written by another sedem process{}; wait for it "
                      "to end or stop it, then run the sweep again",
                      (dir / m.dir).string(), m.label, holder.empty() ? "" : " (pid " + holder + ")"));
  }

  // 2. The sweep directory: sweep.json first, so that an interrupted sweep is recognised and resumed.
  if (plan.remove_old) fs::remove_all(dir);
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeError(fmt::format("cannot create the sweep directory {}: {}", dir.string(), ec.message()));
  if (!plan.resume) {
    Json j;
    j["sedem_version"] = SEDEM_VERSION;
    j["definition"] = definition;
    Json list = Json::array();
    for (const Member& m : members) {
      Json parameters = Json::object();
      for (std::size_t k = 0; k < params.size(); ++k) parameters[params[k].key] = m.values[k];
      list.push_back(Json{{"dir", m.dir.generic_string()}, {"seed", m.seed}, {"parameters", parameters}});
    }
    j["members"] = list;
    io::write_file_atomic(dir / kDefinitionFile, j.dump(2) + "\n");
  }

  // 3. What each member needs: a resumed sweep skips finished members and continues checkpointed ones.
  std::vector<Action> actions(members.size(), Action::start);
  std::size_t to_skip = 0, to_resume = 0;
  if (plan.resume)
    for (std::size_t i = 0; i < members.size(); ++i) {
      if (fs::exists(dir / members[i].dir / "summary.json")) {
        actions[i] = Action::skip;
        ++to_skip;
      } else if (fs::exists(dir / members[i].dir / "checkpoint.h5")) {
        actions[i] = Action::resume;
        ++to_resume;
      }
    }
  const std::size_t to_run = members.size() - to_skip;
  const int jobs = static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(o.jobs, to_run)));
  const int threads = o.threads_per_job > 0 ? o.threads_per_job : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / jobs);
  fmt::print(stderr, "sweep: {} ({} x {}), {} x {}\n", plural(members.size(), "member"), plural(point_count, "point"),
             plural(seeds.size(), "seed"), plural(static_cast<std::size_t>(jobs), "job"),
             plural(static_cast<std::size_t>(threads), "thread"));
  if (plan.resume)
    fmt::print(stderr, "sweep: resuming {}: {} finished (skipped), {} to continue from a checkpoint, {} to start\n",
               dir.string(), to_skip, to_resume, to_run - to_resume);

  // 4. The members, `jobs` at a time, as child processes of this binary.
  std::map<std::size_t, std::vector<std::pair<std::string, double>>> finished;
  std::vector<std::string> failures;
  const std::size_t total = members.size();
  auto log_of = [&](const Member& m) { return dir / (m.dir.generic_string() + ".log"); };
  auto finish_member = [&](std::size_t i) -> bool {  // reads summary.json; false if it cannot be read
    try {
      finished[i] = summary_numbers(Json::parse(read_text(dir / members[i].dir / "summary.json")));
      return true;
    } catch (const Json::exception& e) {
      failures.push_back(fmt::format("member {}/{} ({}): {}: cannot be read: {}", i + 1, total, members[i].label,
                                     (dir / members[i].dir / "summary.json").string(), e.what()));
      fmt::print(stderr, "sweep: {}\n", failures.back());
      return false;
    }
  };
  std::deque<std::pair<std::size_t, Action>> queue;
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (actions[i] == Action::skip) {
      fmt::print(stderr, "sweep: member {}/{} skipped (finished before): {}\n", i + 1, total, members[i].label);
      finish_member(i);
    } else {
      queue.emplace_back(i, actions[i]);
    }
  }
  struct Job {
    std::size_t member;
    Action action;
    std::chrono::steady_clock::time_point start;
  };
  std::map<pid_t, Job> running;
  std::size_t ran = 0;
  const StopSignals signals;
  int forwarded = 0;
  auto launch = [&](std::size_t i, Action action) {
    const Member& m = members[i];
    const fs::path member_dir = dir / m.dir, log = log_of(m);
    std::vector<std::string> args;
    if (action == Action::resume) {
      args = {"resume", member_dir.string()};
    } else {
      args = {"run", scenario.string()};
      for (const auto& s : member_sets(params, m)) args.insert(args.end(), {"--set", s});
      args.insert(args.end(), {"--output", member_dir.string(), "--force"});
    }
    args.insert(args.end(), {"--threads", std::to_string(threads), "--quiet"});
    fmt::print(stderr, "sweep: member {}/{} {}: {}\n", i + 1, total,
               action == Action::resume ? "continued from its checkpoint" : "started", m.label);
    try {
      fs::create_directories(log.parent_path());
      running[spawn(o.executable, args, log)] = Job{i, action, std::chrono::steady_clock::now()};
    } catch (const std::exception& e) {
      failures.push_back(
          fmt::format("member {}/{} ({}): {}: {}", i + 1, total, m.label, member_dir.string(), e.what()));
      fmt::print(stderr, "sweep: {}\n", failures.back());
    }
  };
  while (!queue.empty() || !running.empty()) {
    while (g_sweep_signal == 0 && !queue.empty() && running.size() < static_cast<std::size_t>(jobs)) {
      const auto [i, action] = queue.front();
      queue.pop_front();
      launch(i, action);
    }
    if (running.empty()) break;
    // Polling keeps the signal check free of races with the wait (at most 50 ms late for a member).
    int wstatus = 0;
    const pid_t pid = waitpid(-1, &wstatus, WNOHANG);
    if (pid <= 0) {
      if (g_sweep_signal != 0 && forwarded != g_sweep_signal) {
        forwarded = g_sweep_signal;
        for (const auto& [child, job] : running) ::kill(child, forwarded);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const Job job = it->second;
    running.erase(it);
    const Member& m = members[job.member];
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - job.start).count();
    if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0) {
      ++ran;
      fmt::print(stderr, "sweep: member {}/{} finished in {:.1f} s: {}\n", job.member + 1, total, wall, m.label);
      std::error_code size_ec;  // an empty log (a quiet run without warnings) is not kept
      if (finish_member(job.member) && fs::file_size(log_of(m), size_ec) == 0 && !size_ec)
        fs::remove(log_of(m), size_ec);
      continue;
    }
    // A checkpoint that resume refuses (the run ended but its summary was never written) is started afresh.
    if (job.action == Action::resume && WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 2 && g_sweep_signal == 0) {
      fmt::print(stderr, "sweep: member {}/{}: its checkpoint cannot be continued (see {}); starting it again\n",
                 job.member + 1, total, log_of(m).string());
      queue.emplace_front(job.member, Action::start);
      continue;
    }
    // Stopping: a member exits with kInterruptedStatus after its checkpoint, or dies of a second copy of the signal
    // (the terminal's and ours) once it has restored the default handler; its last complete checkpoint is kept.
    const bool stopped = (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == kInterruptedStatus) ||
                         (WIFSIGNALED(wstatus) &&
                          (WTERMSIG(wstatus) == SIGINT || WTERMSIG(wstatus) == SIGTERM || WTERMSIG(wstatus) == SIGHUP));
    if (g_sweep_signal != 0 && stopped) {
      fmt::print(stderr, "sweep: member {}/{} interrupted after {:.1f} s (its last checkpoint is kept): {}\n",
                 job.member + 1, total, wall, m.label);
      continue;
    }
    failures.push_back(fmt::format("member {}/{} ({}) failed after {:.1f} s with {}: {} (log {})", job.member + 1,
                                   total, m.label, wall, describe_status(wstatus), (dir / m.dir).string(),
                                   log_of(m).string()));
    fmt::print(stderr, "sweep: {}\n{}", failures.back(), log_tail(log_of(m), 8));
  }

  // 5. The aggregates, over the finished members (also those skipped).
  write_aggregates(dir, params, members, finished, point_count);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - sweep_start).count();
  fmt::print(stderr, "sweep: {:.1f} s: {} finished ({} run now, {} skipped), {} failed, {} not run; {} and {}\n", wall,
             finished.size(), ran, to_skip, failures.size(), total - finished.size() - failures.size(),
             (dir / "sweep.csv").string(), (dir / "ensemble.csv").string());
  if (g_sweep_signal != 0) {
    fmt::print(stderr, "sweep: {}: run the same command again to continue the sweep\n",
               g_sweep_signal == SIGINT   ? "interrupted"
               : g_sweep_signal == SIGHUP ? "hung up"
                                          : "terminated");
    return kInterruptedStatus;
  }
  if (!failures.empty()) {
    fmt::print(stderr, "sweep: {} failed:\n", plural(failures.size(), "member"));
    for (const auto& f : failures) fmt::print(stderr, "  {}\n", f);
    return 1;
  }
  return 0;
}

}  // namespace sedem::app
