// Test helper: start the sedem binary with its stdout and stderr in a log file, and wait for it.
#pragma once
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

extern char** environ;

namespace sedem::test {

enum class Log { kTruncate, kAppend };

// Starts the program all[0] (a path) with arguments all[1..] and stdout and stderr in `log`; returns the pid.
inline pid_t start_program(std::vector<std::string> all, const std::filesystem::path& log, Log mode = Log::kTruncate) {
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(),
                                   O_WRONLY | O_CREAT | (mode == Log::kAppend ? O_APPEND : O_TRUNC), 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

// Starts `sedem args...` (SEDEM_BINARY) with stdout and stderr in `log`; returns the pid.
inline pid_t start(const std::vector<std::string>& args, const std::filesystem::path& log, Log mode = Log::kTruncate) {
  std::vector<std::string> all{SEDEM_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  return start_program(std::move(all), log, mode);
}

// Exit status of pid, or 128 + the signal that ended it.
inline int wait_status(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Kills the run `pid` writing `dir` with SIGKILL and waits for it. Returns whether it has to be resumed: false when
// it ended before the kill landed, or was killed after its last output (summary.json, written last) and before it
// exited: a finished run, which `sedem resume` rightly refuses.
inline bool kill_nine(pid_t pid, const std::filesystem::path& dir) {
  ::kill(pid, SIGKILL);
  const int status = wait_status(pid);
  if (status == 0) return false;
  EXPECT_EQ(status, 128 + SIGKILL);
  return !std::filesystem::exists(dir / "summary.json");
}

// Exit status of pid as wait_status gives it, or -1 when it has not ended within `seconds` (it is then killed).
inline int wait_status_for(pid_t pid, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

// Starts `sedem args...` in the working directory `cwd`, stdout and stderr in `log`; returns the pid.
inline pid_t start_in(const std::filesystem::path& cwd, const std::vector<std::string>& args,
                      const std::filesystem::path& log) {
  std::vector<std::string> all{SEDEM_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || ::dup2(fd, 1) < 0 || ::dup2(fd, 2) < 0 || ::chdir(cwd.c_str()) != 0) _exit(127);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// Polls until `done()` or `seconds` have passed; returns done().
template <class Done>
bool wait_until(Done done, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return done();
}

}  // namespace sedem::test
