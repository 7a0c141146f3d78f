// Runs over ranks against the serial run of the same scenario, built twice: sedem_mpi_tests (label mpi, with
// SEDEM_MPI=ON) starts `mpirun -np 2` and `-np 4 --oversubscribe` of the sedem binary; sedem_thread_ranks_tests
// (SEDEM_RANKS_ON_THREADS, in every build) runs `sedem run --ranks N`, the same decomposition over threads of one
// process. The decomposition keeps the serial order of every sum, so the outputs must be identical byte for byte:
// time series (dt, energies, contacts, diagnostics), tracks, final particles, snapshots, profiles.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../app/read_file.hpp"
#include "../app/spawn.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kSource = SEDEM_SOURCE_DIR;

#ifdef SEDEM_RANKS_ON_THREADS
constexpr bool kOnThreads = true;
#else
constexpr bool kOnThreads = false;
#endif

// Runs sedem with `args` serially (ranks = 0: no mpirun, one team) or over `ranks` ranks: under mpirun with `ranks`
// processes, one thread each unless args say otherwise, or with --ranks (each rank one thread: a --threads in args is
// dropped); output in `log`. Returns the exit status.
int sedem(int ranks, std::vector<std::string> args, const fs::path& log) {
  std::vector<std::string> all;
#ifndef SEDEM_RANKS_ON_THREADS
  if (ranks > 0) all = {SEDEM_MPIEXEC, "-np", std::to_string(ranks), "--oversubscribe", "--bind-to", "none"};
#endif
  all.push_back(SEDEM_BINARY);
  for (std::size_t k = 0; k < args.size(); ++k) {
    if (kOnThreads && ranks > 0 && args[k] == "--threads") {
      ++k;
      continue;
    }
    all.push_back(args[k]);
  }
  if (kOnThreads) all.insert(all.end(), {"--ranks", std::to_string(ranks > 0 ? ranks : 1)});
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);  // CI runs as root
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  setenv("OMPI_MCA_mpi_yield_when_idle", "1", 1);  // oversubscribed: waiting ranks give up the core
  setenv("OMP_NUM_THREADS", "1", 0);
  return sedem::test::wait_status(sedem::test::start_program(std::move(all), log));
}

class Mpi : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sedem_mpi_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // Runs `scenario` with `sets` into dir_/name; the run must succeed.
  fs::path run(const std::string& name, int ranks, const fs::path& scenario, const std::vector<std::string>& sets,
               const std::vector<std::string>& extra = {}) {
    const fs::path out = dir_ / name;
    std::vector<std::string> args = {"run", scenario.string(), "-o", out.string(), "--force", "-q"};
    for (const auto& s : sets) {
      args.push_back("--set");
      args.push_back(s);
    }
    args.insert(args.end(), extra.begin(), extra.end());
    const fs::path log = dir_ / (name + ".log");
    EXPECT_EQ(sedem(ranks, args, log), 0) << sedem::test::read(log);
    return out;
  }

  // A copy of the stopped run `first`, as dir_/name, resumed on `ranks` (0: serial) until `until` [s]: its final
  // particles, time series and tracks are those of the run `whole` that was never stopped, byte for byte.
  void expect_resumes_as(const fs::path& first, const fs::path& whole, const std::string& name, int ranks,
                         const char* until) {
    const fs::path copy = dir_ / name, log = dir_ / (name + ".log");
    fs::copy(first, copy, fs::copy_options::recursive);
    ASSERT_EQ(sedem(ranks, {"resume", copy.string(), "--until", until, "-q"}, log), 0) << sedem::test::read(log);
    for (const char* f : {"particles_final.csv", "timeseries.csv", "tracks.csv"})
      EXPECT_EQ(sedem::test::read(whole / f), sedem::test::read(copy / f)) << f;
  }

  // The outputs of two runs are identical byte for byte (the first differing line is reported).
  static void expect_same(const fs::path& serial, const fs::path& parallel) {
    std::vector<std::string> files = {"timeseries.csv", "particles_final.csv", "tracks.csv"};
    for (const char* sub : {"snapshots", "profiles"})
      if (fs::exists(serial / sub))
        for (const auto& e : fs::directory_iterator(serial / sub))
          files.push_back(std::string(sub) + "/" + e.path().filename().string());
    for (const auto& f : files) {
      const std::string a = sedem::test::read(serial / f), b = sedem::test::read(parallel / f);
      ASSERT_FALSE(a.empty()) << serial / f;
      if (a == b) continue;
      std::size_t at = 0;
      while (at < a.size() && at < b.size() && a[at] == b[at]) ++at;
      const std::size_t line = static_cast<std::size_t>(std::count(a.begin(), a.begin() + at, '\n')) + 1;
      ADD_FAILURE() << f << " differs from the serial run at line " << line << " (" << parallel << ")";
    }
  }

  static nlohmann::json summary(const fs::path& run) {
    return nlohmann::json::parse(sedem::test::read(run / "summary.json"));
  }

  fs::path dir_;
};

