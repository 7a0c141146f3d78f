// Staged protocols end to end (issue 17): a stage changes what it names at its time or condition and nothing else,
// its start is in the time series (a `stage` column and a row at its first instant) and the log, a piston it starts
// sits on the packing, a ramp is linear, `sedem check` prints the plan, and the plan survives kill -9 and resume
// bit for bit. The scenario is tests/app/staged.toml.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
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

const fs::path kStaged = fs::path(SEDEM_SOURCE_DIR) / "tests" / "app" / "staged.toml";

// timeseries.csv as a header and rows of text fields.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t column(const std::string& name) const {
    for (std::size_t k = 0; k < header.size(); ++k)
      if (header[k].substr(0, header[k].find('[')) == name) return k;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double value(std::size_t row, const std::string& name) const { return std::stod(rows[row][column(name)]); }
};
Table table(const fs::path& file) {
  Table t;
  std::istringstream in(read(file));
  auto split = [](const std::string& line) {
    std::vector<std::string> f;
    std::stringstream s(line);
    for (std::string x; std::getline(s, x, ',');) f.push_back(x);
    return f;
  };
  std::string line;
  std::getline(in, line);
  t.header = split(line);
  while (std::getline(in, line))
    if (!line.empty()) t.rows.push_back(split(line));
  return t;
}

class Stages : public sedem::test::DemoRunTest {
 protected:
  Stages() : DemoRunTest("sedem_stages_") {}
  int sedem(const std::vector<std::string>& args) { return wait_status(start(args, log_, sedem::test::Log::kAppend)); }
  std::vector<std::string> staged(const fs::path& out, const std::vector<std::string>& sets = {}) const {
    std::vector<std::string> a = {"run", kStaged.string(), "--output", out.string(), "--threads", "1"};
    for (const auto& s : sets) a.insert(a.end(), {"--set", s});
    return a;
  }
};

// Stage 2 starts at t = 0.3 s exactly: the rows before it are those of the same scenario without it; at 0.3 s there
// is a row with stage 2, the ramp rises linearly from 50 to 100 Pa over 0.02 s, and the tilt (with the adhesion
// the stage ends) drives the bed sideways.
TEST_F(Stages, AStageChangesWhatItNamesAtItsTime) {
  const fs::path with = dir_ / "with", without = dir_ / "without";
  // Stage 2 also ends the adhesion, so that the tilted bed slides (tan 0.3 > k_fr = 0.1).
  ASSERT_EQ(sedem(staged(with, {"stage.1.material.adhesion=0"})), 0) << read(log_);
  // The same protocol with its second stage (and so its third) out of the way, just before the end.
  ASSERT_EQ(sedem(staged(without, {"stage.1.start=0.39999", "stage.1.material.adhesion=0"})), 0) << read(log_);
  const Table a = table(with / "timeseries.csv"), b = table(without / "timeseries.csv");
  ASSERT_EQ(a.header, b.header);
  std::size_t before = 0, at = 0;
  for (std::size_t r = 0; r < a.rows.size() && a.value(r, "time") < 0.3; ++r) {
    EXPECT_EQ(a.rows[r], b.rows[r]) << "row " << r;  // bitwise the same until the stage
    before = r;
  }
  EXPECT_GT(before, 30u);
  at = before + 1;
  ASSERT_LT(at, a.rows.size());
  EXPECT_EQ(a.rows[at][a.column("time")], "0.3");  // the stage's first instant, exactly
  EXPECT_EQ(a.value(at, "stage"), 2);
  EXPECT_EQ(a.value(before, "stage"), 1);
  EXPECT_EQ(a.value(at, "piston_pressure"), 50);  // the ramp starts at the pressure before
  for (std::size_t r = at; r < a.rows.size(); ++r) {
    const double t = a.value(r, "time"), p = a.value(r, "piston_pressure");
    // t as the CSV prints it (10 digits): the line within 2500 Pa/s x 5e-11 s
    if (t < 0.32) EXPECT_NEAR(p, 50 + 50 * (t - 0.3) / 0.02, 2e-7) << "t = " << t;
    if (t >= 0.32 && t < 0.33) EXPECT_EQ(p, 100) << "t = " << t;
    if (t >= 0.33) {
      EXPECT_EQ(p, 0) << "t = " << t;  // stage 3 after the hold of 0.03 s
      EXPECT_EQ(a.value(r, "stage"), 3);
    }
  }
  EXPECT_NE(read(log_).find("stage 2 'tilt' of 3 begins at t = 0.3 s (at its start time)"), std::string::npos)
      << read(log_);
  EXPECT_NE(read(log_).find("stage 3 'unload' of 3 begins at t = 0.33 s (after the hold before it)"), std::string::npos);
  // The tilt moved the particles along +x: a mean x-velocity of the bed the untilted run does not have.
  const auto mean_vx = [](const fs::path& run) {
    const Table t = table(run / "particles_final.csv");
    double sum = 0;
    for (std::size_t r = 0; r < t.rows.size(); ++r) sum += t.value(r, "vx");
    return sum / static_cast<double>(t.rows.size());
  };
  const double sliding = mean_vx(with), still = mean_vx(without);  // 6.9e-4 and 1.1e-5 m/s
  EXPECT_GT(sliding, 1e-4);
  EXPECT_GT(sliding, 20 * std::abs(still));
}

