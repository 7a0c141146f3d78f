// `sedem sweep` end to end: the member directories and the aggregates, resuming (skipped and checkpointed
// members), refusal of bad input and of occupied directories, a failed member, and the statistics helpers.
#include <gtest/gtest.h>

#include "read_file.hpp"
#include "spawn.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/sweep.hpp"

extern char** environ;

namespace {
namespace fs = std::filesystem;

using sedem::test::read;
using sedem::test::start;
using sedem::test::wait_status;
using Row = std::map<std::string, std::string>;

// A CSV file without quoted cells as rows of column -> text.
std::vector<Row> read_csv(const fs::path& path) {
  std::stringstream in(read(path));
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    return cells;
  };
  std::string line;
  std::getline(in, line);
  const auto header = split(line);
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    EXPECT_EQ(cells.size(), header.size()) << line;
    Row r;
    for (std::size_t k = 0; k < header.size() && k < cells.size(); ++k) r[header[k]] = cells[k];
    rows.push_back(r);
  }
  return rows;
}

class Sweep : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sedem_sweep_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    log_ = dir_ / "log.txt";
    scenario_ = dir_ / "tiny.toml";
    std::ofstream(scenario_) << R"(# 40 soft particles settling for a few milliseconds
[run]
duration = 0.005
[domain]
width = 5e-4
height = 1e-3
[material]
youngs_modulus = 1e6
[[species]]
radius = 5e-5
count = 40
[output]
timeseries_interval = 1e-3
snapshot_interval = 5e-3
)";
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  int sweep(std::vector<std::string> args) {
    args.insert(args.begin(), {"sweep", scenario_.string()});
    return wait_status(start(args, log_));
  }
  fs::path dir_, log_, scenario_;
};