TEST_F(Mpi, SettlingSuspensionMatchesSerialOn2And4Ranks) {
  // The fast S2 column (764 particles in a 4 mm tall box): the bisection cuts in height, particles settle through
  // the cuts. 2 ranks run hybrid with 2 OpenMP threads each.
  const fs::path file = kSource / "examples/sedimentation-fast.toml";
  const std::vector<std::string> sets = {"run.duration=0.03", "output.timeseries_interval=2e-3",
                                         "output.snapshot_interval=0.01"};
  const fs::path serial = run("serial", 0, file, sets);
  const fs::path two = run("two", 2, file, sets, {"--threads", "2"});
  const fs::path four = run("four", 4, file, sets);
  // 3 ranks split 1 : 2, and re-decomposed at every list build (threshold 1).
  const fs::path three = run("three", 3, file, sets, {"--imbalance", "1"});
  expect_same(serial, two);
  expect_same(serial, four);
  expect_same(serial, three);
  const auto j = summary(four);
  EXPECT_EQ(j["decomposition"]["ranks"], 4);
  // Balanced by count: at most the rebalancing threshold (1.1) apart from the mean, plus one particle; the settling
  // column was re-cut at least once, and particles crossed the cuts.
  EXPECT_LE(j["decomposition"]["particles_per_rank_max"].get<double>(), 1.1 * 764 / 4 + 1);
  EXPECT_GE(j["decomposition"]["decompositions"].get<int>(), 2);
  EXPECT_GT(j["decomposition"]["migrations"].get<std::int64_t>(), 0);
  EXPECT_GT(summary(three)["decomposition"]["decompositions"].get<int>(), 10);
}

TEST_F(Mpi, FrictionalAdhesiveBedMatchesSerial) {
  // 902 settled spheres given friction 0.3 and K_ad = 20 N/m: ~1700 contacts, hysteresis and tangential springs on
  // pairs that straddle the cuts.
  const fs::path file = kSource / "tests/mpi/bed.toml";
  const fs::path serial = run("serial", 0, file, {});
  expect_same(serial, run("two", 2, file, {}));
  expect_same(serial, run("four", 4, file, {}));
  const auto j = summary(serial);
  EXPECT_GT(j["final"]["contacts"].get<double>(), 1500);  // the bed is in contact throughout
  EXPECT_GT(j["neighbor_builds"].get<int>(), 20);         // and rebuilt (history carried by id) while loaded
}

