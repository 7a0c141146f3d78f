// The end of a run and what a checkpoint promises: a finished checkpoint whose final outputs were lost is completed
// by resume; a stop signal during the final outputs lets them finish; a NaN state is caught at its step and never
// checkpointed; resume verifies the streamed files' checksums, refuses symbolic links, restores the resolved
// scenario, reads format-2 and format-3 checkpoints, renames nothing when refused.
#include <gtest/gtest.h>

#include "demo_fixture.hpp"
#include "read_file.hpp"
#include "spawn.hpp"

#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "io/checkpoint.hpp"
#include "legacy_checkpoint.hpp"

namespace {
namespace fs = std::filesystem;

using sedem::test::read;
using sedem::test::wait_status;
using sedem::test::wait_status_for;
using sedem::test::wait_until;

class EndOfRun : public sedem::test::DemoRunTest {
 protected:
  EndOfRun() : DemoRunTest("sedem_end_") {}
  int sedem(const std::vector<std::string>& args) {
    return wait_status_for(sedem::test::start(args, log_, sedem::test::Log::kAppend), 300);
  }
  void expect_same_results(const fs::path& a, const fs::path& b) const {
    for (const char* f : {"particles_final.csv", "timeseries.csv", "tracks.csv", "snapshots.pvd"})
      EXPECT_TRUE(read(a / f) == read(b / f)) << f << " differs between " << a << " and " << b;
  }
  // A run stopped by SIGTERM in mid-run, after its first checkpoint (0.2 s of wall time in; checkpoints change no
  // result): resumable, not finished. (A fixed wait after the first streamed row let a fast machine reach the final
  // outputs first, where a stop signal no longer interrupts the run.)
  void terminated_run(const fs::path& out, double duration) {
    const pid_t pid = sedem::test::start(run_args(out, duration, {"output.checkpoint_interval=0.2"}), log_,
                                         sedem::test::Log::kAppend);
    ASSERT_TRUE(wait_until([&] { return fs::exists(out / "checkpoint.h5"); }, 60));
    ::kill(pid, SIGTERM);
    ASSERT_EQ(wait_status(pid), 3) << read(log_);
  }
};

// Issue 19.1: the final snapshot fails after the finished checkpoint was written (snapshots/ removed while the run
// ran); resume then completes the final outputs instead of refusing a "finished" run.
TEST_F(EndOfRun, FinishedCheckpointWithLostOutputsIsCompletedByResume) {
  const fs::path reference = dir_ / "reference", out = dir_ / "run";
  const std::vector<std::string> sets = {"output.snapshot_interval=0"};  // snapshots at t = 0 and at the end
  ASSERT_EQ(sedem(run_args(reference, 0.03, sets)), 0) << read(log_);
  const pid_t pid = sedem::test::start(run_args(out, 0.03, sets), log_, sedem::test::Log::kAppend);
  ASSERT_TRUE(wait_until([&] { return fs::exists(out / "snapshots.pvd"); }, 60));
  fs::remove_all(out / "snapshots");
  ASSERT_EQ(wait_status_for(pid, 300), 1) << read(log_);
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  ASSERT_TRUE(fs::exists(out / "checkpoint.h5"));
  fs::create_directories(out / "snapshots");
  ASSERT_EQ(sedem({"resume", out.string(), "--quiet", "--threads", "1"}), 0) << read(log_);
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_TRUE(fs::exists(out / "snapshots" / "snapshot_000001.vtp"));
  expect_same_results(reference, out);
  // Complete now: resume refuses it again.
  EXPECT_EQ(sedem({"resume", out.string(), "--quiet"}), 2);
}

// A stop signal during the final outputs (the first checkpoint.h5 of a short run is the one written before its last
// step) lets them finish: the run ends complete, exit 0 with summary.json, where it used to be killed half-way
// through them (the handlers were put back before the final outputs: exit 143, no summary.json).
TEST_F(EndOfRun, StopSignalDuringTheFinalOutputsLetsThemFinish) {
  const fs::path reference = dir_ / "reference", out = dir_ / "run";
  const std::vector<std::string> sets = {"output.h5part=true"};
  ASSERT_EQ(sedem(run_args(reference, 0.03, sets)), 0) << read(log_);
  const pid_t pid = sedem::test::start(run_args(out, 0.03, sets), log_, sedem::test::Log::kAppend);
  ASSERT_TRUE(wait_until([&] { return fs::exists(out / "checkpoint.h5"); }, 60));
  ::kill(pid, SIGTERM);
  ASSERT_EQ(wait_status_for(pid, 300), 0) << read(log_);
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  expect_same_results(reference, out);
}

// Issue 19.2: with sparse outputs a blow-up at step ~5 was found only at the end, after the final checkpoint had
// saved the NaN state. It is now caught at its step, and no checkpoint holds it.
TEST_F(EndOfRun, NanStateIsCaughtAtItsStepAndNeverCheckpointed) {
  const std::vector<std::string> sets = {"output.timeseries_interval=10", "output.snapshot_interval=0",
                                         "output.track=[]", "time_step.mode=fixed", "time_step.value=1e-3"};
  const fs::path none = dir_ / "none";
  ASSERT_EQ(sedem(run_args(none, 0.5, sets)), 1) << read(log_);
  std::string msg = read(log_);
  EXPECT_NE(msg.find("numerical fault at step"), std::string::npos) << msg;
  EXPECT_NE(msg.find("No checkpoint was written"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("last good checkpoint"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(none / "checkpoint.h5"));
  // A checkpoint at every step: the one kept is the last finite state, and the message names it.
  auto every_step = sets;
  every_step.push_back("output.checkpoint_interval=1e-9");
  const fs::path kept = dir_ / "kept";
  fs::remove(log_);
  ASSERT_EQ(sedem(run_args(kept, 0.5, every_step)), 1) << read(log_);
  msg = read(log_);
  EXPECT_NE(msg.find("The last good checkpoint is kept"), std::string::npos) << msg;
  ASSERT_TRUE(fs::exists(kept / "checkpoint.h5"));
  const sedem::io::Checkpoint c = sedem::io::read_checkpoint(kept / "checkpoint.h5");
  EXPECT_LT(c.system.steps, 100) << "caught at its step";
  for (std::size_t i = 0; i < c.system.particles.x.size(); ++i)
    ASSERT_TRUE(std::isfinite(c.system.particles.vz[i]) && std::isfinite(c.system.particles.z[i]));
  EXPECT_NE(msg.find("step " + std::to_string(c.system.steps) + ")"), std::string::npos) << msg;
}

// Issue 19.10: bytes overwritten inside a streamed .part file are found by the checkpoint's checksum.
TEST_F(EndOfRun, ResumeRefusesAnEditedPartFileNamingIt) {
  const fs::path out = dir_ / "run";
  terminated_run(out, 0.06);
  {
    std::fstream io(out / "timeseries.csv.part", std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(300);
    io.write("9", 1);
  }
  fs::remove(log_);
  EXPECT_EQ(sedem({"resume", out.string(), "--quiet"}), 1);
  const std::string msg = read(log_);
  EXPECT_NE(msg.find("timeseries.csv.part"), std::string::npos) << msg;
  EXPECT_NE(msg.find("differ"), std::string::npos) << msg;
}

TEST_F(EndOfRun, ResumeRefusesASymlinkedPartFileAndLeavesItsTargetAlone) {
  const fs::path out = dir_ / "run", target = dir_ / "precious.csv";
  terminated_run(out, 0.06);
  fs::copy_file(out / "tracks.csv.part", target);
  const std::string before = read(target);
  fs::remove(out / "tracks.csv.part");
  fs::create_symlink(target, out / "tracks.csv.part");
  fs::remove(log_);
  EXPECT_EQ(sedem({"resume", out.string(), "--quiet"}), 1);
  EXPECT_NE(read(log_).find("symbolic link"), std::string::npos) << read(log_);
  EXPECT_EQ(read(target), before);
}

// A deleted resolved scenario is restored from the checkpoint; an edited one is kept aside with a warning.
TEST_F(EndOfRun, ResumeRestoresTheResolvedScenario) {
  const fs::path reference = dir_ / "reference", out = dir_ / "run", edited = dir_ / "edited";
  ASSERT_EQ(sedem(run_args(reference, 0.06)), 0) << read(log_);
  terminated_run(out, 0.06);
  const std::string resolved = read(out / "scenario.resolved.toml");
  fs::remove(out / "scenario.resolved.toml");
  fs::remove(log_);
  ASSERT_EQ(sedem({"resume", out.string(), "--quiet", "--threads", "1"}), 0) << read(log_);
  EXPECT_NE(read(log_).find("restored from the checkpoint"), std::string::npos) << read(log_);
  EXPECT_EQ(read(out / "scenario.resolved.toml"), resolved);
  expect_same_results(reference, out);

  terminated_run(edited, 0.06);
  const std::string original = read(edited / "scenario.resolved.toml");
  std::ofstream(edited / "scenario.resolved.toml", std::ios::app) << "# my note\n";
  fs::remove(log_);
  ASSERT_EQ(sedem({"resume", edited.string(), "--quiet", "--threads", "1"}), 0) << read(log_);
  EXPECT_NE(read(log_).find("differs from the copy in checkpoint.h5"), std::string::npos) << read(log_);
  EXPECT_NE(read(edited / "scenario.resolved.toml.edited").find("# my note"), std::string::npos);
  EXPECT_EQ(read(edited / "scenario.resolved.toml"), original);
  expect_same_results(reference, edited);
}

// A refused `resume --until` (here: tracks.csv shortened) leaves the finished run as it was: no file renamed.
TEST_F(EndOfRun, RefusedExtensionRenamesNothing) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(sedem(run_args(out, 0.01)), 0) << read(log_);
  fs::resize_file(out / "tracks.csv", 10);
  EXPECT_EQ(sedem({"resume", out.string(), "--until", "0.02", "--quiet"}), 1);
  EXPECT_NE(read(log_).find("tracks.csv"), std::string::npos) << read(log_);
  EXPECT_TRUE(fs::exists(out / "timeseries.csv"));
  EXPECT_FALSE(fs::exists(out / "timeseries.csv.part"));
  EXPECT_FALSE(fs::exists(out / "tracks.csv.part"));
}

// The times listed in a .pvd, in file order.
std::vector<std::string> pvd_times(const fs::path& pvd) {
  const std::string text = read(pvd);
  std::vector<std::string> times;
  for (std::size_t at = 0; (at = text.find("timestep=\"", at)) != std::string::npos;) {
    at += 10;
    times.push_back(text.substr(at, text.find('"', at) - at));
  }
  return times;
}

// snapshots.pvd listed the last snapshot twice at one time when the final step was also a scheduled snapshot (the
// end wrote one more), also after a resume of the finished run. Each time is now listed once, with one file each.
TEST_F(EndOfRun, PvdListsEachSnapshotOnce) {
  const fs::path out = dir_ / "run";
  auto expect_distinct = [&](std::size_t expected) {
    const auto times = pvd_times(out / "snapshots.pvd");
    EXPECT_EQ(times.size(), expected) << read(out / "snapshots.pvd");
    EXPECT_EQ(std::set<std::string>(times.begin(), times.end()).size(), times.size()) << read(out / "snapshots.pvd");
    std::size_t files = 0;
    for (const auto& e : fs::directory_iterator(out / "snapshots"))
      files += e.path().filename().string().starts_with("snapshot_");
    EXPECT_EQ(files, times.size()) << "one file per entry";
    // contacts.pvd: a contact network and a walls file (parts 0 and 1) at each of those times.
    const auto contact_times = pvd_times(out / "contacts.pvd");
    EXPECT_EQ(contact_times.size(), 2 * times.size());
  };
  ASSERT_EQ(sedem(run_args(out, 0.03, {"output.snapshot_interval=0.01"})), 0) << read(log_);
  expect_distinct(4);  // t = 0, 0.01, 0.02 and the end, which is also the one at 0.03
  ASSERT_EQ(sedem({"resume", out.string(), "--until", "0.05", "--quiet", "--threads", "1"}), 0) << read(log_);
  expect_distinct(6);
}

// Checkpoints of formats 2 (no checksums), 3, 4 and 5 (the pair history per list entry), as sedem wrote them before
// format 6, still resume bit for bit: the checkpoint of a terminated run is rewritten in the old layout, then resumed.
class LegacyCheckpoint : public EndOfRun, public ::testing::WithParamInterface<int> {};

TEST_P(LegacyCheckpoint, StillResumesBitwise) {
  const int version = GetParam();
  const fs::path reference = dir_ / "reference", out = dir_ / "run";
  ASSERT_EQ(sedem(run_args(reference, 0.06)), 0) << read(log_);
  terminated_run(out, 0.06);
  const sedem::io::Checkpoint current = sedem::io::read_checkpoint(out / "checkpoint.h5");
  sedem::test::write_legacy_checkpoint(out / "checkpoint.h5", current, version);
  const sedem::io::Checkpoint old = sedem::io::read_checkpoint(out / "checkpoint.h5");
  EXPECT_EQ(old.progress.has_checksums, version >= 3);
  EXPECT_EQ(old.scenario_toml, current.scenario_toml);
  EXPECT_EQ(old.system.steps, current.system.steps);
  EXPECT_EQ(old.progress.pvd_files, current.progress.pvd_files);
  ASSERT_EQ(sedem({"resume", out.string(), "--quiet", "--threads", "1"}), 0) << read(log_);
  expect_same_results(reference, out);
}

INSTANTIATE_TEST_SUITE_P(Formats, LegacyCheckpoint, ::testing::Values(2, 3, 4, 5));

// Issue 19.14: the final time overshot the duration by up to one step. The last step now ends exactly at the
// duration (adaptive and fixed steps), the checkpoint holds the state before it, and resume completes or extends
// from there.
TEST_F(EndOfRun, RunEndsExactlyAtItsDuration) {
  auto last_time = [](const fs::path& csv) {
    const std::string text = read(csv);
    const std::size_t end = text.find_last_not_of('\n'), start = text.rfind('\n', end);
    return std::stod(text.substr(start + 1, text.find(',', start + 1) - start - 1));
  };
  const double duration = 0.0123;  // not a multiple of the output interval or of the step
  for (const auto& sets : std::vector<std::vector<std::string>>{
           {}, {"time_step.mode=fixed", "time_step.value=7e-7", "output.timeseries_interval=0.0123"}}) {
    const fs::path out = dir_ / ("run" + std::to_string(sets.size()));
    ASSERT_EQ(sedem(run_args(out, duration, sets)), 0) << read(log_);
    EXPECT_EQ(last_time(out / "timeseries.csv"), duration);
    EXPECT_NE(read(out / "summary.json").find("\"time\": 0.0123,"), std::string::npos) << read(out / "summary.json");
    const sedem::io::Checkpoint c = sedem::io::read_checkpoint(out / "checkpoint.h5");
    EXPECT_LT(c.system.time, duration);
    EXPECT_GE(c.system.time + c.system.dt, duration);
    // The series has exactly one row at the end, also when the end is on the output interval.
    const std::string series = read(out / "timeseries.csv");
    EXPECT_EQ(series.find("\n0.0123,"), series.rfind("\n0.0123,")) << series;
  }
  // A duration on the track interval (1e-3 s in the demo) ends with the tracked particles' rows at that time.
  {
    const fs::path on = dir_ / "on_interval";
    ASSERT_EQ(sedem(run_args(on, 0.012)), 0) << read(log_);
    EXPECT_EQ(last_time(on / "tracks.csv"), 0.012);
    const std::string tracks = read(on / "tracks.csv");
    EXPECT_EQ(tracks.find("\n0.012,0,"), tracks.rfind("\n0.012,0,")) << "one row per tracked particle at the end";
  }
  // Its final outputs lost, resume takes the same last step again.
  const fs::path out = dir_ / "run0", copy = dir_ / "copy";
  fs::copy(out, copy, fs::copy_options::recursive);
  fs::remove(copy / "summary.json");
  fs::remove(copy / "particles_final.csv");
  fs::rename(copy / "timeseries.csv", copy / "timeseries.csv.part");
  fs::rename(copy / "tracks.csv", copy / "tracks.csv.part");
  ASSERT_EQ(sedem({"resume", copy.string(), "--quiet", "--threads", "1"}), 0) << read(log_);
  expect_same_results(out, copy);
}

}  // namespace
