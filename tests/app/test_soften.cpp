// `sedem soften` end to end: the rescaled keys of the written file, the round trip at the same E, the table of groups
// (the Bond number changed and the capture number kept at E = 1e6), refusals that write nothing, and `check`'s table.
#include <gtest/gtest.h>

#include "read_file.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "scenario/loader.hpp"

namespace {
namespace fs = std::filesystem;
using sedem::test::read;

struct Result {
  int status;
  std::string output;
};

class Soften : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sedem_soften_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    scenario_ = dir_ / "tiny.toml";
    std::ofstream(scenario_) << kScenario;
  }
  void TearDown() override { fs::remove_all(dir_); }

  Result sedem(const std::string& args) const {
    const fs::path log = dir_ / "log.txt";
    const std::string cmd = std::string(SEDEM_BINARY) + " " + args + " > '" + log.string() + "' 2>&1";
    const int rc = std::system(cmd.c_str());
    const std::string out = read(log);
    fs::remove(log);
    return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
  }
  // The table row of `symbol` in an output (empty if none).
  static std::string row(const std::string& output, const std::string& symbol) {
    std::istringstream lines(output);
    for (std::string line; std::getline(lines, line);)
      if (line.rfind("  " + symbol + " ", 0) == 0) return line;
    return {};
  }

  static constexpr const char* kScenario = R"(# a tiny adhesive piston case at the paper's E
[run]
duration = 0.01
seed = 3
[domain]
width = 5e-4
height = 1e-3
[material]
youngs_modulus = 1e11   # E [Pa]
adhesion = 100          # K_ad [N/m]
[[species]]
radius = 5e-5
count = 10
[piston]
mode = "darcy"
[output]
timeseries_interval = 1e-3
)";
  fs::path dir_, scenario_;
};

