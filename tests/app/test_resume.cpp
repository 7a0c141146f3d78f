// Runs that survive: kill -9 at random points and resume, SIGTERM, a corrupted checkpoint, and threads across a
// resume. Every resumed run must end bitwise identical to an uninterrupted one.
#include <gtest/gtest.h>

#include "read_file.hpp"
#include "spawn.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace {
namespace fs = std::filesystem;

using sedem::test::read;
using sedem::test::wait_status;

pid_t start(const std::vector<std::string>& args, const fs::path& log) {
  return sedem::test::start(args, log, sedem::test::Log::kAppend);
}

int run(const std::vector<std::string>& args, const fs::path& log) { return wait_status(start(args, log)); }

class Resume : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sedem_resume_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    log_ = dir_ / "log.txt";
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // The demo's suspension, short: a few seconds of wall time, checkpoints every 0.1 s of wall time.
  std::vector<std::string> run_args(const fs::path& out, double duration, int threads = 1) const {
    return {"run",
            (fs::path(SEDEM_SOURCE_DIR) / "examples" / "demo.toml").string(),
            "--output",
            out.string(),
            "--set",
            "run.duration=" + std::to_string(duration),
            "--set",
            "output.checkpoint_interval=0.1",
            "--set",
            "output.snapshot_interval=0.01",
            "--quiet",
            "--threads",
            std::to_string(threads)};
  }
  void expect_same_results(const fs::path& a, const fs::path& b) const {
    for (const char* f : {"particles_final.csv", "timeseries.csv", "tracks.csv", "snapshots.pvd"})
      EXPECT_TRUE(read(a / f) == read(b / f)) << f << " differs between " << a << " and " << b;
  }
  fs::path dir_, log_;
};

TEST_F(Resume, KillNineAtRandomPointsThenResumeIsBitwiseIdentical) {
  const double duration = 0.06;
  const fs::path reference = dir_ / "reference";
  ASSERT_EQ(run(run_args(reference, duration), log_), 0) << read(log_);
  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> delay_ms(200, 900);
  for (int trial = 0; trial < 3; ++trial) {
    const fs::path out = dir_ / ("killed" + std::to_string(trial));
    pid_t pid = start(run_args(out, duration), log_);
    // Kill at a random moment once a checkpoint exists, then kill the resumed run too, then let it finish.
    for (int kill_round = 0; kill_round < 2; ++kill_round) {
      while (!fs::exists(out / "checkpoint.h5")) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
      if (!sedem::test::kill_nine(pid, out)) {  // it finished before the kill landed
        pid = -1;
        break;
      }
      pid = start({"resume", out.string(), "--quiet", "--threads", "1"}, log_);
    }
    if (pid > 0) ASSERT_EQ(wait_status(pid), 0) << read(log_);
    expect_same_results(reference, out);
    for (const auto& e : fs::directory_iterator(out))
      EXPECT_FALSE(e.path().extension() == ".part" || e.path().extension() == ".tmp") << e.path();
  }
}

TEST_F(Resume, SigtermWritesACheckpointThatResumes) {
  // Long enough that the signal comes while it steps (0.06 s took 0.5 s of wall time after the sixth speed round).
  const double duration = 0.15;
  const fs::path reference = dir_ / "reference", out = dir_ / "terminated";
  ASSERT_EQ(run(run_args(reference, duration), log_), 0) << read(log_);
  const pid_t pid = start(run_args(out, duration), log_);
  while (!fs::exists(out / "timeseries.csv.part")) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  ::kill(pid, SIGTERM);
  ASSERT_EQ(wait_status(pid), 3) << "distinct exit status after SIGTERM\n" << read(log_);
  EXPECT_NE(read(log_).find("sedem resume"), std::string::npos) << read(log_);
  ASSERT_TRUE(fs::exists(out / "checkpoint.h5"));
  EXPECT_FALSE(fs::exists(out / "summary.json")) << "an interrupted run has no summary";
  ASSERT_EQ(run({"resume", out.string(), "--quiet", "--threads", "1"}, log_), 0) << read(log_);
  expect_same_results(reference, out);
}

