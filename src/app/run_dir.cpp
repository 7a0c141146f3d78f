// The run directory's guard, lock and completeness: flock on dir/sedem.lock, sedem's own file names.
#include "app/run_dir.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "core/error.hpp"

namespace sedem::app {
namespace fs = std::filesystem;
namespace {

// Whether `name` (an entry of a run directory) is a file or folder that sedem writes there: its outputs, their
// temporary names (*.tmp, *.part), the checkpoint, the lock and the figures of `sedem plot`.
bool is_run_file(std::string name) {
  for (std::string_view suffix : {".tmp", ".part"})
    if (name.ends_with(suffix)) name.resize(name.size() - suffix.size());
  static constexpr std::array<std::string_view, 16> known = {"scenario.resolved.toml",
                                                             "scenario.resolved.toml.edited",
                                                             "checkpoint.h5",
                                                             "timeseries.csv",
                                                             "tracks.csv",
                                                             "particles_final.csv",
                                                             "size_distribution.csv",
                                                             "summary.json",
                                                             "snapshots.pvd",
                                                             "contacts.pvd",
                                                             "snapshots.h5part",
                                                             "view.html",
                                                             "snapshots",
                                                             "profiles",
                                                             "figures",
                                                             kLockFile};
  for (std::string_view k : known)
    if (name == k) return true;
  return false;
}

std::string read_holder(int fd) {
  char text[32] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  std::string pid = n > 0 ? std::string(text, static_cast<std::size_t>(n)) : std::string();
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid;
}

}  // namespace

fs::path run_directory(const fs::path& dir, const std::string& what) {
  if (dir.empty())
    throw InputError(
        fmt::format("{} is empty: expected the directory for the run's outputs (it is never the "
                    "current directory by default; write . to mean it)",
                    what));
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(dir), ec);
  if (ec) p = fs::absolute(dir).lexically_normal();
  return p;
}

bool check_output(const fs::path& dir, bool force) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return false;
  if (!fs::is_directory(dir)) throw InputError(fmt::format("--output {}: exists and is not a directory", dir.string()));
  std::vector<std::string> entries, foreign;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    entries.push_back(e.path().filename().string());
    if (!is_run_file(entries.back())) foreign.push_back(entries.back());
  }
  if (ec) throw InputError(fmt::format("--output {}: cannot list the directory: {}", dir.string(), ec.message()));
  if (entries.empty() || (entries.size() == 1 && entries[0] == kLockFile)) return false;
  if (!foreign.empty())
    throw InputError(
        fmt::format("--output {}: the directory holds files that are not a sedem run's (e.g. {}); "
                    "sedem never writes among them, not even with --force; choose another directory",
                    dir.string(), foreign.front()));
  if (!force)
    throw InputError(
        fmt::format("--output {}: holds a finished or partial run; pass --force to replace it", dir.string()));
  return true;
}

void remove_run_files(const fs::path& dir) {
  std::error_code ec;
  std::vector<fs::path> doomed;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name != kLockFile && is_run_file(name)) doomed.push_back(e.path());
  }
  for (const fs::path& p : doomed) {
    fs::remove_all(p, ec);
    if (ec) throw RuntimeError(fmt::format("cannot remove {} of the old run: {}", p.string(), ec.message()));
  }
}

bool outputs_complete(const fs::path& dir) {
  std::error_code ec;
  for (const char* f : {"summary.json", "particles_final.csv", "timeseries.csv", "tracks.csv"})
    if (!fs::is_regular_file(dir / f, ec)) return false;
  return true;
}

DirLock::DirLock(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeError(fmt::format("cannot create output directory {}: {}", dir.string(), ec.message()));
  const fs::path file = dir / kLockFile;
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd_ < 0) throw RuntimeError(fmt::format("cannot open the lock file {}: {}", file.string(), std::strerror(errno)));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const std::string holder = read_holder(fd_);
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw InputError(
          fmt::format("{}: another sedem process{} is writing this run directory (it holds {}); wait "
                      "for it to end or stop it, then try again",
                      dir.string(), holder.empty() ? "" : " (pid " + holder + ")", file.string()));
    throw RuntimeError(fmt::format("cannot lock {}: {}", file.string(), std::strerror(err)));
  }
  const std::string pid = fmt::format("{}\n", ::getpid());
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    // The lock is held; the pid is only for messages.
  }
}

DirLock::~DirLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

bool lock_held(const fs::path& dir, std::string* holder) {
  const fs::path file = dir / kLockFile;
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  if (held && holder) *holder = read_holder(fd);
  ::close(fd);  // also releases the lock taken for the test
  return held;
}

}  // namespace sedem::app
