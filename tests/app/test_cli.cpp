// The sedem command line end to end: outputs of `run`, refusal of bad input and of occupied directories,
// `check`, `validate`'s exit status contract, and the README's scenario reference being current.
#include <gtest/gtest.h>

#include "read_file.hpp"

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/run_loop.hpp"
#include "scenario/loader.hpp"

namespace {
namespace fs = std::filesystem;

struct Result {
  int status;
  std::string output;
};

Result sedem(const std::string& args) {
  const fs::path log = fs::temp_directory_path() / ("sedem_cli_" + std::to_string(::getpid()) + ".log");
  const std::string cmd = std::string(SEDEM_BINARY) + " " + args + " > '" + log.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  fs::remove(log);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ss.str()};
}

using sedem::test::read;

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sedem_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    scenario_ = dir_ / "tiny.toml";
    std::ofstream(scenario_) << R"(# 40 soft particles settling for a few milliseconds
[run]
duration = 0.01
seed = 3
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
track = [0, 7]
track_interval = 1e-3
)";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_, scenario_;
};

TEST_F(Cli, RunWritesEveryOutput) {
  const fs::path out = dir_ / "run";
  const auto r = sedem("run " + scenario_.string() + " --output " + out.string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"scenario.resolved.toml", "timeseries.csv", "particles_final.csv", "tracks.csv", "summary.json",
                        "snapshots.pvd", "snapshots/snapshot_000000.vtp"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    EXPECT_FALSE(name.ends_with(".tmp") || name.ends_with(".part")) << name;
  }
  const std::string ts = read(out / "timeseries.csv");
  EXPECT_EQ(ts.substr(0, ts.find('\n')),
            "time[s],dt[s],steps[1],kinetic_energy[J],max_speed[m/s],contacts[1],wall_contacts[1],"
            "mean_coordination[1],floor_force[N],max_overlap_ratio[1],neighbor_builds[1],sediment_height[m],"
            "paper_layer_height[m],suspension_interface[m],porosity_bulk[1],porosity_full[1],clusters[1],"
            "mean_cluster_size[1],largest_cluster[1],segregation_index[1],time_over_t0[1],height_over_L0[1]");
  EXPECT_TRUE(fs::exists(out / "profiles")) << "a profile is written at the end";
  EXPECT_GE(std::count(ts.begin(), ts.end(), '\n'), 11);  // header + t = 0, 1 ms, ..., 10 ms
  const std::string pf = read(out / "particles_final.csv");
  EXPECT_EQ(pf.substr(0, pf.find('\n')),
            "id[1],species[1],radius[m],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s],contacts[1],pressure[Pa]");
  EXPECT_EQ(std::count(pf.begin(), pf.end(), '\n'), 41);
  const std::string tr = read(out / "tracks.csv");
  EXPECT_EQ(tr.substr(0, tr.find('\n')), "time[s],id[1],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s]");
  EXPECT_GE(std::count(tr.begin(), tr.end(), '\n'), 1 + 2 * 10);
  const auto summary = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_EQ(summary["particles"].get<int>(), 40);
  EXPECT_GE(summary["simulated_time"].get<double>(), 0.01);
  EXPECT_GT(summary["particle_steps_per_second"].get<double>(), 0);
  // The resolved scenario loads back to the same scenario text (below its header line, which names the source).
  auto body = [](const std::string& t) { return t.substr(t.find('\n')); };
  const std::string resolved = read(out / "scenario.resolved.toml");
  EXPECT_EQ(body(sedem::to_resolved_toml(sedem::load_scenario((out / "scenario.resolved.toml").string()).scenario)),
            body(resolved));
  EXPECT_NE(resolved.find("output = \"" + out.string() + "\""), std::string::npos) << "records where it ran";
  // Occupied directory: refused without --force (exit 2), replaced with it.
  const auto again = sedem("run " + scenario_.string() + " --output " + out.string() + " --quiet");
  EXPECT_EQ(again.status, 2);
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
  EXPECT_EQ(sedem("run " + scenario_.string() + " --output " + out.string() + " --quiet --force").status, 0);
}

