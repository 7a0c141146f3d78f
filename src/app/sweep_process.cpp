// Member execution: the members as child `sedem run` / `sedem resume` processes (posix_spawn, output to a log),
// their exit status in words and the tail of a failed member's log, and the SIGINT/SIGTERM flag of the pool.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <sstream>

#include <fmt/format.h>

#include "app/sweep_internal.hpp"
#include "core/error.hpp"

extern char** environ;

namespace sedem::app::sweep_detail {

volatile std::sig_atomic_t g_sweep_signal = 0;

namespace {
extern "C" void on_sweep_signal(int sig) { g_sweep_signal = sig; }
}  // namespace

StopSignals::StopSignals() {
  g_sweep_signal = 0;
  struct sigaction sa {};
  sa.sa_handler = on_sweep_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
}
StopSignals::~StopSignals() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

pid_t spawn(const fs::path& exe, const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all{exe.string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw RuntimeError(fmt::format("cannot start {}: {}", exe.string(), std::strerror(rc)));
  return pid;
}

std::string describe_status(int wstatus) {
  if (WIFEXITED(wstatus)) {
    const int code = WEXITSTATUS(wstatus);
    const char* meaning = code == 1   ? " (a fault during the run)"
                          : code == 2 ? " (bad input or a refused output directory)"
                          : code == 3 ? " (interrupted; checkpoint kept)"
                                      : "";
    return fmt::format("exit status {}{}", code, meaning);
  }
  if (WIFSIGNALED(wstatus))
    return fmt::format("killed by signal {} ({})", WTERMSIG(wstatus), strsignal(WTERMSIG(wstatus)));
  return fmt::format("wait status {}", wstatus);
}

std::string log_tail(const fs::path& log, std::size_t lines) {
  const std::string text = read_text(log);
  std::vector<std::string> all;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) all.push_back(line);
  std::string out;
  for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i) out += "    " + all[i] + "\n";
  return out;
}

}  // namespace sedem::app::sweep_detail
