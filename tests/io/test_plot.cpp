// Runs python/sedem_plot.py on fake run and sweep directories written here (the snapshots with the engine's own
// VTP/PVD writers); skipped where /usr/bin/python3 lacks matplotlib.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/particles.hpp"
#include "io/vtk.hpp"

namespace sedem::io {
namespace {

namespace fs = std::filesystem;

const std::string python = "/usr/bin/python3";
const std::string script = std::string(SEDEM_SOURCE_DIR) + "/python/sedem_plot.py";

// The figures of a run directory with every input, piston included.
const std::vector<std::string> kRunFigures = {
    "packing_side", "energy_coordination", "chronogram_species", "chronogram_contacts",
    "height",       "fractions",           "profiles",           "trajectories",
    "piston",       "fluid"};

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct FakeRun {
  bool piston = true;       // piston columns in timeseries.csv
  bool new_columns = true;  // the §10 diagnostics columns (absent in older runs)
  bool profiles = true;     // profiles/profile_<t>.csv
  bool column = true;       // the column coupling's fluid_flux and fluid_pressure in the profiles
  bool snapshots = true;    // snapshots.pvd + snapshots/*.vtp
  int particles = 40;
};

// Writes a small, self-consistent run directory: a bidisperse column (species "coarse" and "fine") settling from
// L0 = 4 mm in a 1 mm wide box during 2 s.
void write_fake_run(const fs::path& dir, const FakeRun& o) {
  fs::create_directories(dir);
  constexpr double width = 1e-3, height = 4e-3, duration = 2.0, t0 = 0.4893;
  std::ofstream(dir / "scenario.resolved.toml") << "# sedem scenario, every default resolved\n\n[domain]\n"
                                                   "width = 1e-3  # [m]\nheight = 4e-3  # [m]\n\n"
                                                   "[[species]]\nname = \"coarse\"\nvolume_fraction = 0.05\n"
                                                   "distribution = { kind = \"mono\", radius = 5e-5 }\n\n"
                                                   "[[species]]\nname = \"fine\"\nvolume_fraction = 0.05\n"
                                                   "distribution = { kind = \"mono\", radius = 2.5e-5 }\n";
  const int n = o.particles;
  Particles p;
  p.resize(static_cast<std::size_t>(n));
  auto place = [&](double settled) {  // settled = 0: suspension, 1: packed in the bottom quarter
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      p.id[k] = i;
      p.species[k] = i % 2;
      p.radius[k] = i % 2 == 0 ? 5e-5 : 2.5e-5;
      p.x[k] = 1e-4 + (width - 2e-4) * std::fmod(0.37 * i, 1.0);
      p.y[k] = 1e-4 + (width - 2e-4) * std::fmod(0.61 * i, 1.0);
      const double z0 = 1e-4 + (height - 2e-4) * (i + 0.5) / n;
      p.z[k] = z0 * (1 - 0.75 * settled);
    }
  };

  std::ofstream ts(dir / "timeseries.csv");
  ts << "time,dt,steps,kinetic_energy,max_speed,contacts,wall_contacts,mean_coordination,floor_force,"
        "max_overlap_ratio,neighbor_builds";
  if (o.new_columns)
    ts << ",sediment_height,paper_layer_height,suspension_interface,porosity_bulk,porosity_full,clusters,"
          "mean_cluster_size,largest_cluster,segregation_index,time_over_t0,height_over_L0";
  if (o.piston)
    ts << ",piston_position,piston_velocity,piston_contacts,piston_particle_pressure,pressure_drop,cake_height,"
          "cake_porosity,filtrate_volume";
  ts << "\n";
  for (int k = 0; k <= 40; ++k) {
    const double t = duration * k / 40, f = std::min(1.0, t / 1.2), h = 0.25 * height * f;
    ts << fmt::format("{},1e-6,{},{},{},{},{},{},{},1e-4,{}", t, 1000 * k, 1e-9 * std::exp(-3 * t),
                      0.008 * (1 - f) + 1e-5, 30 * f, 4 * f, 4.5 * f, 1e-6 * f, k);
    if (o.new_columns) {
      // The first row has no sediment yet: nan, as the engine writes it.
      const std::string interface = k == 0 ? "nan" : fmt::format("{}", std::max(h, height * (1 - t / 1.2)));
      ts << fmt::format(",{},{},{},{},{},{},{},{},{},{},{}", h, 0.9 * h, interface, 0.42, 0.47, 3, 2.5, 8, 0.1 * f,
                        t / t0, h / height);
    }
    if (o.piston) {
      const double zp = std::max(height - 2.5e-3 * t, h), touch = t > 1.2 ? 1 - std::exp(-(t - 1.2) / 0.2) : 0;
      ts << fmt::format(",{},-2.5e-3,{},{},{},{},0.45,{}", zp, std::round(12 * touch), 9e5 * touch, 1e6 - 9e5 * touch,
                        h, 1e-9 * t);
    }
    ts << "\n";
  }
  ts.close();

