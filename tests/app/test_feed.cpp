// The continuous feed (issue 17): solids enter at the stated rate (within 1 % over the run, and never more than three
// particles' volume behind), placed without overlap in the entry layer; a run with a feed survives kill -9 and
// resume bit for bit; a feed is refused in MPI runs (tests/mpi) and when its layer cannot take the rate
// (tests/bad_input/115, 116).
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "demo_fixture.hpp"
#include "read_file.hpp"
#include "spawn.hpp"

namespace {
namespace fs = std::filesystem;
using sedem::test::read;
using sedem::test::start;
using sedem::test::wait_status;

constexpr const char* kFed = R"([run]
duration = 0.3
seed = 5
[domain]
width = 4e-4
height = 4e-3
lateral = "periodic"
[material]
youngs_modulus = 1e6
[[species]]
radius = 5e-5
volume_fraction = 0.05
[contact]
chatter_guard = 5
[output]
timeseries_interval = 0.01
checkpoint_interval = 0.05
[feed]
rate = 3e-9            # Q [m^3/s] of suspension
concentration = 0.1    # C_f: 3e-10 m^3/s of solids, 173 particles in 0.3 s
)";

std::vector<std::vector<double>> rows(const fs::path& csv, std::vector<std::string>& header) {
  std::istringstream in(read(csv));
  std::string line;
  std::getline(in, line);
  std::stringstream h(line);
  for (std::string f; std::getline(h, f, ',');) header.push_back(f.substr(0, f.find('[')));
  std::vector<std::vector<double>> out;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream f(line);
    for (std::string x; std::getline(f, x, ',');) r.push_back(std::stod(x));
    out.push_back(r);
  }
  return out;
}

class Feed : public sedem::test::DemoRunTest {
 protected:
  Feed() : DemoRunTest("sedem_feed_") {}
  void SetUp() override {
    DemoRunTest::SetUp();
    std::ofstream(dir_ / "fed.toml") << kFed;
  }
  std::vector<std::string> args(const fs::path& out) const {
    return {"run", (dir_ / "fed.toml").string(), "--output", out.string(), "--threads", "1", "--quiet"};
  }
};

TEST_F(Feed, AddsSolidsAtTheStatedRate) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(wait_status(start(args(out), log_)), 0) << read(log_);
  std::vector<std::string> h;
  const auto t = rows(out / "timeseries.csv", h);
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(h.begin(), h.end(), name) - h.begin());
  };
  ASSERT_LT(col("fed_volume"), h.size());
  const double solids_rate = 0.1 * 3e-9, particle = 4.0 / 3.0 * M_PI * 1.25e-13;  // [m^3/s], [m^3]
  for (const auto& r : t) {
    const double due = solids_rate * r[col("time")];
    EXPECT_LE(r[col("fed_volume")], due * (1 + 1e-9)) << "t = " << r[col("time")];  // never ahead
    // at most three particles behind (in a crowded layer a placement may wait some steps for room)
    EXPECT_GT(r[col("fed_volume")], due - 3 * particle * (1 + 1e-9)) << "t = " << r[col("time")];
    EXPECT_NEAR(r[col("particles")] - t.front()[col("particles")], r[col("fed_volume")] / particle, 1e-6);
    EXPECT_LT(r[col("max_overlap_ratio")], 0.05);  // placed without overlap (the bed's own contacts load it)
  }
  const auto& last = t.back();
  EXPECT_NEAR(last[col("fed_volume")], solids_rate * 0.3, 0.01 * solids_rate * 0.3);  // within 1 % (173 particles)
  EXPECT_GT(last[col("particles")] - t.front()[col("particles")], 150);
}

TEST_F(Feed, SurvivesKillNineAndResume) {
  const fs::path reference = dir_ / "reference", out = dir_ / "killed";
  ASSERT_EQ(wait_status(start(args(reference), log_)), 0) << read(log_);
  pid_t pid = start(args(out), log_, sedem::test::Log::kAppend);
  for (int round = 0; round < 2; ++round) {
    while (!fs::exists(out / "checkpoint.h5")) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(300 + 400 * round));
    if (!sedem::test::kill_nine(pid, out)) {
      pid = -1;
      break;
    }
    pid = start({"resume", out.string(), "--quiet", "--threads", "1"}, log_, sedem::test::Log::kAppend);
  }
  if (pid > 0) ASSERT_EQ(wait_status(pid), 0) << read(log_);
  for (const char* f : {"particles_final.csv", "timeseries.csv"})
    EXPECT_TRUE(read(reference / f) == read(out / f)) << f << " differs";
}

}  // namespace