// [output] h5part: rank 0 writes the H5Part series from its gathered copy, the serial run's numbers (h5dump at full
// precision prints every group, dataset and attribute; the files differ only in HDF5's object timestamps).
TEST_F(Mpi, H5PartSeriesMatchesSerial) {
  const fs::path file = kSource / "examples/sedimentation-fast.toml";
  const std::vector<std::string> sets = {"run.duration=0.02", "output.timeseries_interval=2e-3",
                                         "output.snapshot_interval=0.01", "output.h5part=true"};
  const fs::path serial = run("serial", 0, file, sets), two = run("two", 2, file, sets);
  expect_same(serial, two);
  auto dump = [&](const fs::path& out) {
    const fs::path text = dir_ / (out.filename().string() + ".h5dump");
    const std::string command =
        "h5dump -m %.17g '" + (out / "snapshots.h5part").string() + "' > '" + text.string() + "'";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    const std::string all = sedem::test::read(text);
    return all.substr(all.find('\n') + 1);  // after the first line, which names the file
  };
  const std::string a = dump(serial), b = dump(two);
  EXPECT_NE(a.find("GROUP \"Step#2\""), std::string::npos) << a.substr(0, 2000);
  EXPECT_GT(a.size(), 100000u);
  EXPECT_TRUE(a == b) << "snapshots.h5part of 2 ranks differs from the serial run's";
}

TEST_F(Mpi, RotatingBedMatchesSerialAndResumes) {
  // The bed with rotating spheres and rolling and twisting resistance: omega rides with the ghosts, the torques'
  // other side with the pair slots, the rolling springs with the pair and plane history. 2 ranks with 2 threads
  // (loops split: threshold lowered), 4 ranks, and a checkpoint of 2 ranks resumed serially: all the serial bits.
  setenv("SEDEM_SERIAL_BELOW", "128", 1);
  struct Restore {
    ~Restore() { unsetenv("SEDEM_SERIAL_BELOW"); }
  } restore;
  const fs::path file = kSource / "tests/mpi/bed.toml";
  const std::vector<std::string> sets = {"contact.rotation=true", "material.rolling_friction=0.1",
                                         "material.twisting_friction=0.05"};
  const fs::path serial = run("serial", 0, file, sets);
  expect_same(serial, run("two", 2, file, sets, {"--threads", "2"}));
  expect_same(serial, run("four", 4, file, sets));
  std::vector<std::string> half = sets;
  half.push_back("run.duration=1e-4");
  const fs::path first = run("first", 2, file, half);
  const fs::path log = dir_ / "resume.log";
  ASSERT_EQ(sedem(0, {"resume", first.string(), "--until", "2e-4", "-q"}, log), 0) << sedem::test::read(log);
  for (const char* f : {"particles_final.csv", "timeseries.csv", "tracks.csv"})
    EXPECT_EQ(sedem::test::read(serial / f), sedem::test::read(first / f)) << f;
  // The spheres turned: particles_final.csv has the spin columns, and they are not all zero.
  const std::string final = sedem::test::read(serial / "particles_final.csv");
  ASSERT_NE(final.find("wx[rad/s],wy[rad/s],wz[rad/s]"), std::string::npos);
  EXPECT_GT(summary(serial)["final"]["contacts"].get<double>(), 1500);
  std::size_t lines = 0, still = 0;
  for (std::size_t begin = final.find('\n') + 1, end; (end = final.find('\n', begin)) != std::string::npos;
       begin = end + 1) {
    ++lines;
    still += std::string_view(final).substr(begin, end - begin).ends_with(",0,0,0");
  }
  EXPECT_EQ(lines, 902u);
  EXPECT_LT(still, 90u);
}

TEST_F(Mpi, PeriodicBedMatchesSerial) {
  // The same bed with periodic laterals: ghosts across x = 0 = W keep their coordinates, the minimum image does the
  // rest; the box is wider than tall, so the first cut is lateral.
  const fs::path file = kSource / "tests/mpi/bed.toml";
  const std::vector<std::string> sets = {"domain.lateral=periodic"};
  const fs::path serial = run("serial", 0, file, sets);
  expect_same(serial, run("two", 2, file, sets));
  expect_same(serial, run("four", 4, file, sets));
}