  std::ofstream tracks(dir / "tracks.csv");
  tracks << "time,id,x,y,z,vx,vy,vz\n";
  for (int k = 0; k <= 20; ++k)
    for (int id : {0, 7}) {
      const double t = duration * k / 20, f = std::min(1.0, t / 1.2);
      tracks << fmt::format("{},{},{},5e-4,{},0,0,-0.003\n", t, id, 2e-4 + 1e-5 * id * f,
                            (3e-3 - 1e-3 * id / 7) * (1 - 0.7 * f));
    }
  tracks.close();

  if (o.snapshots) {
    fs::create_directories(dir / "snapshots");
    PvdSeries pvd(dir / "snapshots.pvd");
    for (int s = 0; s < 4; ++s) {
      place(s / 3.0);
      PointArray contacts{"contacts", 1, {}}, pressure{"pressure", 1, {}};
      for (int i = 0; i < n; ++i) {
        contacts.values.push_back(s == 0 ? 0 : (i * 3 + s) % 11);  // 0..10: the colour scale ends at 8+
        pressure.values.push_back(100.0 * s * (i % 5));
      }
      const std::string name = fmt::format("snapshots/snapshot_{:06d}.vtp", s);
      write_vtp(dir / name, p, {contacts, pressure}, {});
      pvd.add(duration * s / 3, name);
    }
    pvd.write();
  }

  place(1.0);
  std::ofstream particles(dir / "particles_final.csv");
  particles << "id,species,radius,x,y,z,vx,vy,vz,contacts,pressure\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    particles << fmt::format("{},{},{},{},{},{},0,0,0,{},{}\n", p.id[i], p.species[i], p.radius[i], p.x[i], p.y[i],
                             p.z[i], i % 7, 10.0 * i);
  particles.close();

  if (o.profiles) {
    fs::create_directories(dir / "profiles");
    for (double t : {1.0, 2.0}) {
      std::ofstream profile(dir / "profiles" / fmt::format("profile_{:.6f}.csv", t));
      profile << "z,concentration,concentration_coarse,concentration_fine,pressure,sigma_zz"
              << (o.column ? ",fluid_flux,fluid_pressure\n" : "\n");
      const double top = t < 1.5 ? 1.4e-3 : 1e-3;
      for (int k = 0; k < 20; ++k) {
        const double z = (k + 0.5) * 1e-4, coarse = z < top ? 0.35 * (1 - 0.5 * z / top) : 0,
                     fine = z < top ? 0.2 * (0.5 + z / top) : 0, pressure = z < top ? 500 * t * (1 - z / top) : 0;
        profile << fmt::format("{},{},{},{},{},{}", z, coarse + fine, coarse, fine, pressure, -pressure);
        if (o.column) profile << fmt::format(",{},{}", z < top ? 1e-3 * z / top : 1e-3, z < top ? 80 * z / top : 80);
        profile << "\n";
      }
    }
  }
  std::ofstream(dir / "summary.json") << "{\"particles\": " << n << "}\n";
}

