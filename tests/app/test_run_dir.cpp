// The run directory: an empty output path and a directory with a user's files are refused (also with --force and
// `--output .`), x/../y creates no x, the lock keeps a second `run --force` or `resume` out, a sweep killed by
// SIGKILL leaves no member writing, and a sweep refuses a member another process still holds.
#include <gtest/gtest.h>

#include "demo_fixture.hpp"
#include "read_file.hpp"
#include "spawn.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "app/run_dir.hpp"

namespace {
namespace fs = std::filesystem;

using sedem::test::read;
using sedem::test::wait_status_for;
using sedem::test::wait_until;

class RunDir : public sedem::test::DemoRunTest {
 protected:
  RunDir() : DemoRunTest("sedem_rundir_") {}
  int sedem(const std::vector<std::string>& args, const fs::path& cwd = {}) {
    const fs::path log = dir_ / "sedem.log";
    const int status =
        wait_status_for(cwd.empty() ? sedem::test::start(args, log) : sedem::test::start_in(cwd, args, log), 300);
    output_ = read(log);
    return status;
  }
  const std::string demo_ = (fs::path(SEDEM_SOURCE_DIR) / "examples" / "demo.toml").string();
  std::string output_;
};

// Issue 19.4: `--set run.output=` wrote into the current directory over the user's files.
TEST_F(RunDir, EmptyOutputPathIsRefused) {
  const fs::path cwd = dir_ / "home";
  fs::create_directories(cwd);
  std::ofstream(cwd / "summary.json") << "mine\n";
  auto args = run_args("x", 0.002);
  args.erase(args.begin() + 2, args.begin() + 4);  // no --output
  args.insert(args.end(), {"--set", "run.output="});
  EXPECT_EQ(sedem(args, cwd), 2) << output_;
  EXPECT_NE(output_.find("output"), std::string::npos) << output_;
  EXPECT_EQ(sedem(run_args("", 0.002), cwd), 2) << output_;
  EXPECT_NE(output_.find("--output is empty"), std::string::npos) << output_;
  EXPECT_EQ(read(cwd / "summary.json"), "mine\n");
  EXPECT_FALSE(fs::exists(cwd / "timeseries.csv"));
  EXPECT_FALSE(fs::exists(cwd / "snapshots"));
}

// `--output .` where a run lies among the user's files: refused even with --force, and nothing is removed.
TEST_F(RunDir, ForceNeverWritesAmongForeignFiles) {
  const fs::path cwd = dir_ / "work";
  ASSERT_EQ(sedem(run_args((dir_ / "work").string(), 0.002)), 0) << output_;
  std::ofstream(cwd / "notes.txt") << "mine\n";
  EXPECT_EQ(sedem({"run", demo_, "--output", ".", "--quiet", "--force", "--set", "run.duration=0.002"}, cwd), 2)
      << output_;
  EXPECT_NE(output_.find("notes.txt"), std::string::npos) << output_;
  EXPECT_EQ(read(cwd / "notes.txt"), "mine\n");
  EXPECT_TRUE(fs::exists(cwd / "summary.json")) << "the old run is not removed either";
  // Without foreign files --force replaces the run in place (the directory itself stays).
  fs::remove(cwd / "notes.txt");
  EXPECT_EQ(sedem({"run", demo_, "--output", ".", "--quiet", "--force", "--set", "run.duration=0.002"}, cwd), 0)
      << output_;
  EXPECT_TRUE(fs::exists(cwd / "summary.json"));
}

// Issue 19.14: x/../y is y (no empty x), and the resolved scenario records the absolute directory.
TEST_F(RunDir, DotDotInTheOutputPathCreatesNothingElse) {
  EXPECT_EQ(sedem(run_args("x/../y", 0.002), dir_), 0) << output_;
  EXPECT_FALSE(fs::exists(dir_ / "x"));
  ASSERT_TRUE(fs::exists(dir_ / "y" / "summary.json"));
  const std::string resolved = read(dir_ / "y" / "scenario.resolved.toml");
  EXPECT_NE(resolved.find("output = \"" + fs::weakly_canonical(dir_ / "y").string() + "\""), std::string::npos)
      << resolved;
}

// Issue 19.5: two writers on one directory.
TEST_F(RunDir, SecondWriterIsRefusedWhileTheFirstHoldsTheLock) {
  const fs::path out = dir_ / "run";
  const pid_t first = sedem::test::start(run_args(out.string(), 0.05), log_);
  ASSERT_TRUE(wait_until([&] { return fs::exists(out / "timeseries.csv.part"); }, 60)) << read(log_);
  auto second = run_args(out.string(), 0.05);
  second.push_back("--force");
  EXPECT_EQ(sedem(second), 2) << output_;
  EXPECT_NE(output_.find("another sedem process (pid " + std::to_string(first) + ")"), std::string::npos) << output_;
  EXPECT_EQ(sedem({"resume", out.string(), "--quiet"}), 2) << output_;
  EXPECT_NE(output_.find("another sedem process"), std::string::npos) << output_;
  ASSERT_EQ(wait_status_for(first, 300), 0) << read(log_);
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(sedem::app::lock_held(out)) << "released at the end";
}

// A member of a sweep killed by SIGKILL gets SIGTERM (it checkpoints and ends): no orphan goes on writing.
TEST_F(RunDir, SweepKilledByKillNineLeavesNoMemberRunning) {
  const fs::path sweep = dir_ / "sweep", member = sweep / "run.duration=5" / "seed_1";
  // Minutes of simulated work: only a stop ends this member within the test.
  const pid_t pid = sedem::test::start(
      {"sweep", demo_, "--seeds", "1", "--threads-per-job", "1", "--output", sweep.string(), "--set", "run.duration=5"},
      log_);
  ASSERT_TRUE(wait_until([&] { return fs::exists(member / "timeseries.csv.part"); }, 60)) << read(log_);
  ASSERT_TRUE(sedem::app::lock_held(member));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // stepping, with its signal handlers in place
  ::kill(pid, SIGKILL);
  wait_status_for(pid, 10);
  const bool released = wait_until([&] { return !sedem::app::lock_held(member); }, 30);
  if (!released) {  // do not leave the orphan behind
    std::string holder;
    if (sedem::app::lock_held(member, &holder) && !holder.empty()) ::kill(std::stoi(holder), SIGKILL);
  }
  ASSERT_TRUE(released) << "the member still writes after its sweep died";
  EXPECT_TRUE(fs::exists(member / "checkpoint.h5")) << "it stopped with a checkpoint";
  EXPECT_FALSE(fs::exists(member / "summary.json"));
}

// A member held by another process (as an orphan would) makes a re-run sweep refuse before writing anything.
TEST_F(RunDir, SweepRefusesAMemberHeldByAnotherProcess) {
  const fs::path sweep = dir_ / "sweep";
  const std::vector<std::string> args = {"sweep", demo_,      "--seeds",      "1",     "--threads-per-job",
                                         "1",     "--output", sweep.string(), "--set", "run.duration=0.002"};
  ASSERT_EQ(sedem(args), 0) << output_;
  const fs::path member = sweep / "run.duration=0.002" / "seed_1";
  ASSERT_TRUE(fs::remove(member / "summary.json"));  // as if it had been stopped before its end
  {
    const sedem::app::DirLock held(member);
    EXPECT_EQ(sedem(args), 2) << output_;
    EXPECT_NE(output_.find("being written by another sedem process"), std::string::npos) << output_;
  }
  EXPECT_EQ(sedem(args), 0) << output_;
}

}  // namespace
