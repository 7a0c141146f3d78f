// `sedem run` over ranks on threads (--ranks, app/ranks_run.cpp): which runs step as ranks without --ranks, what is
// refused, and a fault on ranks that ends the run with its message (no rank left waiting). That the results are the
// serial bits is tests/mpi/test_mpi.cpp's, built over threads as sedem_thread_ranks_tests.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/runner.hpp"
#include "demo_fixture.hpp"
#include "read_file.hpp"
#include "spawn.hpp"

namespace {
namespace fs = std::filesystem;
using sedem::test::read;

class Ranks : public sedem::test::DemoRunTest {
 protected:
  Ranks() : DemoRunTest("sedem_ranks_") {}
  int sedem(const std::vector<std::string>& args) {
    return sedem::test::wait_status_for(sedem::test::start(args, log_), 120);
  }
  // The demo's arguments with "--threads 1" replaced by `extra`.
  std::vector<std::string> demo(const fs::path& out, double duration, const std::vector<std::string>& extra) {
    std::vector<std::string> a = run_args(out.string(), duration);
    const auto at = std::find(a.begin(), a.end(), "--threads");
    a.erase(at, at + 2);
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
};

TEST(RanksFor, SmallSystemsStepAsOneRankPerThread) {
  using sedem::app::ranks_for;
  EXPECT_EQ(ranks_for(2000, 2, false), 2);  // the settled bed, S2
  EXPECT_EQ(ranks_for(2000, 4, false), 4);
  EXPECT_EQ(ranks_for(20000, 2, false), 1);  // a 2e4 suspension: one team
  EXPECT_EQ(ranks_for(2000, 1, false), 1);
  EXPECT_EQ(ranks_for(2000, 2, true), 1);  // a feed adds particles: one rank
  EXPECT_EQ(ranks_for(100, 2, false), 1);  // too few to split
}

TEST_F(Ranks, TwoThreadsOnTheDemoStepAsTwoRanksAndRanks1AsOneTeam) {
  const fs::path ranks = dir_ / "ranks", team = dir_ / "team", one = dir_ / "one";
  ASSERT_EQ(sedem(demo(ranks, 0.01, {"--threads", "2"})), 0) << read(log_);
  ASSERT_EQ(sedem(demo(team, 0.01, {"--threads", "2", "--ranks", "1"})), 0) << read(log_);
  ASSERT_EQ(sedem(demo(one, 0.01, {"--threads", "1"})), 0) << read(log_);
  const auto summary = [](const fs::path& run) { return nlohmann::json::parse(read(run / "summary.json")); };
  const auto r = summary(ranks), t = summary(team);
  EXPECT_EQ(r["threads"], 2);
  EXPECT_EQ(r["decomposition"]["ranks"], 2);
  EXPECT_EQ(r["decomposition"]["over"], "threads");
  EXPECT_EQ(r["units"]["decomposition"]["phase_seconds_max"], "s");
  EXPECT_FALSE(t.contains("decomposition"));
  for (const char* f : {"timeseries.csv", "particles_final.csv", "tracks.csv"}) {
    EXPECT_EQ(read(one / f), read(ranks / f)) << f;
    EXPECT_EQ(read(one / f), read(team / f)) << f;
  }
}

// A checkpoint at every step: before each, every rank frees its stepping buffers and waits for the others
// (app/ranks_run.cpp: before_checkpoint), and rank 0's view is gathered and freed around every output. The results
// stay the serial bits, and no rank is left waiting.
TEST_F(Ranks, ACheckpointAtEveryStepKeepsTheSerialBits) {
  const fs::path ranks = dir_ / "ranks", one = dir_ / "one";
  const std::vector<std::string> rows = {"--set", "output.timeseries_interval=5e-5"};  // 10 outputs: 10 gathers
  auto with = [&](std::vector<std::string> a) {
    a.insert(a.end(), rows.begin(), rows.end());
    return a;
  };
  ASSERT_EQ(sedem(demo(ranks, 5e-4, with({"--ranks", "2", "--set", "output.checkpoint_interval=1e-9"}))), 0)
      << read(log_);
  ASSERT_EQ(sedem(demo(one, 5e-4, with({"--threads", "1"}))), 0) << read(log_);
  for (const char* f : {"timeseries.csv", "particles_final.csv", "tracks.csv"})
    EXPECT_EQ(read(one / f), read(ranks / f)) << f;
  const std::string series = read(one / "timeseries.csv");
  EXPECT_GT(std::count(series.begin(), series.end(), '\n'), 10);
}

TEST_F(Ranks, RanksWithThreadsOrAFeedAreRefusedAndNothingIsWritten) {
  const fs::path out = dir_ / "run";
  EXPECT_EQ(sedem(demo(out, 0.01, {"--ranks", "2", "--threads", "2"})), 2);
  EXPECT_NE(read(log_).find("--ranks 2 --threads 2: each rank steps on one thread of its own"), std::string::npos)
      << read(log_);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(sedem(demo(out, 0.01, {"--ranks", "2", "--set", "feed.rate=1e-10"})), 2);
  EXPECT_NE(read(log_).find("which a run over ranks (mpirun or --ranks) cannot take yet"), std::string::npos)
      << read(log_);
  EXPECT_FALSE(fs::exists(out));
  // Without --ranks, a feed steps on one team: accepted.
  EXPECT_EQ(sedem(demo(out, 0.002, {"--threads", "2", "--set", "feed.rate=1e-10"})), 0) << read(log_);
}

TEST_F(Ranks, ABlowUpOnThreeRanksEndsTheRunWithItsFault) {
  // The blow-up of test_faults.cpp on 3 ranks: whichever rank meets it first, all stop, and the fault is reported.
  const fs::path out = dir_ / "run";
  const int status = sedem(demo(out, 0.3,
                                {"--ranks", "3", "--set", "material.youngs_modulus=1e11", "--set",
                                 "time_step.mode=fixed", "--set", "time_step.value=2e-5"}));
  const std::string msg = read(log_);
  EXPECT_EQ(status, 1) << msg;
  EXPECT_NE(msg.find("numerical fault at step"), std::string::npos) << msg;
  // The rank that holds the particle names it (it passes the step's last barrier even when another rank, which saw
  // the fault only in the maxima, has aborted meanwhile).
  EXPECT_NE(msg.find("particle id"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("another rank"), std::string::npos) << msg;
  for (const char* f : {"summary.json", "particles_final.csv", "timeseries.csv", "tracks.csv"})
    EXPECT_FALSE(fs::exists(out / f)) << f;
}

}  // namespace
