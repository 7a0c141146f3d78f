// The column coupling end to end (examples/column-filtration.toml, shortened): its time-series columns and profile
// columns with units, the resolved scenario naming the coupling (and a paper run's not), and `sedem plot`'s fluid
// pressure figure.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "demo_fixture.hpp"
#include "read_file.hpp"
#include "spawn.hpp"

namespace {
namespace fs = std::filesystem;
using sedem::test::read;

class Column : public sedem::test::DemoRunTest {
 protected:
  Column() : DemoRunTest("sedem_column_") {}
  int run_sedem(const std::vector<std::string>& args) {
    return sedem::test::wait_status_for(sedem::test::start(args, log_), 300);
  }
};

TEST_F(Column, FiltrationWritesTheFluidColumnsAndThePressureFigure) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(run_sedem({"run", (fs::path(SEDEM_SOURCE_DIR) / "examples" / "column-filtration.toml").string(), "--output",
                   out.string(), "--quiet", "--set", "run.duration=0.004", "--set", "output.profile_times=[0.002]"}),
            0)
      << read(log_);
  const std::string series = read(out / "timeseries.csv");
  const std::string header = series.substr(0, series.find('\n'));
  for (const char* column : {"column_pressure_drop[Pa]", "cake_pressure_drop[Pa]", "filter_pressure_drop[Pa]",
                             "fluid_force_z[N]", "piston_velocity[m/s]"})
    EXPECT_NE(header.find(column), std::string::npos) << column << " in " << header;
  const std::string profile = read(out / "profiles" / "profile_0.002000.csv");
  EXPECT_NE(profile.find("fluid_flux[m/s],fluid_pressure[Pa]"), std::string::npos) << profile.substr(0, 300);
  const std::string resolved = read(out / "scenario.resolved.toml");
  EXPECT_NE(resolved.find("coupling = \"column\""), std::string::npos);
  EXPECT_NE(resolved.find("slab_height = 3e-4"), std::string::npos) << resolved;
  ASSERT_EQ(run_sedem({"plot", out.string()}), 0) << read(log_);
  EXPECT_EQ(read(out / "figures" / "fluid.png").substr(0, 4), "\x89PNG") << read(log_);
}

TEST_F(Column, PaperRunsNeitherNameTheCouplingNorWriteItsColumns) {
  const fs::path out = dir_ / "paper";
  ASSERT_EQ(run_sedem({"run", (fs::path(SEDEM_SOURCE_DIR) / "examples" / "piston-fast.toml").string(), "--output",
                   out.string(), "--quiet", "--set", "run.duration=0.002"}),
            0)
      << read(log_);
  EXPECT_EQ(read(out / "scenario.resolved.toml").find("coupling"), std::string::npos);
  EXPECT_EQ(read(out / "timeseries.csv").find("column_pressure_drop"), std::string::npos);
}

}  // namespace