// The commit in `--version` (and in every summary.json) is the checkout's, taken when the binary was built, not when
// the build directory was configured: a build after a new commit must not stamp the old one into its results.
TEST_F(Cli, VersionNamesTheCommitItWasBuiltFrom) {
  const fs::path head = dir_ / "head.txt";
  const std::string git = "git -C '" + std::string(SEDEM_SOURCE_DIR) + "' rev-parse --short HEAD > '" +
                          head.string() + "' 2>/dev/null";
  if (std::system(git.c_str()) != 0) GTEST_SKIP() << "not a git checkout: the binary says \"unknown\"";
  std::string commit = read(head);
  commit.erase(commit.find_last_not_of(" \n") + 1);
  ASSERT_FALSE(commit.empty());
  const auto r = sedem("--version");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("(" + commit), std::string::npos)
      << r.output << "names another commit than the checkout's " << commit << " (rebuild after a commit)";
}

TEST_F(Cli, SameSeedSameBits) {
  ASSERT_EQ(sedem("run " + scenario_.string() + " -o " + (dir_ / "a").string() + " -q -j 1").status, 0);
  ASSERT_EQ(sedem("run " + scenario_.string() + " -o " + (dir_ / "b").string() + " -q -j 2").status, 0);
  EXPECT_EQ(read(dir_ / "a" / "particles_final.csv"), read(dir_ / "b" / "particles_final.csv"));
  EXPECT_EQ(read(dir_ / "a" / "timeseries.csv"), read(dir_ / "b" / "timeseries.csv"));
}