TEST_F(Sweep, GridOfTwoValuesAndTwoSeedsAggregatesAndResumes) {
  const fs::path out = dir_ / "grid";
  const std::vector<std::string> args = {
      "--set", "material.youngs_modulus=1e6,2e6", "--seeds", "2", "--jobs", "2", "--output", out.string()};
  ASSERT_EQ(sweep(args), 0) << read(log_);
  const std::string log = read(log_);
  EXPECT_NE(log.find("sweep: 4 members (2 points x 2 seeds), 2 jobs x 1 thread"), std::string::npos) << log;
  EXPECT_NE(log.find("member 4/4"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(out / "sweep.json"));
  std::map<std::string, fs::file_time_type> written;
  for (const char* value : {"1e6", "2e6"})
    for (const char* seed : {"seed_1", "seed_2"}) {
      const fs::path member = out / (std::string("material.youngs_modulus=") + value) / seed;
      ASSERT_TRUE(fs::exists(member / "summary.json")) << member;
      EXPECT_TRUE(fs::exists(member / "scenario.resolved.toml")) << member;
      written[member.string()] = fs::last_write_time(member / "summary.json");
    }
  // The seed reaches each member through run.seed: the two seeds of a point place their particles differently.
  EXPECT_NE(read(out / "material.youngs_modulus=1e6" / "seed_1" / "scenario.resolved.toml").find("seed = 1"),
            std::string::npos);
  EXPECT_NE(read(out / "material.youngs_modulus=1e6" / "seed_1" / "particles_final.csv"),
            read(out / "material.youngs_modulus=1e6" / "seed_2" / "particles_final.csv"));

  const auto members = read_csv(out / "sweep.csv");
  ASSERT_EQ(members.size(), 4u);
  // Every header cell names its unit: the swept key's from the schema, the summary's from its "units".
  EXPECT_EQ(members[0].at("material.youngs_modulus[Pa]"), "1e6");
  EXPECT_EQ(members[0].at("seed[1]"), "1");
  EXPECT_EQ(members[0].at("member[text]"), "material.youngs_modulus=1e6/seed_1");
  for (const char* column : {"time[s]", "kinetic_energy[J]", "max_overlap_ratio[1]", "wall_seconds[s]", "mean_dt[s]"})
    EXPECT_TRUE(members[0].count(column)) << column;

  const auto points = read_csv(out / "ensemble.csv");
  ASSERT_EQ(points.size(), 2u);
  for (const auto& point : points) {
    const std::string value = point.at("material.youngs_modulus[Pa]");
    EXPECT_EQ(point.at("n[1]"), "2");
    for (const auto& [key, unit] :
         {std::pair<std::string, std::string>{"kinetic_energy", "[J]"}, {"max_speed", "[m/s]"}, {"steps", "[1]"}}) {
      double sum = 0;
      for (const char* seed : {"seed_1", "seed_2"})
        sum += nlohmann::json::parse(
                   read(out / ("material.youngs_modulus=" + value) / seed / "summary.json"))["final"][key]
                   .get<double>();
      const double mean = std::stod(point.at(key + "_mean" + unit));
      EXPECT_NEAR(mean, sum / 2, 1e-9 * std::abs(sum)) << key << " at E = " << value;
      EXPECT_TRUE(point.count(key + "_std" + unit) && point.count(key + "_ci95" + unit)) << key;
    }
  }

  // The same command again: every member is skipped, nothing is rerun, the aggregates are rewritten.
  ASSERT_EQ(sweep(args), 0) << read(log_);
  EXPECT_NE(read(log_).find("4 finished (skipped)"), std::string::npos) << read(log_);
  EXPECT_EQ(read(log_).find("started"), std::string::npos) << read(log_);
  for (const auto& [member, time] : written) EXPECT_EQ(fs::last_write_time(fs::path(member) / "summary.json"), time);
  EXPECT_EQ(read_csv(out / "sweep.csv").size(), 4u);
  EXPECT_EQ(read_csv(out / "ensemble.csv").size(), 2u);
}

TEST_F(Sweep, BadValueExitsTwoAndCreatesNothing) {
  const fs::path out = dir_ / "never";
  EXPECT_EQ(sweep({"--set", "material.poisson_ratio=0.3,0.7", "--seeds", "2", "--output", out.string()}), 2);
  EXPECT_NE(read(log_).find("poisson_ratio = 0.7"), std::string::npos) << read(log_);
  EXPECT_FALSE(fs::exists(out));
  // The seed belongs to --seeds; malformed lists are refused before anything starts.
  EXPECT_EQ(sweep({"--set", "run.seed=1,2", "--seeds", "1", "--output", out.string()}), 2);
  EXPECT_NE(read(log_).find("--seeds"), std::string::npos) << read(log_);
  EXPECT_EQ(sweep({"--set", "material.adhesion=0,,100", "--seeds", "1", "--output", out.string()}), 2);
  EXPECT_EQ(sweep({"--set", "material.adhesion=0", "--output", out.string()}), 2) << "no seeds";
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(Sweep, OtherDefinitionIsRefusedWithoutForce) {
  const fs::path out = dir_ / "sweep";
  ASSERT_EQ(sweep({"--seeds", "1", "--output", out.string()}), 0) << read(log_);
  ASSERT_TRUE(fs::exists(out / "seed_1" / "summary.json"));
  const std::string definition = read(out / "sweep.json");
  EXPECT_EQ(sweep({"--seed-list", "1,2", "--output", out.string()}), 2);
  EXPECT_NE(read(log_).find("other seeds"), std::string::npos) << read(log_);
  EXPECT_NE(read(log_).find("--force"), std::string::npos) << read(log_);
  EXPECT_EQ(read(out / "sweep.json"), definition) << "a refused sweep changes nothing";
  EXPECT_FALSE(fs::exists(out / "seed_2"));
  // A directory that holds something else is refused too.
  fs::create_directories(dir_ / "other");
  std::ofstream(dir_ / "other" / "notes.txt") << "mine\n";
  EXPECT_EQ(sweep({"--seeds", "1", "--output", (dir_ / "other").string()}), 2);
  EXPECT_NE(read(log_).find("holds no sweep"), std::string::npos) << read(log_);
}

TEST_F(Sweep, FailedMemberIsReportedAndTheOthersAggregated) {
  // With --force the sweep runs in a directory that is not a sweep; a file where seed_2's directory should go
  // makes that member fail (its `sedem run` refuses the output), while seed_1 runs.
  const fs::path out = dir_ / "mixed";
  fs::create_directories(out);
  std::ofstream(out / "seed_2") << "in the way\n";
  EXPECT_EQ(sweep({"--seeds", "2", "--jobs", "2", "--output", out.string(), "--force"}), 1) << read(log_);
  const std::string log = read(log_);
  EXPECT_NE(log.find("member 2/2 (seed 2) failed after"), std::string::npos) << log;
  EXPECT_NE(log.find("with exit status 2"), std::string::npos) << log;
  EXPECT_NE(log.find("exists and is not a directory"), std::string::npos) << "the member's own message" << log;
  const auto members = read_csv(out / "sweep.csv");
  ASSERT_EQ(members.size(), 1u);
  EXPECT_EQ(members[0].at("member[text]"), "seed_1");
  const auto points = read_csv(out / "ensemble.csv");
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].at("n[1]"), "1");
  EXPECT_EQ(points[0].at("kinetic_energy_std[J]"), "nan") << "one seed has no spread";
}

