// Runs python/sedem_plot.py on a tiny fake run directory; skipped where /usr/bin/python3 lacks matplotlib.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace sedem::io {
namespace {

namespace fs = std::filesystem;

const std::string python = "/usr/bin/python3";
const std::string script = std::string(SEDEM_SOURCE_DIR) + "/python/sedem_plot.py";

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class PlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (run(python + " -c 'import matplotlib, numpy' >/dev/null 2>&1") != 0)
      GTEST_SKIP() << python << " cannot import matplotlib and numpy";
    dir_ = fs::temp_directory_path() / ("sedem_plot_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  std::string plot(const std::string& args) {
    return python + " " + script + " " + args + " >" + (dir_ / "stdout.txt").string() + " 2>" +
           (dir_ / "stderr.txt").string();
  }
  static bool is_png(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::string magic(8, '\0');
    in.read(magic.data(), 8);
    return in && magic == "\x89PNG\r\n\x1a\n";
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }

  fs::path dir_;
};

TEST_F(PlotTest, WritesBothFiguresFromAFakeRun) {
  const auto run_dir = dir_ / "run";
  fs::create_directories(run_dir);
  std::ofstream(run_dir / "particles_final.csv") << "id,species,radius,x,y,z,vx,vy,vz,contacts,pressure\n"
                                                     "0,0,5e-05,5e-04,5e-04,5e-05,0,0,0,1,10\n"
                                                     "1,0,5e-05,6e-04,5e-04,1.5e-04,0,0,0,2,20\n"
                                                     "2,1,2.5e-05,4e-04,5e-04,5e-05,0,0,0,1,5\n";
  // Columns deliberately out of the documented order, with an extra text one: the script must select by name.
  std::ofstream(run_dir / "timeseries.csv") << "steps,mean_coordination,extra,time,dt,kinetic_energy,max_speed,"
                                               "contacts\n"
                                               "0,0,a,0,1e-6,1e-9,0.01,0\n"
                                               "100,1.5,b,1e-4,1e-6,1e-10,0.005,2\n"
                                               "200,2,c,2e-4,1e-6,0,0.001,3\n";
  ASSERT_EQ(run(plot(run_dir.string() + " --formats png,svg")), 0) << read(dir_ / "stderr.txt");
  for (const char* stem : {"packing_side", "energy_coordination"}) {
    const auto png = run_dir / "figures" / (std::string(stem) + ".png");
    const auto svg = run_dir / "figures" / (std::string(stem) + ".svg");
    EXPECT_TRUE(is_png(png)) << png;
    EXPECT_GT(fs::file_size(png), 1000u);
    EXPECT_NE(read(svg).find("<svg"), std::string::npos) << svg;
    EXPECT_NE(read(dir_ / "stdout.txt").find(png.string()), std::string::npos);
  }
  for (const auto& e : fs::directory_iterator(run_dir / "figures"))
    EXPECT_NE(e.path().extension(), ".tmp") << e.path();
}

TEST_F(PlotTest, MissingInputsExitWithStatusTwo) {
  EXPECT_EQ(run(plot((dir_ / "absent").string())), 2);
  EXPECT_NE(read(dir_ / "stderr.txt").find("run directory not found"), std::string::npos) << read(dir_ / "stderr.txt");
  std::ofstream(dir_ / "particles_final.csv") << "id,species,radius,x,y,z\n0,0,1e-4,0,0,1e-4\n";
  EXPECT_EQ(run(plot(dir_.string())), 2);
  EXPECT_NE(read(dir_ / "stderr.txt").find("timeseries.csv: file not found"), std::string::npos)
      << read(dir_ / "stderr.txt");
}

}  // namespace
}  // namespace sedem::io