TEST_F(Resume, ExtendingAFinishedRunEqualsTheLongerRun) {
  const fs::path longer = dir_ / "longer", extended = dir_ / "extended";
  ASSERT_EQ(run(run_args(longer, 0.03), log_), 0) << read(log_);
  ASSERT_EQ(run(run_args(extended, 0.015), log_), 0) << read(log_);
  ASSERT_EQ(run({"resume", extended.string(), "--until", "0.03", "--quiet"}, log_), 0) << read(log_);
  expect_same_results(longer, extended);
  // A finished run is not resumed without --until, and run refuses its directory without --force.
  EXPECT_EQ(run({"resume", extended.string(), "--quiet"}, log_), 2);
  EXPECT_EQ(run(run_args(extended, 0.03), log_), 2);
}

TEST_F(Resume, OneAndTwoThreadsAcrossAResumeAreBitwiseIdentical) {
  // 1500 particles, with the serial threshold lowered so that two threads really split the loops.
  setenv("SEDEM_SERIAL_BELOW", "256", 1);
  struct Restore {
    ~Restore() { unsetenv("SEDEM_SERIAL_BELOW"); }
  } restore;
  auto args = [&](const fs::path& out, double duration, int threads) {
    auto a = run_args(out, duration, threads);
    a.insert(a.end(), {"--set", "domain.height=8e-3"});
    return a;
  };
  const fs::path one = dir_ / "one", mixed = dir_ / "mixed";
  ASSERT_EQ(run(args(one, 0.004, 1), log_), 0) << read(log_);
  auto fixed = [](std::vector<std::string> a) {  // two threads throughout (not a size the run chooses), one team
    a.insert(a.end(), {"--fixed-threads", "--ranks", "1"});
    return a;
  };
  ASSERT_EQ(run(fixed(args(mixed, 0.002, 2)), log_), 0) << read(log_);
  ASSERT_EQ(run(fixed({"resume", mixed.string(), "--until", "0.004", "--quiet", "--threads", "2"}), log_), 0)
      << read(log_);
  expect_same_results(one, mixed);
}

TEST_F(Resume, ARunThatChoosesItsThreadsStepsOnBothSizesAndKeepsTheBits) {
  // Without --fixed-threads a run on two threads measures one thread as well (parallel/thread_tuner.hpp) and steps
  // on the faster: the results are those of one thread, and summary.json says how long it stepped on each size.
  setenv("SEDEM_SERIAL_BELOW", "256", 1);
  struct Restore {
    ~Restore() { unsetenv("SEDEM_SERIAL_BELOW"); }
  } restore;
  auto args = [&](const fs::path& out, int threads) {
    auto a = run_args(out, 0.03, threads);  // about 0.8 s of wall time here: a window on each size and more
    a.insert(a.end(), {"--set", "domain.height=8e-3", "--ranks", "1"});  // one team (the demo would step as ranks)
    return a;
  };
  const fs::path one = dir_ / "one", tuned = dir_ / "tuned";
  ASSERT_EQ(run(args(one, 1), log_), 0) << read(log_);
  ASSERT_EQ(run(args(tuned, 2), log_), 0) << read(log_);
  expect_same_results(one, tuned);
  const std::string summary = read(tuned / "summary.json");
  EXPECT_NE(summary.find("\"threads\": 2"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"thread_seconds\": {\n    \"1\": "), std::string::npos) << summary;
  EXPECT_NE(summary.find("\n    \"2\": "), std::string::npos) << summary;
  EXPECT_EQ(read(one / "summary.json").find("thread_seconds"), std::string::npos) << "one thread: nothing to choose";
  // --fixed-threads: two threads throughout, nothing chosen.
  const fs::path fixed = dir_ / "fixed";
  auto a = args(fixed, 2);
  a.push_back("--fixed-threads");
  ASSERT_EQ(run(a, log_), 0) << read(log_);
  expect_same_results(one, fixed);
  EXPECT_EQ(read(fixed / "summary.json").find("thread_seconds"), std::string::npos) << read(fixed / "summary.json");
}