TEST_F(Mpi, MigrationUnderPistonLoadMatchesSerial) {
  // The fast piston case at 10x the pressure: the piston drives the liquid (and the particles) down through the
  // cuts and reaches the cake; its force is a reduction over ranks in id order.
  const fs::path file = kSource / "examples/piston-fast.toml";
  const std::vector<std::string> sets = {"run.duration=0.07",           "piston.pressure=1e5",
                                         "material.youngs_modulus=1e6", "material.adhesion=0",
                                         "contact.chatter_guard=1",     "output.snapshot_interval=0.035"};
  const fs::path serial = run("serial", 0, file, sets);
  const fs::path two = run("two", 2, file, sets);
  const fs::path four = run("four", 4, file, sets);
  expect_same(serial, two);
  expect_same(serial, four);
  EXPECT_GT(summary(four)["decomposition"]["migrations"].get<std::int64_t>(), 100);
  EXPECT_GT(summary(serial)["final"]["piston_contacts"].get<double>(), 0);  // loaded at the end
}

TEST_F(Mpi, StagedProtocolMatchesSerial) {
  // tests/app/staged.toml: a condition ("settled", decided by rank 0 at a row and agreed in the next step), a piston
  // placed on the packing (a maximum over ranks), a time with a ramp, a hold. Every rank reconfigures at one step.
  // Shortened: settled at 0.155 s, stage 2 at 0.165 s, stage 3 at 0.175 s.
  const fs::path file = kSource / "tests/app/staged.toml";
  const std::vector<std::string> sets = {"run.duration=0.19", "stage.1.start=0.165", "stage.1.hold=0.01"};
  const fs::path serial = run("serial", 0, file, sets);
  expect_same(serial, run("two", 2, file, sets, {"--imbalance", "1"}));
  EXPECT_EQ(summary(serial)["final"]["stage"], 3);
}

TEST_F(Mpi, CheckpointOf2RanksResumesOn1And4) {
  // Stop at t = 0.015 s on 2 ranks, continue to 0.03 s serially and on 4 ranks: both equal the uninterrupted
  // serial run (the checkpoint is the serial state, whatever the rank count that wrote it).
  const fs::path file = kSource / "examples/sedimentation-fast.toml";
  const std::vector<std::string> sets = {"run.duration=0.03", "output.timeseries_interval=2e-3",
                                         "output.snapshot_interval=0.01"};
  const fs::path whole = run("whole", 0, file, sets);
  const fs::path first =
      run("first", 2, file, {"run.duration=0.015", "output.timeseries_interval=2e-3", "output.snapshot_interval=0.01"});
  expect_resumes_as(first, whole, "on1", 0, "0.03");
  expect_resumes_as(first, whole, "on4", 4, "0.03");
}

TEST_F(Mpi, OnlyRunAndResumeAreDistributed) {
  if (kOnThreads) GTEST_SKIP() << "mpirun only: --ranks is an option of run and resume";
  const fs::path log = dir_ / "check.log";
  EXPECT_EQ(sedem(2, {"check", (kSource / "examples/demo.toml").string()}, log), 2);
  EXPECT_NE(sedem::test::read(log).find("only `sedem run` and `sedem resume` run over MPI"), std::string::npos)
      << sedem::test::read(log);
}