// A stage that sets keys to the values they have changes no result: it begins after a step (its condition), so the
// steps are those of the run without it, and the System it reconfigures computes exactly what it computed.
TEST_F(Stages, AStageThatChangesNothingChangesNoResult) {
  const fs::path with = dir_ / "with", without = dir_ / "without";
  // Both: no piston, a no-op stage at t = 0.39999 s (the same shortened step in both runs).
  const std::vector<std::string> common = {"stage.0.piston.mode=none", "stage.1.gravity.tilt=0",
                                           "stage.1.piston.mode=none", "stage.2.piston.mode=none"};
  std::vector<std::string> a = common, b = common;
  // With: stage 1 when settled, setting adhesion and friction to their values; stage 2 at 0.39999 s.
  a.insert(a.end(), {"stage.0.material.adhesion=0.05", "stage.0.material.friction=0.1", "stage.1.start=0.39999"});
  // Without: stage 1 at 0.39999 s, stage 2 when settled after it (never: the run ends first).
  b.insert(b.end(), {"stage.0.start=0.39999", "stage.1.start=settled"});
  ASSERT_EQ(sedem(staged(with, a)), 0) << read(log_);
  EXPECT_NE(read(log_).find("stage 1 'press' of 3 begins at t = 0.1"), std::string::npos) << read(log_);
  ASSERT_EQ(sedem(staged(without, b)), 0) << read(log_);
  EXPECT_EQ(read(with / "particles_final.csv"), read(without / "particles_final.csv"));
  EXPECT_EQ(read(with / "tracks.csv"), read(without / "tracks.csv"));
}

// The piston stage 1 starts sits on the top of the packing (no filtrate yet), above the sediment and below L0.
TEST_F(Stages, APistonAStageStartsSitsOnThePacking) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(sedem(staged(out)), 0) << read(log_);
  const Table t = table(out / "timeseries.csv");
  std::size_t first = 0;
  while (first < t.rows.size() && t.value(first, "stage") < 1) ++first;
  ASSERT_LT(first, t.rows.size());
  EXPECT_TRUE(std::isnan(t.value(first - 1, "piston_position")));  // no piston before
  EXPECT_EQ(t.value(first, "filtrate_volume"), 0);
  EXPECT_GT(t.value(first, "piston_position"), t.value(first, "sediment_height"));
  EXPECT_LT(t.value(first, "piston_position"), t.value(first, "sediment_height") + 4 * 5e-5);
  EXPECT_GT(t.value(t.rows.size() - 1, "filtrate_volume"), 0);  // it pressed
  // The specific cake resistance is Kozeny–Carman's: alpha = 37.5 (1 - phi) / (rho_s r^2 phi^3) (r = 50 um).
  int cakes = 0;
  for (std::size_t r = first; r < t.rows.size(); ++r) {
    const double alpha = t.value(r, "specific_cake_resistance"), phi = t.value(r, "cake_porosity");
    if (!std::isfinite(alpha)) continue;
    ++cakes;
    EXPECT_NEAR(alpha, 37.5 * (1 - phi) / (2500 * 2.5e-9 * phi * phi * phi), 1e-6 * alpha) << "row " << r;
  }
  EXPECT_GT(cakes, 10);
}

// sedem plot draws the compression curve of a staged piston run and the realised size distribution.
TEST_F(Stages, PlotDrawsTheCompressionCurve) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(sedem(staged(out)), 0) << read(log_);
  ASSERT_EQ(sedem({"plot", out.string()}), 0) << read(log_);
  for (const char* figure : {"compression.png", "size_distribution.png", "piston.png"}) {
    const std::string png = read(out / "figures" / figure);
    EXPECT_EQ(png.substr(0, 4), "\x89PNG") << figure << "\n" << read(log_);
  }
}

TEST_F(Stages, CheckPrintsThePlan) {
  ASSERT_EQ(sedem({"check", kStaged.string()}), 0) << read(log_);
  const std::string log = read(log_);
  EXPECT_NE(log.find("stages: 3 after the scenario's own"), std::string::npos) << log;
  EXPECT_NE(log.find("stage 1 'press': when settled"), std::string::npos) << log;
  EXPECT_NE(log.find("the piston starts on the top of the packing"), std::string::npos) << log;
  EXPECT_NE(log.find("stage 2 'tilt': at t = 0.3 s; changes gravity.tilt = 0.3 rad, piston.pressure = 100.0 Pa"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("stage 3 'unload': 0.03 s after the stage before began"), std::string::npos) << log;
}

// Killed at random moments in any stage and resumed: the same files as the uninterrupted run.
TEST_F(Stages, PlanSurvivesKillNineAndResume) {
  const fs::path reference = dir_ / "reference";
  const std::vector<std::string> longer = {"run.duration=0.6", "stage.1.start=0.45"};
  ASSERT_EQ(sedem(staged(reference, longer)), 0) << read(log_);
  const Table t = table(reference / "timeseries.csv");
  EXPECT_EQ(t.value(t.rows.size() - 1, "stage"), 3);
  std::mt19937 rng(2024);
  std::uniform_int_distribution<int> delay_ms(100, 1200);
  for (int trial = 0; trial < 2; ++trial) {
    const fs::path out = dir_ / ("killed" + std::to_string(trial));
    std::vector<std::string> args = staged(out, longer);
    args.push_back("--quiet");
    pid_t pid = start(args, log_, sedem::test::Log::kAppend);
    for (int round = 0; round < 3; ++round) {
      while (!fs::exists(out / "checkpoint.h5")) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
      if (!sedem::test::kill_nine(pid, out)) {
        pid = -1;
        break;
      }
      pid = start({"resume", out.string(), "--quiet", "--threads", "1"}, log_, sedem::test::Log::kAppend);
    }
    if (pid > 0) ASSERT_EQ(wait_status(pid), 0) << read(log_);
    for (const char* f : {"particles_final.csv", "timeseries.csv", "tracks.csv", "snapshots.pvd"})
      EXPECT_TRUE(read(reference / f) == read(out / f)) << f << " differs in trial " << trial;
  }
}

}  // namespace