TEST_F(Resume, RotatingRunAcrossAResumeWithOneAndTwoThreadsIsBitwiseIdentical) {
  // A settled, frictional, adhesive bed of 902 spheres that rotate, with rolling and twisting resistance (its tilted
  // gravity shears it): one thread throughout, against two threads stopped half-way and resumed. The checkpoint
  // carries omega, the torques and the rolling and twisting springs (format 5).
  setenv("SEDEM_SERIAL_BELOW", "128", 1);
  struct Restore {
    ~Restore() { unsetenv("SEDEM_SERIAL_BELOW"); }
  } restore;
  auto args = [&](const fs::path& out, double duration, int threads) {
    return std::vector<std::string>{"run",
                                    (fs::path(SEDEM_SOURCE_DIR) / "tests" / "mpi" / "bed.toml").string(),
                                    "--output",
                                    out.string(),
                                    "--set",
                                    "run.duration=" + std::to_string(duration),
                                    "--set",
                                    "contact.rotation=true",
                                    "--set",
                                    "material.rolling_friction=0.1",
                                    "--set",
                                    "material.twisting_friction=0.05",
                                    "--quiet",
                                    "--threads",
                                    std::to_string(threads),
                                    "--fixed-threads",
                                    "--ranks",
                                    "1"};
  };
  const fs::path one = dir_ / "one", mixed = dir_ / "mixed";
  ASSERT_EQ(run(args(one, 2e-4, 1), log_), 0) << read(log_);
  ASSERT_EQ(run(args(mixed, 1e-4, 2), log_), 0) << read(log_);
  ASSERT_EQ(
      run({"resume", mixed.string(), "--until", "2e-4", "--quiet", "--threads", "2", "--fixed-threads", "--ranks", "1"},
          log_),
      0)
      << read(log_);
  expect_same_results(one, mixed);
  EXPECT_NE(read(one / "particles_final.csv").find("wz[rad/s]"), std::string::npos);
}

TEST_F(Resume, CorruptedCheckpointIsRefused) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(run(run_args(out, 0.005), log_), 0) << read(log_);
  const fs::path file = out / "checkpoint.h5";
  // Locate the data of /system/x and flip one byte in it.
  haddr_t offset = HADDR_UNDEF;
  {
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, "system/x", H5P_DEFAULT);
    const hsize_t origin[1] = {0};
    unsigned mask = 0;
    hsize_t size = 0;
    ASSERT_GE(H5Dget_chunk_info_by_coord(d, origin, &mask, &offset, &size), 0);
    H5Dclose(d);
    H5Fclose(f);
  }
  ASSERT_NE(offset, HADDR_UNDEF);
  {
    std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
    io.seekg(static_cast<std::streamoff>(offset + 16));
    char c = 0;
    io.read(&c, 1);
    c = static_cast<char>(c ^ 0x5a);
    io.seekp(static_cast<std::streamoff>(offset + 16));
    io.write(&c, 1);
  }
  fs::remove(log_);
  EXPECT_EQ(run({"resume", out.string(), "--until", "0.01", "--quiet"}, log_), 1);
  const std::string msg = read(log_);
  EXPECT_NE(msg.find("system/x"), std::string::npos) << msg;
  EXPECT_NE(msg.find("corrupted"), std::string::npos) << msg;
  // A truncated file is refused too.
  fs::resize_file(file, fs::file_size(file) / 2);
  fs::remove(log_);
  EXPECT_EQ(run({"resume", out.string(), "--until", "0.01", "--quiet"}, log_), 1);
  EXPECT_NE(read(log_).find("checkpoint"), std::string::npos) << read(log_);
}

}  // namespace