// A sweep over material.adhesion (0, 100 N/m) x seeds 1, 2, with members without piston, as `sedem sweep` lays it
// out: keys, seed, member directory, final values; ensemble.csv with the mean, std and ci95 of each point.
void write_fake_sweep(const fs::path& dir, const std::string& dir_column, bool ensemble) {
  fs::create_directories(dir);
  std::ofstream sweep(dir / "sweep.csv");
  sweep << "material.adhesion,seed," << dir_column << ",sediment_height,porosity_bulk,porosity_full\n";
  for (int adhesion : {0, 100})
    for (int seed : {1, 2}) {
      const std::string member = fmt::format("material.adhesion={}/seed_{}", adhesion, seed);
      write_fake_run(dir / member, {.piston = false, .snapshots = seed == 1, .particles = 20});
      sweep << fmt::format("{},{},{},1e-3,{},{}\n", adhesion, seed, member, 0.40 + 0.0006 * adhesion + 0.01 * seed,
                           0.45 + 0.0005 * adhesion + 0.01 * seed);
    }
  sweep.close();
  if (ensemble)
    std::ofstream(dir / "ensemble.csv")
        << "material.adhesion,n,sediment_height_mean,sediment_height_std,sediment_height_ci95,porosity_bulk_mean,"
           "porosity_bulk_std,porosity_bulk_ci95,porosity_full_mean,porosity_full_std,porosity_full_ci95\n"
           "0,2,1e-3,0,0,0.415,0.00707,0.0635,0.465,0.00707,0.0635\n"
           "100,2,1e-3,0,0,0.475,0.00707,0.0635,0.515,0.00707,0.0635\n";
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
  std::string out() const { return read(dir_ / "stdout.txt"); }
  std::string err() const { return read(dir_ / "stderr.txt"); }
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
  // Expects figures/<stem>.png to be a non-empty PNG listed on stdout.
  void expect_png(const fs::path& figures, const std::string& stem) {
    const auto png = figures / (stem + ".png");
    ASSERT_TRUE(fs::exists(png)) << png << "\n" << err();
    EXPECT_TRUE(is_png(png)) << png;
    EXPECT_GT(fs::file_size(png), 1000u) << png;
    EXPECT_NE(out().find(png.string()), std::string::npos) << png;
  }
  static void expect_no_tmp(const fs::path& figures) {
    for (const auto& e : fs::recursive_directory_iterator(figures)) EXPECT_NE(e.path().extension(), ".tmp") << e.path();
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
  ASSERT_EQ(run(plot(run_dir.string() + " --formats png,svg")), 0) << err();
  for (const char* stem : {"packing_side", "energy_coordination"}) {
    expect_png(run_dir / "figures", stem);
    const auto svg = run_dir / "figures" / (std::string(stem) + ".svg");
    EXPECT_NE(read(svg).find("<svg"), std::string::npos) << svg;
  }
  // An old run: the figures of the new inputs are skipped, each with a note saying why.
  EXPECT_FALSE(fs::exists(run_dir / "figures" / "height.png"));
  EXPECT_FALSE(fs::exists(run_dir / "figures" / "chronogram_species.png"));
  EXPECT_NE(err().find("skipped height"), std::string::npos) << err();
  EXPECT_NE(err().find("height_over_L0"), std::string::npos) << err();
  EXPECT_NE(err().find("snapshots.pvd: file not found"), std::string::npos) << err();
  expect_no_tmp(run_dir / "figures");
}

// The header cells as sedem writes them, name[unit]: columns are selected by the name without the unit.
TEST_F(PlotTest, ReadsColumnsWithUnitsInTheHeader) {
  const auto run_dir = dir_ / "run";
  fs::create_directories(run_dir);
  std::ofstream(run_dir / "particles_final.csv")
      << "id[1],species[1],radius[m],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s],contacts[1],pressure[Pa]\n"
         "0,0,5e-05,5e-04,5e-04,5e-05,0,0,0,1,10\n"
         "1,0,5e-05,6e-04,5e-04,1.5e-04,0,0,0,2,20\n";
  std::ofstream(run_dir / "timeseries.csv") << "time[s],dt[s],steps[1],kinetic_energy[J],max_speed[m/s],"
                                               "mean_coordination[1]\n"
                                               "0,1e-6,0,1e-9,0.01,0\n"
                                               "1e-4,1e-6,100,1e-10,0.005,1.5\n";
  ASSERT_EQ(run(plot(run_dir.string() + " --formats png")), 0) << err();
  for (const char* stem : {"packing_side", "energy_coordination"}) expect_png(run_dir / "figures", stem);
}

TEST_F(PlotTest, DrawsEveryFigureOfAFullRunInPngAndSvgByDefault) {
  const auto run_dir = dir_ / "full";
  write_fake_run(run_dir, {});
  ASSERT_EQ(run(plot(run_dir.string())), 0) << err();
  for (const auto& stem : kRunFigures) {
    expect_png(run_dir / "figures", stem);
    const auto svg = run_dir / "figures" / (stem + ".svg");
    EXPECT_NE(read(svg).find("<svg"), std::string::npos) << svg;
  }
  // The fake run has no stages and no size_distribution.csv: those two figures are skipped, saying why, and only they
  // (tests/app/test_stages.cpp draws the compression curve of a real staged run).
  std::string rest = err();
  for (const char* skipped : {"skipped compression", "skipped size_distribution"}) {
    const auto at = rest.find(skipped);
    EXPECT_NE(at, std::string::npos) << err();
    if (at != std::string::npos) rest.erase(at, std::string(skipped).size());
  }
  EXPECT_EQ(rest.find("skipped"), std::string::npos) << err();
  expect_no_tmp(run_dir / "figures");
}

TEST_F(PlotTest, RunWithoutPistonGetsNoPistonFigure) {
  const auto run_dir = dir_ / "no_piston";
  write_fake_run(run_dir, {.piston = false});
  ASSERT_EQ(run(plot(run_dir.string() + " --formats png")), 0) << err();
  for (const auto& stem : kRunFigures)
    if (stem != "piston") expect_png(run_dir / "figures", stem);
  EXPECT_FALSE(fs::exists(run_dir / "figures" / "piston.png"));
  EXPECT_NE(err().find("skipped piston"), std::string::npos) << err();
  EXPECT_NE(err().find("piston_position"), std::string::npos) << err();
}

TEST_F(PlotTest, RunWithoutTheColumnCouplingGetsNoFluidFigure) {
  const auto run_dir = dir_ / "paper_fluid";
  write_fake_run(run_dir, {.column = false});
  ASSERT_EQ(run(plot(run_dir.string() + " --formats png")), 0) << err();
  EXPECT_FALSE(fs::exists(run_dir / "figures" / "fluid.png"));
  expect_png(run_dir / "figures", "profiles");
  EXPECT_NE(err().find("skipped fluid"), std::string::npos) << err();
  EXPECT_NE(err().find("no fluid_pressure column"), std::string::npos) << err();
}

TEST_F(PlotTest, UnfinishedRunReadsThePartStreams) {
  const auto run_dir = dir_ / "unfinished";
  write_fake_run(run_dir, {.piston = false, .profiles = false, .snapshots = false});
  fs::remove(run_dir / "particles_final.csv");
  // A run still going (or interrupted) has only timeseries.csv.part, possibly cut in the middle of a line.
  std::string text = read(run_dir / "timeseries.csv");
  fs::remove(run_dir / "timeseries.csv");
  std::ofstream(run_dir / "timeseries.csv.part") << text << "2.05,1e-6,41";
  ASSERT_EQ(run(plot(run_dir.string() + " --formats png")), 0) << err();
  expect_png(run_dir / "figures", "height");
  expect_png(run_dir / "figures", "energy_coordination");
  EXPECT_NE(err().find("reading timeseries.csv.part"), std::string::npos) << err();
  EXPECT_NE(err().find("skipped packing_side"), std::string::npos) << err();
}

TEST_F(PlotTest, MalformedProfileExitsWithStatusTwoNamingTheFile) {
  const auto run_dir = dir_ / "bad_profile";
  write_fake_run(run_dir, {.piston = false});
  const auto bad = run_dir / "profiles" / "profile_2.000000.csv";
  std::ofstream(bad) << "z,concentration,concentration_coarse,concentration_fine,pressure,sigma_zz\n"
                        "5e-05,0.5,0.3,0.2,100,-100\n"
                        "1.5e-04,oops,0.3,0.2,100,-100\n";
  EXPECT_EQ(run(plot(run_dir.string() + " --formats png")), 2);
  EXPECT_NE(err().find(bad.string()), std::string::npos) << err();
  // The figures that do not read the profiles are still drawn.
  expect_png(run_dir / "figures", "height");
  EXPECT_FALSE(fs::exists(run_dir / "figures" / "profiles.png"));
  EXPECT_FALSE(fs::exists(run_dir / "figures" / "fractions.png"));

  // A profile without the z column is malformed too.
  std::ofstream(bad) << "height,concentration\n5e-05,0.5\n";
  EXPECT_EQ(run(plot(run_dir.string() + " --formats png")), 2);
  EXPECT_NE(err().find(bad.string()), std::string::npos) << err();
  EXPECT_NE(err().find("missing column(s) z"), std::string::npos) << err();
}

TEST_F(PlotTest, TruncatedSnapshotExitsWithStatusTwoNamingTheFile) {
  const auto run_dir = dir_ / "bad_snapshot";
  write_fake_run(run_dir, {.piston = false, .profiles = false});
  const auto last = run_dir / "snapshots" / "snapshot_000003.vtp";
  fs::resize_file(last, fs::file_size(last) / 2);
  EXPECT_EQ(run(plot(run_dir.string() + " --formats png")), 2);
  EXPECT_NE(err().find(last.string()), std::string::npos) << err();
  EXPECT_FALSE(fs::exists(run_dir / "figures" / "chronogram_species.png"));
  expect_png(run_dir / "figures", "height");
}

TEST_F(PlotTest, SweepDirectoryGetsTheSweepFiguresAndTheFirstMembersFigures) {
  const auto sweep_dir = dir_ / "sweep";
  write_fake_sweep(sweep_dir, "member", true);
  ASSERT_EQ(run(plot(sweep_dir.string() + " --formats png")), 0) << err();
  expect_png(sweep_dir / "figures", "height");
  expect_png(sweep_dir / "figures", "porosity");
  const auto member = sweep_dir / "figures" / "member_material.adhesion=0_seed_1";
  for (const char* stem : {"height", "chronogram_species", "profiles"}) expect_png(member, stem);
  EXPECT_FALSE(fs::exists(member / "piston.png"));
  expect_no_tmp(sweep_dir / "figures");
}

TEST_F(PlotTest, SweepWithoutEnsembleAveragesSweepCsv) {
  const auto sweep_dir = dir_ / "sweep";
  write_fake_sweep(sweep_dir, "dir", false);
  ASSERT_EQ(run(plot(sweep_dir.string() + " --formats png --no-member-figures")), 0) << err();
  expect_png(sweep_dir / "figures", "height");
  expect_png(sweep_dir / "figures", "porosity");
  EXPECT_NE(err().find("ensemble.csv: file not found"), std::string::npos) << err();
  EXPECT_FALSE(fs::exists(sweep_dir / "figures" / "member_material.adhesion=0_seed_1"));

  // A member without its run directory is left out of the height figure, with a note.
  fs::remove_all(sweep_dir / "material.adhesion=100" / "seed_2");
  ASSERT_EQ(run(plot(sweep_dir.string() + " --formats png --no-member-figures")), 0) << err();
  expect_png(sweep_dir / "figures", "height");
  EXPECT_NE(err().find("member material.adhesion=100/seed_2 left out"), std::string::npos) << err();
}

// Issue 19, item 12: binary or undecodable CSVs and a file named figures end in exit status 2 with a message naming
// the file, not in a Python traceback; control bytes are not echoed raw.
TEST_F(PlotTest, BinaryCsvsAndAFiguresFileExitTwoNamingTheFile) {
  const auto run_dir = dir_ / "binary";
  write_fake_run(run_dir, {.piston = false, .profiles = false, .snapshots = false});
  const auto series = run_dir / "timeseries.csv";
  const char binary[] = "time,\xff\xfe\x00\x1b[2J\x01\n\x80\x81,2\n";
  std::ofstream(series, std::ios::binary) << std::string(binary, sizeof binary - 1);
  EXPECT_EQ(run(plot(run_dir.string() + " --formats png")), 2) << err();
  EXPECT_NE(err().find(series.string()), std::string::npos) << err();
  EXPECT_EQ(err().find("Traceback"), std::string::npos) << err();
  EXPECT_EQ(err().find('\x1b'), std::string::npos) << err();

  const char nul[] = "time,kinetic_energy\n0,\x00\x1b\x01\n";
  std::ofstream(series, std::ios::binary) << std::string(nul, sizeof nul - 1);
  EXPECT_EQ(run(plot(run_dir.string() + " --formats png")), 2) << err();
  EXPECT_NE(err().find(series.string()), std::string::npos) << err();
  EXPECT_EQ(err().find("Traceback"), std::string::npos) << err();
  EXPECT_EQ(err().find('\x1b'), std::string::npos) << err();

  const auto sweep_dir = dir_ / "sweep";
  write_fake_sweep(sweep_dir, "member", true);
  const char sweep[] = "dir,seed\n\xff\x00\xfe,1\n";
  std::ofstream(sweep_dir / "sweep.csv", std::ios::binary) << std::string(sweep, sizeof sweep - 1);
  EXPECT_EQ(run(plot(sweep_dir.string() + " --formats png")), 2) << err();
  EXPECT_NE(err().find((sweep_dir / "sweep.csv").string()), std::string::npos) << err();
  EXPECT_EQ(err().find("Traceback"), std::string::npos) << err();

  const auto file_dir = dir_ / "figures_file";
  write_fake_run(file_dir, {.piston = false});
  std::ofstream(file_dir / "figures") << "not a directory\n";
  EXPECT_EQ(run(plot(file_dir.string() + " --formats png")), 2) << err();
  EXPECT_NE(err().find((file_dir / "figures").string() + ": exists and is not a directory"), std::string::npos)
      << err();
  EXPECT_EQ(err().find("Traceback"), std::string::npos) << err();
}

TEST_F(PlotTest, MissingInputsExitWithStatusTwo) {
  EXPECT_EQ(run(plot((dir_ / "absent").string())), 2);
  EXPECT_NE(err().find("run directory not found"), std::string::npos) << err();
  // Nothing to plot at all.
  fs::create_directories(dir_ / "empty");
  EXPECT_EQ(run(plot((dir_ / "empty").string())), 2);
  EXPECT_NE(err().find("nothing to plot"), std::string::npos) << err();
  // Only the final particles: their figure, and a note for the rest.
  std::ofstream(dir_ / "particles_final.csv") << "id,species,radius,x,y,z\n0,0,1e-4,0,0,1e-4\n";
  EXPECT_EQ(run(plot(dir_.string() + " --formats png")), 0) << err();
  expect_png(dir_ / "figures", "packing_side");
  EXPECT_NE(err().find("timeseries.csv: file not found"), std::string::npos) << err();
  // A bad value in a file that exists is an error.
  std::ofstream(dir_ / "timeseries.csv") << "time,kinetic_energy,mean_coordination\n0,x,0\n";
  EXPECT_EQ(run(plot(dir_.string() + " --formats png")), 2);
  EXPECT_NE(err().find("timeseries.csv"), std::string::npos) << err();
  // An unknown output format.
  EXPECT_EQ(run(plot(dir_.string() + " --formats png,gif")), 2);
  EXPECT_NE(err().find("--formats"), std::string::npos) << err();
}

}  // namespace
}  // namespace sedem::io
