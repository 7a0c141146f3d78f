// Test fixture of the app tests that run the demo into directories of their own: a fresh temporary folder per test
// (kept when the test fails), its log file, and the arguments of a short demo run.
#pragma once
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sedem::test {

class DemoRunTest : public ::testing::Test {
 protected:
  explicit DemoRunTest(std::string prefix) : prefix_(std::move(prefix)) {}
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / (prefix_ + std::to_string(::getpid()) + "_" +
                                                     ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    log_ = dir_ / "log.txt";
  }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  // `sedem run examples/demo.toml` into `out` for `duration` seconds on one thread, with extra `--set`s.
  std::vector<std::string> run_args(const std::string& out, double duration,
                                    const std::vector<std::string>& sets = {}) const {
    std::vector<std::string> a = {"run",
                                  (std::filesystem::path(SEDEM_SOURCE_DIR) / "examples" / "demo.toml").string(),
                                  "--output",
                                  out,
                                  "--quiet",
                                  "--threads",
                                  "1",
                                  "--set",
                                  "run.duration=" + std::to_string(duration)};
    for (const auto& s : sets) a.insert(a.end(), {"--set", s});
    return a;
  }
  std::string prefix_;
  std::filesystem::path dir_, log_;
};

}  // namespace sedem::test