TEST_F(Mpi, BadInputIsReportedOnceAndNothingIsWritten) {
  const fs::path log = dir_ / "bad.log", out = dir_ / "bad";
  EXPECT_EQ(sedem(2,
                  {"run", (kSource / "examples/demo.toml").string(), "-o", out.string(), "--set",
                   "material.restitution_energy=2"},
                  log),
            2);
  const std::string text = sedem::test::read(log);
  const std::string key = "restitution_energy";
  const auto first = text.find(key);
  ASSERT_NE(first, std::string::npos) << text;
  EXPECT_EQ(text.find("sedem: error", text.find("sedem: error") + 1), std::string::npos) << text;  // one report
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

namespace {
TEST_F(Mpi, AFeedIsRefusedAndNothingIsWritten) {
  // A feed adds particles during the run, which the decomposition cannot take: refused before anything is written.
  const fs::path log = dir_ / "feed.log", out = dir_ / "feed";
  EXPECT_EQ(
      sedem(2, {"run", (kSource / "examples/demo.toml").string(), "-o", out.string(), "--set", "feed.rate=1e-10"}, log),
      2);
  EXPECT_NE(sedem::test::read(log).find("[feed]: a feed adds particles during the run, which a run over ranks (mpirun "
                                        "or --ranks) cannot take yet"),
            std::string::npos)
      << sedem::test::read(log);
  EXPECT_FALSE(fs::exists(out));
}
}  // namespace

namespace {
// The column coupling (MODEL.md §17): its slab sums over particles are fixed-point integers reduced over the ranks,
// so a distributed run is the serial run bit for bit, and the slabs' outputs (the column's series columns, the
// profiles' fluid_flux and fluid_pressure) are rank 0's copy of the last step's column.
TEST_F(Mpi, ColumnCouplingMatchesSerialOn2And3Ranks) {
  // The fast S2 column settling under the column coupling: the return flow and the pressure gradient of every slab
  // sum particles of several ranks. 2 ranks hybrid with 2 threads, re-cut as they like; 3 ranks on the first cuts
  // (imbalance 100), which particles settle through (a suspension settling as one would move with re-cuts, none
  // crossing).
  const fs::path file = kSource / "examples/sedimentation-fast.toml";
  const std::vector<std::string> sets = {"fluid.coupling=\"column\"", "run.duration=0.01",
                                         "output.timeseries_interval=1e-3", "output.snapshot_interval=5e-3",
                                         "output.profile_times=[5e-3]"};
  const fs::path serial = run("serial", 0, file, sets);
  const fs::path two = run("two", 2, file, sets, {"--threads", "2"});
  const fs::path three = run("three", 3, file, sets, {"--imbalance", "100"});
  expect_same(serial, two);
  expect_same(serial, three);
  const std::string series = sedem::test::read(serial / "timeseries.csv");
  EXPECT_NE(series.find("column_pressure_drop[Pa]"), std::string::npos);
  for (const auto& e : fs::directory_iterator(serial / "profiles"))  // compared above
    EXPECT_NE(sedem::test::read(e.path()).find("fluid_pressure[Pa]"), std::string::npos) << e.path();
  EXPECT_GT(summary(three)["decomposition"]["migrations"].get<std::int64_t>(), 0);
  // The suspension's fluid carries its buoyant weight: the column's pressure difference is far from 0 (a column
  // reduced on one rank only would give another value, and another run).
  EXPECT_LT(summary(serial)["final"]["column_pressure_drop"].get<double>(), -1.0);
}

TEST_F(Mpi, ColumnFiltrationUnderThePistonMatchesSerialAndResumes) {
  // examples/column-filtration.toml: the piston's Darcy law takes R_col from the drag coefficients of every rank's
  // particles, and the filtrate drives the suspension down through the cuts. Straight on 1, 2 and 3 ranks; stopped
  // at half time on 2 ranks and resumed on 1 and on 3: all the same, byte for byte.
  const fs::path file = kSource / "examples/column-filtration.toml";
  auto sets = [](const char* duration) {
    return std::vector<std::string>{std::string("run.duration=") + duration, "output.timeseries_interval=2e-4",
                                    "output.snapshot_interval=2e-3", "output.profile_times=[1e-3]"};
  };
  const fs::path serial = run("serial", 0, file, sets("0.004"));
  expect_same(serial, run("two", 2, file, sets("0.004")));
  const fs::path three = run("three", 3, file, sets("0.004"), {"--imbalance", "1"});  // re-cut at every list build
  expect_same(serial, three);
  EXPECT_GT(summary(three)["decomposition"]["decompositions"].get<int>(), 10);
  const auto j = summary(serial);
  EXPECT_LT(j["final"]["piston_velocity"].get<double>(), -1e-3);  // the piston moves, the filtrate flows
  // The suspension's drag: the column's pressure difference, from the particles of every rank, is part of P_press.
  EXPECT_GT(j["final"]["column_pressure_drop"].get<double>(), 1.0);
  const fs::path first = run("first", 2, file, sets("0.002"));
  expect_resumes_as(first, serial, "on1", 0, "0.004");
  expect_resumes_as(first, serial, "on3", 3, "0.004");
}
}  // namespace