TEST_F(Sweep, SigtermStopsTheMembersAndTheSameCommandContinuesThem) {
  const fs::path out = dir_ / "stopped";
  // About 1 s of CPU time: long enough to be caught running.
  const std::vector<std::string> args = {"sweep", scenario_.string(), "--set",     "run.duration=0.2", "--seeds",
                                         "1",     "--output",         out.string()};
  const fs::path member = out / "run.duration=0.2" / "seed_1";
  const pid_t pid = start(args, log_);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!fs::exists(member / "timeseries.csv.part") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ::kill(pid, SIGTERM);  // the sweep only: it passes the signal on to its member
  ASSERT_EQ(wait_status(pid), 3) << read(log_);
  EXPECT_NE(read(log_).find("interrupted after"), std::string::npos) << read(log_);
  ASSERT_TRUE(fs::exists(member / "checkpoint.h5"));
  EXPECT_FALSE(fs::exists(member / "summary.json"));
  // The same command continues the member from its checkpoint (`sedem resume`) to the end.
  ASSERT_EQ(wait_status(start(args, log_)), 0) << read(log_);
  EXPECT_NE(read(log_).find("1 to continue from a checkpoint"), std::string::npos) << read(log_);
  EXPECT_NE(read(log_).find("continued from its checkpoint"), std::string::npos) << read(log_);
  EXPECT_TRUE(fs::exists(member / "summary.json"));
  EXPECT_EQ(read_csv(out / "sweep.csv").size(), 1u);
}

TEST_F(Sweep, SplitsListsAndComputesStatistics) {
  using sedem::app::split_set_values;
  EXPECT_EQ(split_set_values("1, 2,3e-5"), (std::vector<std::string>{"1", "2", "3e-5"}));
  EXPECT_EQ(split_set_values("[0,7],[1, 2]"), (std::vector<std::string>{"[0,7]", "[1, 2]"}));
  EXPECT_EQ(split_set_values("\"a,b\",c"), (std::vector<std::string>{"\"a,b\"", "c"}));
  EXPECT_EQ(split_set_values("100"), (std::vector<std::string>{"100"}));
  const std::vector<double> v{1, 2, 3};
  const auto s = sedem::app::ensemble_stats(v);
  EXPECT_DOUBLE_EQ(s.mean, 2);
  EXPECT_DOUBLE_EQ(s.std, 1);
  EXPECT_NEAR(s.ci95, 4.302652730 / std::sqrt(3.0), 1e-9);
  const std::vector<double> one{5};
  EXPECT_TRUE(std::isnan(sedem::app::ensemble_stats(one).ci95));
  // t_{0.975, dof} (Abramowitz & Stegun, Table 26.10, and its asymptote): smooth through 30 -> 31 degrees of freedom
  // (a table that stopped at 30 stepped to 1.96 there, a 4 % error).
  EXPECT_NEAR(sedem::app::student_t95(1), 12.70620474, 1e-7);
  EXPECT_NEAR(sedem::app::student_t95(30), 2.042272456, 1e-8);
  EXPECT_NEAR(sedem::app::student_t95(31), 2.039513446, 1e-8);
  EXPECT_NEAR(sedem::app::student_t95(100), 1.983971519, 1e-8);
  EXPECT_TRUE(std::isnan(sedem::app::student_t95(0)));
}

}  // namespace