TEST_F(Cli, BadInputExitsTwoAndWritesNothing) {
  const fs::path out = dir_ / "never";
  const auto r = sedem("run " + scenario_.string() + " --output " + out.string() + " --set material.poisson_ratio=0.7");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("poisson_ratio = 0.7"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[0, 0.5)"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  const auto c = sedem("check " + scenario_.string() + " --set species.0.radius=-1");
  EXPECT_EQ(c.status, 2);
  EXPECT_NE(c.output.find("radius"), std::string::npos) << c.output;
}

TEST_F(Cli, CheckPrintsTheCharacteristicNumbers) {
  const auto r = sedem("check " + (fs::path(SEDEM_SOURCE_DIR) / "examples" / "sedimentation.toml").string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* s : {"N = 2000", "t0 = ", "1.2232 s", "v_St = 0.008175", "Hertz contact time", "dt estimate",
                        "steps", "estimated wall time", " h ", "estimated wall time on 2 threads (as 2 ranks)",
                        "dimensionless groups", "Bond number F_ad/w_b", "Stokes number rho_p v_St d/(9 mu0)", "0.2271"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
}

// Issue 19, items 8, 13, 14: run repeats check's sanity warnings once; a mistyped command gets a suggestion; absurd
// thread counts and empty seed-list items are refused.
TEST_F(Cli, RunAndCheckPrintTheSanityWarningsOnce) {
  const std::string fixed = " --set time_step.mode=fixed --set time_step.value=1e-4";
  const auto c = sedem("check " + scenario_.string() + fixed);
  ASSERT_EQ(c.status, 0) << c.output;
  EXPECT_NE(c.output.find("sedem: warning: --set time_step.value=1e-4: [time_step] value = 0.0001 s is "),
            std::string::npos)
      << c.output;
  const fs::path out = dir_ / "fixed";
  const auto r = sedem("run " + scenario_.string() + fixed + " --set run.duration=1e-3 --quiet --output " +
                       out.string());
  const std::string warning = "[time_step] value = 0.0001 s is ";
  const auto first = r.output.find(warning);
  ASSERT_NE(first, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(warning, first + 1), std::string::npos) << r.output;
  // The unit mistake of particles in g/cm^3 is an error in a settling case, before anything is written.
  const auto light = sedem("run " + scenario_.string() + " --set material.density=2.5 --output " + out.string() + "2");
  EXPECT_EQ(light.status, 2) << light.output;
  EXPECT_NE(light.output.find("the particles rise instead of settling"), std::string::npos) << light.output;
  EXPECT_FALSE(fs::exists(out.string() + "2"));
}

TEST_F(Cli, MistypedCommandsAndAbsurdOptionsExitTwo) {
  const auto rnu = sedem("rnu " + scenario_.string());
  EXPECT_EQ(rnu.status, 2);
  EXPECT_NE(rnu.output.find("unknown command 'rnu'; did you mean 'run'?"), std::string::npos) << rnu.output;
  const auto threads = sedem("run " + scenario_.string() + " --threads 100000 --output " + (dir_ / "t").string());
  EXPECT_EQ(threads.status, 2) << threads.output;
  EXPECT_NE(threads.output.find("--threads"), std::string::npos) << threads.output;
  EXPECT_FALSE(fs::exists(dir_ / "t"));
  const auto seeds = sedem("sweep " + scenario_.string() + " --seed-list 1,,2 --output " + (dir_ / "s").string());
  EXPECT_EQ(seeds.status, 2) << seeds.output;
  EXPECT_NE(seeds.output.find("--seed-list 1,,2: item 2 is empty"), std::string::npos) << seeds.output;
  EXPECT_FALSE(fs::exists(dir_ / "s"));
}

// Issue 18 (onboarding): `sedem help` lists the commands, not the help subcommand's own usage; an array index
// written as in C gets the dotted form back.
TEST_F(Cli, HelpListsTheCommandsAndSetSuggestsTheDottedIndex) {
  const auto help = sedem("help");
  ASSERT_EQ(help.status, 0) << help.output;
  for (const char* command : {"run", "resume", "sweep", "check", "soften", "validate", "plot", "view"})
    EXPECT_NE(help.output.find(fmt::format("\n  {} ", command)), std::string::npos) << command << "\n" << help.output;
  const auto set = sedem("check " + scenario_.string() + " --set 'species[0].radius=1e-5'");
  EXPECT_EQ(set.status, 2) << set.output;
  EXPECT_NE(set.output.find("--set species.0.radius=1e-5"), std::string::npos) << set.output;
  EXPECT_EQ(sedem("check " + scenario_.string() + " --set species.0.radius=4e-5").status, 0);
}

// Issue 18 (onboarding): a run whose overlaps pass 1 % of r (the model's bound) but stay below the fault limit says
// so once.
TEST_F(Cli, OverlapAboveTheBoundIsWarnedOnce) {
  const fs::path out = dir_ / "soft";
  const auto r = sedem("run " + scenario_.string() +
                       " --set material.youngs_modulus=1e4 --set output.max_overlap=0.3 --set run.duration=0.2 "
                       "--quiet --output " +
                       out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string warning = "the largest overlap reached";
  const auto first = r.output.find(warning);
  ASSERT_NE(first, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(warning, first + 1), std::string::npos) << r.output;
  // At the default stiffness of the file the bound holds and nothing is said.
  const auto stiff = sedem("run " + scenario_.string() + " --quiet --output " + (dir_ / "stiff").string());
  ASSERT_EQ(stiff.status, 0) << stiff.output;
  EXPECT_EQ(stiff.output.find(warning), std::string::npos) << stiff.output;
}

// The progress line's ETA follows the whole run's pace: 40 s of wall for the first 0.4 s leaves 60 s for 0.6 s more,
// whatever the last seconds' rate.
TEST(Progress, EtaFollowsTheWholeRunsPace) {
  EXPECT_DOUBLE_EQ(sedem::app::eta_seconds(0.4, 1.0, 40), 60);
  EXPECT_EQ(sedem::app::eta_seconds(1.0, 1.0, 40), 0);
  EXPECT_TRUE(std::isinf(sedem::app::eta_seconds(0, 1.0, 0.5)));
}

TEST(Readme, ScenarioReferenceIsCurrent) {
  const std::string readme = read(fs::path(SEDEM_SOURCE_DIR) / "README.md");
  EXPECT_NE(readme.find(sedem::scenario_reference_markdown()), std::string::npos)
      << "README.md's scenario reference is stale: paste the output of `sedem help --scenario`";
}

}  // namespace
