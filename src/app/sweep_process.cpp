// Member execution: the members as child `sedem run` / `sedem resume` processes (fork and exec, output to a log,
// SIGTERM to the member when the sweep dies), their exit status in words and the tail of a failed member's log, and
// the SIGINT/SIGTERM/SIGHUP flag of the pool.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>

#include <fmt/format.h>

#include "app/sweep_internal.hpp"
#include "core/error.hpp"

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
  sigaction(SIGHUP, &sa, &old_hup_);
}
StopSignals::~StopSignals() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
  sigaction(SIGHUP, &old_hup_, nullptr);
}

pid_t spawn(const fs::path& exe, const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all{exe.string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  // The child reports a failed exec through a close-on-exec pipe (read end here: EOF means the exec succeeded).
  int report[2];
  if (::pipe2(report, O_CLOEXEC) != 0)
    throw RuntimeError(fmt::format("cannot start {}: {}", exe.string(), std::strerror(errno)));
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(report[0]);
    ::close(report[1]);
    throw RuntimeError(fmt::format("cannot start {}: {}", exe.string(), std::strerror(err)));
  }
  if (pid == 0) {  // only async-signal-safe calls until exec
    ::close(report[0]);
    // Should the sweep die (even by SIGKILL), the member gets SIGTERM: it writes its checkpoint and ends, so no
    // orphan goes on writing. It is kept across exec; a sweep already gone is caught by the getppid() test.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(3);
    int err = 0;
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0 || ::dup2(fd, 1) < 0 || ::dup2(fd, 2) < 0) {
      err = errno;
    } else {
      ::execv(exe.c_str(), argv.data());
      err = errno;
    }
    [[maybe_unused]] const ssize_t n = ::write(report[1], &err, sizeof err);
    ::_exit(127);
  }
  ::close(report[1]);
  int err = 0;
  ssize_t n;
  while ((n = ::read(report[0], &err, sizeof err)) < 0 && errno == EINTR) {
  }
  ::close(report[0]);
  if (n == static_cast<ssize_t>(sizeof err)) {
    ::waitpid(pid, nullptr, 0);
    throw RuntimeError(fmt::format("cannot start {}: {}", exe.string(), std::strerror(err)));
  }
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
