// Faults: a numerical blow-up stops the run naming step, time, particle and cause; an unwritable output directory
// and a full disk stop it cleanly; in every case no output file is left half-written under its final name.
#include <gtest/gtest.h>

#include "read_file.hpp"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {
namespace fs = std::filesystem;

using sedem::test::read;

// Runs sedem with the given arguments, output captured in `log`, optionally under a file-size limit [bytes].
int sedem(const std::vector<std::string>& args, const fs::path& log, rlim_t file_size_limit = RLIM_INFINITY) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (file_size_limit != RLIM_INFINITY) {
      rlimit lim{file_size_limit, file_size_limit};
      setrlimit(RLIMIT_FSIZE, &lim);
    }
    std::freopen(log.c_str(), "w", stdout);
    dup2(fileno(stdout), 2);
    std::vector<std::string> all{SEDEM_BINARY};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

class Faults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sedem_faults_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    log_ = dir_ / "log.txt";
    demo_ = (fs::path(SEDEM_SOURCE_DIR) / "examples" / "demo.toml").string();
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  void expect_nothing_half_written(const fs::path& out) const {
    for (const char* f : {"summary.json", "particles_final.csv", "timeseries.csv", "tracks.csv"})
      EXPECT_FALSE(fs::exists(out / f)) << f << " exists under its final name after a failed run";
  }
  fs::path dir_, log_;
  std::string demo_;
};

TEST_F(Faults, BlowUpNamesStepTimeParticleAndCause) {
  const fs::path out = dir_ / "run";
  // A fixed dt 1000x the contact time at E = 1e11: the first contacts overlap far beyond 5 % of r.
  const int status = sedem({"run", demo_, "-o", out.string(), "-q", "--set", "material.youngs_modulus=1e11", "--set",
                            "time_step.mode=fixed", "--set", "time_step.value=2e-5", "--set", "run.duration=0.3"},
                           log_);
  const std::string msg = read(log_);
  EXPECT_EQ(status, 1) << msg;
  for (const char* s : {"numerical fault at step", "t = ", "particle id", "likely cause", "time step"})
    EXPECT_NE(msg.find(s), std::string::npos) << s << "\n" << msg;
  expect_nothing_half_written(out);
}

TEST_F(Faults, SoftAdhesiveContactsAreReportedAsTooSoft) {
  const fs::path out = dir_ / "run";
  // K_ad = 100 N/m needs E >= 4e9 Pa (PHYSICS §9); at E = 1e6 Pa adhesion pulls spheres deep into each other.
  const int status = sedem(
      {"run", demo_, "-o", out.string(), "-q", "--set", "material.adhesion=100", "--set", "run.duration=0.2"}, log_);
  const std::string msg = read(log_);
  EXPECT_EQ(status, 1) << msg;
  EXPECT_NE(msg.find("overlap"), std::string::npos) << msg;
  EXPECT_NE(msg.find("E too soft"), std::string::npos) << msg;
  expect_nothing_half_written(out);
}

TEST_F(Faults, UnwritableOutputDirectoryIsRefusedBeforeTheRun) {
  std::ofstream(dir_ / "a_file") << "not a directory\n";
  const fs::path out = dir_ / "a_file" / "run";
  EXPECT_EQ(sedem({"run", demo_, "-o", out.string(), "-q"}, log_), 1);
  EXPECT_NE(read(log_).find("cannot create output directory"), std::string::npos) << read(log_);
}

TEST_F(Faults, FullDiskStopsCleanlyAndKeepsTheCheckpoint) {
  const fs::path out = dir_ / "run";
  // Files may not grow beyond 300 kB: every checkpoint (~150 kB for these 191 particles) fits, but the time series,
  // sampled every 1e-5 s (~5000 rows of ~115 bytes, 575 kB), outgrows the limit during the run.
  const int status = sedem(
      {"run", demo_, "-o", out.string(), "-q", "--set", "run.duration=0.05", "--set", "output.checkpoint_interval=0.01",
       "--set", "output.timeseries_interval=1e-5", "--set", "domain.height=1e-3", "--set", "output.track=[0]"},
      log_, 300000);
  const std::string msg = read(log_);
  EXPECT_EQ(status, 1) << msg;
  EXPECT_NE(msg.find("File too large"), std::string::npos) << msg;
  expect_nothing_half_written(out);
  ASSERT_TRUE(fs::exists(out / "checkpoint.h5")) << "the last good checkpoint is kept";
  EXPECT_EQ(sedem({"resume", out.string(), "-q"}, log_), 0) << read(log_);  // and resumes once there is room
  EXPECT_TRUE(fs::exists(out / "summary.json"));
}

}  // namespace
