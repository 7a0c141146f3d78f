// Stopping and refusing: absurd output intervals are input errors (no hang), `resume --until` takes only a finite
// time after the checkpoint (the directory stays resumable), SIGHUP stops a run like SIGTERM, and a fresh run writes
// its first checkpoint after 30 s of wall time even with the default checkpoint_interval of 600 s.
#include <gtest/gtest.h>

#include "demo_fixture.hpp"
#include "read_file.hpp"
#include "spawn.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

namespace {
namespace fs = std::filesystem;

using sedem::test::read;
using sedem::test::wait_status_for;
using sedem::test::wait_until;

class StopAndInput : public sedem::test::DemoRunTest {
 protected:
  StopAndInput() : DemoRunTest("sedem_stop_") {}
  // Exit status, or -1 when it ran past `seconds` (then killed).
  int sedem(const std::vector<std::string>& args, double seconds = 300) {
    fs::remove(log_);
    const int status = wait_status_for(sedem::test::start(args, log_), seconds);
    output_ = read(log_);
    return status;
  }
  std::string output_;
};

// Issue 19.3: an interval of 1e-300 s made `while (next <= t) next += interval` spin forever, deaf to SIGTERM.
TEST_F(StopAndInput, AbsurdOutputIntervalsAreInputErrorsNotHangs) {
  for (const char* key : {"output.timeseries_interval", "output.track_interval", "output.snapshot_interval"}) {
    const fs::path out = dir_ / key;
    const int status = sedem(run_args(out, 0.01, {std::string(key) + "=1e-300"}), 60);
    ASSERT_NE(status, -1) << key << ": still running after 60 s";
    EXPECT_EQ(status, 2) << output_;
    EXPECT_NE(output_.find(std::string(key).substr(7)), std::string::npos) << output_;
    EXPECT_FALSE(fs::exists(out)) << "nothing written";
  }
  // About 1e-9 of the duration is the smallest interval taken; the run writes every step and ends.
  const int status = sedem(run_args(dir_ / "fine", 0.002, {"output.timeseries_interval=3e-12"}), 120);
  ASSERT_NE(status, -1) << "still running after 120 s";
  EXPECT_EQ(status, 0) << output_;
}

// Issue 19.6: --until inf ran forever and bricked the directory; -1, 0 and nan were taken as "not given".
TEST_F(StopAndInput, ResumeUntilTakesOnlyAFiniteLaterTime) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(sedem(run_args(out, 0.005)), 0) << output_;
  const std::string resolved = read(out / "scenario.resolved.toml");
  for (const char* until : {"inf", "-1", "0", "nan", "0.004", "1e400", "abc", ""}) {
    EXPECT_EQ(sedem({"resume", out.string(), "--until", until, "--quiet"}, 60), 2) << until << ": " << output_;
    EXPECT_NE(output_.find("--until"), std::string::npos) << until << ": " << output_;
    EXPECT_EQ(read(out / "scenario.resolved.toml"), resolved) << until;
  }
  EXPECT_TRUE(fs::exists(out / "timeseries.csv"));
  EXPECT_EQ(sedem({"resume", out.string(), "--until", "0.01", "--quiet"}), 0) << output_;
}

// Issue 19.9: SIGHUP (a closed terminal) is a stop with a checkpoint, like SIGTERM.
TEST_F(StopAndInput, SighupWritesACheckpointThatResumes) {
  const fs::path reference = dir_ / "reference", out = dir_ / "hup";
  // Long enough that the signal comes while it steps (0.06 s took 0.5 s of wall time after the sixth speed round).
  ASSERT_EQ(sedem(run_args(reference, 0.15)), 0) << output_;
  const pid_t pid = sedem::test::start(run_args(out, 0.15), log_);
  ASSERT_TRUE(wait_until([&] { return fs::exists(out / "timeseries.csv.part"); }, 60));
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  ::kill(pid, SIGHUP);
  ASSERT_EQ(wait_status_for(pid, 60), 3) << read(log_);
  EXPECT_NE(read(log_).find("hung up"), std::string::npos) << read(log_);
  ASSERT_TRUE(fs::exists(out / "checkpoint.h5"));
  ASSERT_EQ(sedem({"resume", out.string(), "--quiet", "--threads", "1"}), 0) << output_;
  for (const char* f : {"particles_final.csv", "timeseries.csv", "tracks.csv", "snapshots.pvd"})
    EXPECT_TRUE(read(reference / f) == read(out / f)) << f;
}

// Issue 19.9: with checkpoint_interval = 600 s the first checkpoint came after 10 minutes; now after 30 s.
TEST_F(StopAndInput, FirstCheckpointComesEarly) {
  const fs::path out = dir_ / "run";
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = sedem::test::start(run_args(out, 5), log_);
  const bool written = wait_until([&] { return fs::exists(out / "checkpoint.h5"); }, 50);
  const double after = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ::kill(pid, SIGKILL);
  wait_status_for(pid, 10);
  ASSERT_TRUE(written) << "no checkpoint after " << after << " s";
  EXPECT_GE(after, 25.0) << "not before about 30 s";
  EXPECT_EQ(sedem({"resume", out.string(), "--until", "0.001", "--quiet"}, 60), 2) << "a checkpoint after t = 1 ms";
  EXPECT_NE(output_.find("after the checkpoint"), std::string::npos) << output_;
}

}  // namespace