TEST_F(Soften, RescalesAdhesionThePistonAndKeepsTheRest) {
  const fs::path out = dir_ / "soft.toml";
  const Result r = sedem("soften " + scenario_.string() + " --modulus 1e6 --output " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const sedem::Scenario s = sedem::load_scenario(out.string()).scenario;
  const double f = 1e-5, fa = std::pow(f, 0.4);
  EXPECT_EQ(s.material.youngs_modulus, 1e6);
  EXPECT_NEAR(s.material.adhesion, 100 * fa, 1e-13 * 100 * fa);  // K_ad ~ E^(2/5)
  EXPECT_NEAR(s.bottom_adhesion, 100 * fa, 1e-13 * 100 * fa);
  EXPECT_NEAR(s.piston_pressure, 1e6 * f, 1e-9);       // the default 1 MPa, added
  EXPECT_NEAR(s.filter_resistance, 4.4e11 * f, 1e-3);  // so the free piston speed is the same
  EXPECT_EQ(s.chatter_guard, 0.0);                     // kept: a case and its twin make one choice
  EXPECT_EQ(s.switch_band, 1e-4);
  const std::string text = read(out);
  EXPECT_NE(text.find("# Softened by `sedem soften`"), std::string::npos);
  const std::size_t at = text.find("\nadhesion = ");
  ASSERT_NE(at, std::string::npos) << text;
  const std::string line = text.substr(at + 1, text.find('\n', at + 1) - at - 1);
  EXPECT_EQ(line.find("100"), std::string::npos) << line;
  EXPECT_NE(line.find("  # K_ad [N/m]"), std::string::npos) << "replaced in place, comment kept: " << line;
  EXPECT_NE(text.find("[piston]\npressure = "), std::string::npos) << "added under its header:\n" << text;
  // The table: the Bond number changes as f^(2/5), capture is kept.
  EXPECT_NE(row(r.output, "Bo").find("CHANGED"), std::string::npos) << r.output;
  EXPECT_NE(row(r.output, "Ca").find("kept"), std::string::npos) << r.output;
  EXPECT_NE(row(r.output, "delta_P/r").find("kept"), std::string::npos) << r.output;
  EXPECT_NE(row(r.output, "F_ad").find(" N "), std::string::npos) << "units in the table: " << r.output;
}

TEST_F(Soften, SofteningToTheSameModulusChangesNothing) {
  const fs::path out = dir_ / "same.toml";
  const Result r = sedem("soften " + scenario_.string() + " --modulus 1e11 --output " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read(out), read(scenario_));
  std::istringstream lines(r.output);
  int groups = 0;
  for (std::string line; std::getline(lines, line);) {
    EXPECT_EQ(line.find("CHANGED"), std::string::npos) << line;
    groups += line.find(" kept") != std::string::npos;
  }
  EXPECT_EQ(groups, 8);
}

TEST_F(Soften, TheDefaultOutputIsBesideTheFileAndNeverReplacedWithoutForce) {
  const fs::path out = dir_ / "tiny-E5e8.toml";
  ASSERT_EQ(sedem("soften " + scenario_.string() + " --modulus 5e8").status, 0);
  ASSERT_TRUE(fs::exists(out));
  std::ofstream(out) << "# mine\n";
  const Result again = sedem("soften " + scenario_.string() + " --modulus 5e8");
  EXPECT_EQ(again.status, 2);
  EXPECT_NE(again.output.find("exists"), std::string::npos) << again.output;
  EXPECT_EQ(read(out), "# mine\n");
  ASSERT_EQ(sedem("soften " + scenario_.string() + " --modulus 5e8 --force").status, 0);
  EXPECT_NE(read(out).find("youngs_modulus = 5e8"), std::string::npos);
  for (const auto& e : fs::directory_iterator(dir_)) EXPECT_NE(e.path().extension(), ".tmp") << e.path();
}

TEST_F(Soften, BadInputNamesTheValueAndWritesNothing) {
  const fs::path out = dir_ / "never.toml";
  const Result modulus = sedem("soften " + scenario_.string() + " --modulus -3 --output " + out.string());
  EXPECT_EQ(modulus.status, 2);
  EXPECT_NE(modulus.output.find("--modulus -3: expected Young's modulus E_soft in (0, inf) (Pa)"), std::string::npos)
      << modulus.output;
  std::ofstream(dir_ / "bad.toml") << std::string(kScenario) + "[contact]\nfriction_cap = \"sticky\"\n";
  const Result key = sedem("soften " + (dir_ / "bad.toml").string() + " --modulus 1e6 --output " + out.string());
  EXPECT_EQ(key.status, 2);
  EXPECT_NE(key.output.find("bad.toml:19:16: [contact] friction_cap = \"sticky\": expected one of \"elastic\", "
                            "\"net\", \"thornton\""),
            std::string::npos)
      << key.output;
  std::ofstream(dir_ / "dlvo.toml") << "[material.dlvo]\nhamaker = 1e-20\n[[species]]\nradius = 5e-5\ncount = 5\n";
  const Result dlvo = sedem("soften " + (dir_ / "dlvo.toml").string() + " --modulus 1e6 --output " + out.string());
  EXPECT_EQ(dlvo.status, 2);
  EXPECT_NE(dlvo.output.find("dlvo.toml:1:1: [material.dlvo]: sedem soften rescales K_ad"), std::string::npos)
      << dlvo.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(Soften, AnInsertionFileStillResolvesFromAnotherDirectory) {
  fs::create_directories(dir_ / "beds" / "soft");
  std::ofstream(dir_ / "beds" / "bed.csv") << "x,y,z,radius\n2.5e-4,2.5e-4,1e-4,5e-5\n";
  std::ofstream(dir_ / "beds" / "bed.toml") << "[insertion]\nmode = \"file\"\nfile = \"bed.csv\"\n[domain]\nwidth = "
                                               "5e-4\nheight = 1e-3\n[time_step]\nmode = \"fixed\"\nvalue = 1e-8\n";
  const fs::path out = dir_ / "beds" / "soft" / "bed.toml";
  const Result r = sedem("soften " + (dir_ / "beds" / "bed.toml").string() + " --modulus 1e7 --output " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string text = read(out);
  EXPECT_NE(text.find("file = \"../bed.csv\""), std::string::npos) << text;
  const sedem::Scenario s = sedem::load_scenario(out.string()).scenario;
  EXPECT_NEAR(s.dt_value, 1e-8 * std::pow(1e-4, -0.4), 1e-20);  // a fixed dt follows the contact time
  EXPECT_EQ(sedem("check " + out.string()).status, 0);
}

TEST_F(Soften, CheckPrintsTheGroupsWithUnits) {
  const Result r = sedem("check " + scenario_.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("dimensionless groups"), std::string::npos) << r.output;
  EXPECT_NE(row(r.output, "Bo").find("Bond number F_ad/w_b"), std::string::npos) << r.output;
  EXPECT_NE(row(r.output, "P").find(" Pa "), std::string::npos) << r.output;
  EXPECT_NE(row(r.output, "Ca").find(" 1 "), std::string::npos) << r.output;
}

}  // namespace
