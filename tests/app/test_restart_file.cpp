// A run starts from another run's particles_final.csv ([insertion] mode = "file"): the header is read by name, the
// positions and radii carry over bit for bit (17 significant digits), and the second run finishes; or from another
// run's final state with `--from DIR` (velocities and contacts too).
#include <gtest/gtest.h>

#include "read_file.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

namespace {
namespace fs = std::filesystem;

int run_sedem(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string(SEDEM_BINARY) + " " + args + " > '" + log.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The rows of a CSV file as numbers (header dropped).
std::vector<std::vector<double>> rows_of(const std::string& text) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::istringstream fields(line);
    for (std::string f; std::getline(fields, f, ',');) row.push_back(std::stod(f));
    rows.push_back(row);
  }
  return rows;
}

TEST(RestartFile, ParticlesFinalOfOneRunStartsAnother) {
  const fs::path dir = fs::temp_directory_path() / ("sedem_restart_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string common = R"([domain]
width = 5e-4
height = 1e-3
[material]
youngs_modulus = 1e6
[[species]]
name = "glass"
radius = 5e-5
)";
  std::ofstream(dir / "first.toml") << "[run]\nduration = 0.01\nseed = 3\n" << common << "count = 30\n";
  ASSERT_EQ(run_sedem("run " + (dir / "first.toml").string() + " --output " + (dir / "a").string() + " --quiet",
                      dir / "a.log"),
            0)
      << sedem::test::read(dir / "a.log");
  const std::string final_csv = sedem::test::read(dir / "a" / "particles_final.csv");
  ASSERT_EQ(final_csv.substr(0, final_csv.find('\n')),
            "id[1],species[1],radius[m],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s],contacts[1],pressure[Pa]");

  std::ofstream(dir / "second.toml") << "[run]\nduration = 0.005\n" << common
                                     << "[insertion]\nmode = \"file\"\nfile = \"a/particles_final.csv\"\n";
  const sedem::Scenario s = sedem::load_scenario((dir / "second.toml").string()).scenario;
  const sedem::Particles p = sedem::build_particles(s);
  const auto rows = rows_of(final_csv);
  ASSERT_EQ(p.size(), rows.size());
  ASSERT_EQ(p.size(), 30u);
  for (std::size_t i = 0; i < p.size(); ++i) {  // columns id, species, radius, x, y, z, ...
    EXPECT_EQ(p.species[i], static_cast<std::int32_t>(rows[i][1]));
    EXPECT_EQ(p.radius[i], rows[i][2]);
    EXPECT_EQ(p.x[i], rows[i][3]);
    EXPECT_EQ(p.y[i], rows[i][4]);
    EXPECT_EQ(p.z[i], rows[i][5]);
  }
  ASSERT_EQ(run_sedem("run " + (dir / "second.toml").string() + " --output " + (dir / "b").string() + " --quiet",
                      dir / "b.log"),
            0)
      << sedem::test::read(dir / "b.log");
  EXPECT_EQ(rows_of(sedem::test::read(dir / "b" / "particles_final.csv")).size(), 30u);
  fs::remove_all(dir);
}

// `sedem run NEW.toml --from DIR`: the new run starts from the final state of DIR's run (the checkpoint holds the
// state before its last step; that step is taken again), with velocities and contacts, under the new keys; a box that
// differs is refused naming both widths, and nothing is written.
TEST(RestartFile, RunFromAnotherRunStartsFromItsFinalState) {
  const fs::path dir = fs::temp_directory_path() / ("sedem_from_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "first.toml") << R"([run]
duration = 0.05
seed = 3
[domain]
width = 5e-4
height = 1e-3
[material]
youngs_modulus = 1e6
adhesion = 0.05
[[species]]
radius = 5e-5
count = 60
)";
  const std::string first = (dir / "first.toml").string();
  ASSERT_EQ(run_sedem("run " + first + " --output " + (dir / "a").string() + " --quiet", dir / "a.log"), 0)
      << sedem::test::read(dir / "a.log");
  ASSERT_EQ(run_sedem("run " + first + " --output " + (dir / "b").string() +
                          " --quiet --set run.duration=0.002 --set material.friction=0.5 --from " + (dir / "a").string(),
                      dir / "b.log"),
            0)
      << sedem::test::read(dir / "b.log");
  const auto last_a = rows_of(sedem::test::read(dir / "a" / "timeseries.csv")).back();
  const auto first_b = rows_of(sedem::test::read(dir / "b" / "timeseries.csv")).front();
  EXPECT_EQ(first_b[0], 0.0);  // its own clock
  for (std::size_t k : {3u, 4u, 5u, 6u}) EXPECT_EQ(first_b[k], last_a[k]) << "column " << k;  // energy, speed, contacts
  EXPECT_GT(last_a[5], 10);  // in contact: the pairs' history travels with them
  // A wider box is refused before anything is written.
  const int refused = run_sedem("run " + first + " --output " + (dir / "c").string() +
                                    " --quiet --set domain.width=1e-3 --from " + (dir / "a").string(),
                                dir / "c.log");
  EXPECT_EQ(refused, 2);
  EXPECT_NE(sedem::test::read(dir / "c.log")
                .find("[domain] width = 0.001 m: the run in " + (dir / "a").string() + " has a box of width 0.0005 m"),
            std::string::npos)
      << sedem::test::read(dir / "c.log");
  EXPECT_FALSE(fs::exists(dir / "c"));
  EXPECT_EQ(run_sedem("run " + first + " --output " + (dir / "d").string() + " --quiet --from " + (dir / "none").string(),
                      dir / "d.log"),
            2);
  EXPECT_NE(sedem::test::read(dir / "d.log").find("no checkpoint.h5 there"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
