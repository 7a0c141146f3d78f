// [output] h5part: snapshots.h5part holds the snapshot series in the H5Part layout (a /Step#k group per snapshot with
// TimeValue, x, y, z and every point array of the .vtp, each with its unit), the same numbers as the .vtp files; a
// resumed run continues it without a step twice and bit for bit as an uninterrupted run; off, nothing is written.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "../io/vtp_reader.hpp"
#include "demo_fixture.hpp"
#include "read_file.hpp"
#include "spawn.hpp"

namespace {
namespace fs = std::filesystem;
using sedem::test::read;

// The few reads the tests need, on an open file (HDF5 C API; failures are test failures, not exceptions).
class H5 {
 public:
  explicit H5(const fs::path& path) : file_(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {}
  ~H5() {
    if (file_ >= 0) H5Fclose(file_);
  }
  bool ok() const { return file_ >= 0; }
  // The names of the links in a group, sorted.
  std::set<std::string> members(const std::string& group) const {
    std::set<std::string> out;
    H5Literate_by_name(
        file_, group.c_str(), H5_INDEX_NAME, H5_ITER_INC, nullptr,
        [](hid_t, const char* name, const H5L_info_t*, void* op) -> herr_t {
          static_cast<std::set<std::string>*>(op)->insert(name);
          return 0;
        },
        &out, H5P_DEFAULT);
    return out;
  }
  std::vector<double> doubles(const std::string& name) const {
    const hid_t set = H5Dopen2(file_, name.c_str(), H5P_DEFAULT);
    if (set < 0) return {};
    const hid_t space = H5Dget_space(set);
    std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
    if (!v.empty()) H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(space);
    H5Dclose(set);
    return v;
  }
  double number_attribute(const std::string& object, const char* key) const {
    double v = std::nan("");
    const hid_t a = H5Aopen_by_name(file_, object.c_str(), key, H5P_DEFAULT, H5P_DEFAULT);
    if (a >= 0) H5Aread(a, H5T_NATIVE_DOUBLE, &v), H5Aclose(a);
    return v;
  }
  std::string text_attribute(const std::string& object, const char* key) const {
    const hid_t a = H5Aopen_by_name(file_, object.c_str(), key, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0) return {};
    const hid_t type = H5Aget_type(a);
    std::string s(H5Tget_size(type), '\0');
    H5Aread(a, type, s.data());
    H5Tclose(type);
    H5Aclose(a);
    return s.substr(0, s.find('\0'));
  }

 private:
  hid_t file_;
};

// The times listed in snapshots.pvd, as numbers.
std::vector<double> pvd_times(const fs::path& pvd) {
  const std::string text = read(pvd);
  std::vector<double> times;
  for (std::size_t at = 0; (at = text.find("timestep=\"", at)) != std::string::npos;)
    times.push_back(std::stod(text.substr(at += 10)));
  return times;
}

class H5PartOutput : public sedem::test::DemoRunTest {
 protected:
  H5PartOutput() : DemoRunTest("sedem_h5part_") {}
  int sedem(const std::vector<std::string>& args) {
    return sedem::test::wait_status_for(sedem::test::start(args, log_, sedem::test::Log::kAppend), 300);
  }
  static std::vector<std::string> sets() { return {"output.snapshot_interval=0.01", "output.h5part=true"}; }
};

TEST_F(H5PartOutput, HoldsEverySnapshotWithItsArraysUnitsAndTime) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(sedem(run_args(out.string(), 0.03, sets())), 0) << read(log_);
  const std::vector<double> times = pvd_times(out / "snapshots.pvd");
  ASSERT_EQ(times.size(), 4u);  // t = 0, 0.01, 0.02, 0.03
  for (const auto& e : fs::directory_iterator(out / "snapshots"))
    EXPECT_FALSE(e.path().extension() == ".h5part") << e.path() << ": a step file left after the series was written";
  H5 f(out / "snapshots.h5part");
  ASSERT_TRUE(f.ok());
  std::set<std::string> expected_root = {"species_names"};
  for (std::size_t k = 0; k < times.size(); ++k) expected_root.insert("Step#" + std::to_string(k));
  EXPECT_EQ(f.members("/"), expected_root);
  EXPECT_NE(f.text_attribute("/", "description").find("H5Part"), std::string::npos);

