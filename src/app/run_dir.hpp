// The run directory: where a run may write (the non-empty-directory guard, what --force removes), the lock that
// keeps a second process out for the whole run or resume, and whether a run's final outputs are all there.
#pragma once
#include <filesystem>
#include <string>

namespace sedem::app {

// The lock file every run and resume holds (flock) in its directory while it writes there.
inline constexpr const char* kLockFile = "sedem.lock";

// An output path as a run uses it: absolute and normalised (x/../y is y, so no x is created). InputError for an
// empty path; `what` names it in the message ("--output", "[run] output").
std::filesystem::path run_directory(const std::filesystem::path& dir, const std::string& what);

// Refuses a path that is not a directory, a directory holding files that are not a sedem run's (even with --force),
// and a run unless --force. Returns whether an old run's files must be removed (by remove_run_files, once the new
// input has been fully validated and the lock is held).
bool check_output(const std::filesystem::path& dir, bool force);

// Removes the files and folders of a sedem run from dir (never dir itself, the lock file or anything else).
void remove_run_files(const std::filesystem::path& dir);

// Whether dir holds all final outputs of a run (summary.json, particles_final.csv, timeseries.csv, tracks.csv).
bool outputs_complete(const std::filesystem::path& dir);

// Holds dir/sedem.lock (flock, exclusive) from construction to destruction; creates dir if needed. Throws
// InputError naming the process that holds it (exit 2), RuntimeError when dir cannot be created.
class DirLock {
 public:
  explicit DirLock(const std::filesystem::path& dir);
  ~DirLock();
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

 private:
  int fd_ = -1;
};

// Whether another process holds dir/sedem.lock now (false when dir or the file does not exist); `holder` gets its
// pid as written in the file.
bool lock_held(const std::filesystem::path& dir, std::string* holder = nullptr);

}  // namespace sedem::app