  const std::set<std::string> arrays = {"x",          "y",          "z",          "id",       "species",  "radius",
                                        "velocity_0", "velocity_1", "velocity_2", "contacts", "pressure", "force_0",
                                        "force_1",    "force_2",    "stress_0",   "stress_1", "stress_2", "stress_3",
                                        "stress_4",   "stress_5",   "stress_6",   "stress_7", "stress_8"};
  for (std::size_t k = 0; k < times.size(); ++k) {
    const std::string step = "/Step#" + std::to_string(k);
    EXPECT_EQ(f.members(step), arrays) << step;
    EXPECT_EQ(f.number_attribute(step, "TimeValue"), times[k]) << step;
    EXPECT_EQ(f.text_attribute(step, "TimeValue_unit"), "s");
    for (const std::string& a : arrays) {
      EXPECT_FALSE(f.text_attribute(step + "/" + a, "unit").empty()) << step << "/" << a << " has no unit";
      EXPECT_FALSE(f.text_attribute(step + "/" + a, "description").empty()) << step << "/" << a;
    }
    EXPECT_EQ(f.text_attribute(step + "/x", "unit"), "m");
    EXPECT_EQ(f.text_attribute(step + "/velocity_2", "unit"), "m/s");
    EXPECT_EQ(f.text_attribute(step + "/force_2", "unit"), "N");
    EXPECT_EQ(f.text_attribute(step + "/pressure", "unit"), "Pa");

    // The same numbers as the step's .vtp: positions, a vector's last component, a scalar.
    char name[64];
    std::snprintf(name, sizeof name, "snapshot_%06zu.vtp", k);
    const sedem::io::VtpReader vtp(read(out / "snapshots" / name));
    const std::vector<double> points = vtp.decode<double>("Points"), force = vtp.decode<double>("force");
    const std::vector<double> x = f.doubles(step + "/x"), z = f.doubles(step + "/z"), fz = f.doubles(step + "/force_2");
    ASSERT_EQ(3 * x.size(), points.size()) << step;
    ASSERT_GT(x.size(), 100u);
    for (std::size_t i = 0; i < x.size(); ++i) {
      ASSERT_EQ(x[i], points[3 * i]) << step << " particle " << i;
      ASSERT_EQ(z[i], points[3 * i + 2]) << step << " particle " << i;
      ASSERT_EQ(fz[i], force[3 * i + 2]) << step << " particle " << i;
    }
    EXPECT_EQ(f.doubles(step + "/pressure"), vtp.decode<double>("pressure")) << step;
  }
  // The particles moved between the first and the last step (each step is its own snapshot, not one copied).
  EXPECT_NE(f.doubles("/Step#0/z"), f.doubles("/Step#3/z"));
}

TEST_F(H5PartOutput, ResumeContinuesTheSeriesBitForBitWithoutAStepTwice) {
  const fs::path reference = dir_ / "reference", out = dir_ / "resumed";
  ASSERT_EQ(sedem(run_args(reference.string(), 0.05, sets())), 0) << read(log_);
  ASSERT_EQ(sedem(run_args(out.string(), 0.03, sets())), 0) << read(log_);
  ASSERT_EQ(sedem({"resume", out.string(), "--until", "0.05", "--quiet", "--threads", "1"}), 0) << read(log_);
  H5 a(reference / "snapshots.h5part"), b(out / "snapshots.h5part");
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a.members("/").size(), 7u);  // species_names and t = 0, 0.01, ..., 0.05
  EXPECT_EQ(a.members("/"), b.members("/"));
  for (int k = 0; k < 6; ++k) {
    const std::string step = "/Step#" + std::to_string(k);
    EXPECT_EQ(a.number_attribute(step, "TimeValue"), b.number_attribute(step, "TimeValue")) << step;
    for (const char* array : {"x", "y", "z", "velocity_2", "contacts", "stress_8"})
      EXPECT_EQ(a.doubles(step + "/" + array), b.doubles(step + "/" + array)) << step << "/" << array;
  }
  EXPECT_EQ(b.number_attribute("/Step#5", "TimeValue"), 0.05);
}

// A run stopped by SIGTERM keeps its step files (no series yet: it is written at the end) and resume completes it.
TEST_F(H5PartOutput, InterruptedRunKeepsItsStepsAndResumeCompletesTheSeries) {
  const fs::path reference = dir_ / "reference", out = dir_ / "stopped";
  ASSERT_EQ(sedem(run_args(reference.string(), 0.05, sets())), 0) << read(log_);
  const pid_t pid = sedem::test::start(run_args(out.string(), 0.05, sets()), log_, sedem::test::Log::kAppend);
  ASSERT_TRUE(sedem::test::wait_until([&] { return fs::exists(out / "snapshots" / "step_000001.h5part"); }, 120));
  ::kill(pid, SIGTERM);
  const int status = sedem::test::wait_status(pid);
  if (status == 0) GTEST_SKIP() << "the run finished before SIGTERM reached it";
  ASSERT_EQ(status, 3) << read(log_);
  EXPECT_FALSE(fs::exists(out / "snapshots.h5part"));
  EXPECT_TRUE(fs::exists(out / "snapshots" / "step_000000.h5part"));
  ASSERT_EQ(sedem({"resume", out.string(), "--quiet", "--threads", "1"}), 0) << read(log_);
  H5 a(reference / "snapshots.h5part"), b(out / "snapshots.h5part");
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.members("/"), b.members("/"));
  for (int k = 0; k < 6; ++k)
    for (const char* array : {"x", "z", "velocity_0", "pressure"})
      EXPECT_EQ(a.doubles("/Step#" + std::to_string(k) + "/" + array),
                b.doubles("/Step#" + std::to_string(k) + "/" + array))
          << k << " " << array;
}

TEST_F(H5PartOutput, OffByDefaultWritesNoneOfIt) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(sedem(run_args(out.string(), 0.01, {"output.snapshot_interval=0.005"})), 0) << read(log_);
  EXPECT_FALSE(fs::exists(out / "snapshots.h5part"));
  for (const auto& e : fs::directory_iterator(out / "snapshots")) EXPECT_NE(e.path().extension(), ".h5part");
}

}  // namespace
