// Every output of a piston run describes itself: each CSV header cell is name[unit], each number of summary.json
// has its unit in summary.json's "units", each HDF5 dataset of the checkpoint has a unit and a description, the
// checkpoint's strings are HDF5 strings, every dataset of snapshots.h5part has its unit too, and every .vtp has TIME
// field data. A new column, key or dataset without a unit fails here.
#include <gtest/gtest.h>

#include <hdf5.h>

#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "demo_fixture.hpp"
#include "read_file.hpp"
#include "spawn.hpp"

namespace {
namespace fs = std::filesystem;
using sedem::test::read;

class OutputUnits : public sedem::test::DemoRunTest {
 protected:
  OutputUnits() : DemoRunTest("sedem_units_") {}
};

// Numbers of `value` without a unit in `units` (a string covers a whole object), as JSON paths.
void missing_units(const nlohmann::json& value, const nlohmann::json& units, const std::string& path,
                   std::vector<std::string>& missing) {
  if (units.is_string() && !units.get<std::string>().empty()) return;
  if (value.is_object()) {
    for (const auto& [key, v] : value.items())
      missing_units(v, units.is_object() && units.contains(key) ? units[key] : nlohmann::json(), path + "." + key,
                    missing);
  } else if (value.is_array()) {
    for (std::size_t k = 0; k < value.size(); ++k) missing_units(value[k], units, path, missing);
  } else if (value.is_number()) {
    missing.push_back(path);
  }
}

std::string string_attribute(hid_t object, const char* name) {
  if (H5Aexists(object, name) <= 0) return {};
  const hid_t attr = H5Aopen(object, name, H5P_DEFAULT);
  const hid_t type = H5Aget_type(attr);
  std::string value;
  if (H5Tget_class(type) == H5T_STRING && !H5Tis_variable_str(type)) {
    value.assign(H5Tget_size(type), '\0');
    H5Aread(attr, type, value.data());
    value = value.substr(0, value.find('\0'));
  }
  H5Tclose(type);
  H5Aclose(attr);
  return value;
}

struct DatasetReport {
  std::vector<std::string> without_unit, without_description, byte_arrays;
  std::size_t datasets = 0;
};

herr_t visit_object(hid_t object, const char* name, const H5O_info_t* info, void* data) {
  auto& report = *static_cast<DatasetReport*>(data);
  if (info->type != H5O_TYPE_DATASET) return 0;
  ++report.datasets;
  const hid_t set = H5Dopen2(object, name, H5P_DEFAULT);
  if (string_attribute(set, "unit").empty()) report.without_unit.emplace_back(name);
  if (string_attribute(set, "description").empty()) report.without_description.emplace_back(name);
  const hid_t type = H5Dget_type(set);
  if (H5Tget_class(type) == H5T_INTEGER && H5Tget_size(type) == 1 && !std::string(name).ends_with("/unloading"))
    report.byte_arrays.emplace_back(name);  // text stored as bytes (what format 3 did)
  H5Tclose(type);
  H5Dclose(set);
  return 0;
}

TEST_F(OutputUnits, EveryFieldOfAPistonRunHasAUnit) {
  const fs::path out = dir_ / "run";
  const int status = sedem::test::wait_status_for(
      sedem::test::start(
          {"run", (fs::path(SEDEM_SOURCE_DIR) / "examples" / "piston-fast.toml").string(), "--output", out.string(),
           "--quiet", "--threads", "1", "--set", "run.duration=0.01", "--set", "output.snapshot_interval=0.005",
           "--set", "output.profile_times=[0.005]", "--set", "output.h5part=true"},
          log_),
      300);
  ASSERT_EQ(status, 0) << read(log_);

  // CSV: every header cell is name[unit].
  const std::regex cell(R"(^[^\[\],]+\[[^\[\],]+\]$)");
  std::size_t csv_files = 0;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (e.path().extension() != ".csv") continue;
    ++csv_files;
    const std::string text = read(e.path());
    std::stringstream header(text.substr(0, text.find('\n')));
    for (std::string name; std::getline(header, name, ',');)
      EXPECT_TRUE(std::regex_match(name, cell)) << e.path() << ": column \"" << name << "\" has no [unit]";
  }
  EXPECT_GE(csv_files, 5u) << "timeseries, tracks, particles_final and two profiles";

  // summary.json: every number has its unit.
  const auto summary = nlohmann::json::parse(read(out / "summary.json"));
  ASSERT_TRUE(summary.contains("units")) << summary.dump(2);
  std::vector<std::string> missing;
  for (const auto& [key, value] : summary.items())
    if (key != "units")
      missing_units(value, summary["units"].contains(key) ? summary["units"][key] : nlohmann::json(), key, missing);
  for (const auto& m : missing) ADD_FAILURE() << "summary.json: " << m << " has no unit";
  EXPECT_EQ(summary["units"]["final"]["piston_particle_pressure"], "Pa");

  // checkpoint.h5: every dataset has a unit and a description; no text as bytes; the scenario is a string.
  const hid_t file = H5Fopen((out / "checkpoint.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  DatasetReport report;
  ASSERT_GE(H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, visit_object, &report, H5O_INFO_BASIC), 0);
  EXPECT_GT(report.datasets, 50u);
  for (const auto& d : report.without_unit) ADD_FAILURE() << "checkpoint.h5: " << d << " has no unit attribute";
  for (const auto& d : report.without_description) ADD_FAILURE() << "checkpoint.h5: " << d << " has no description";
  for (const auto& d : report.byte_arrays) ADD_FAILURE() << "checkpoint.h5: " << d << " is stored as bytes";
  for (const char* group : {"system/walls/bottom", "system/walls/piston", "system/piston", "system/controller"})
    EXPECT_GT(H5Lexists(file, group, H5P_DEFAULT), 0) << group;
  const hid_t scenario = H5Dopen2(file, "scenario", H5P_DEFAULT);
  const hid_t type = H5Dget_type(scenario);
  EXPECT_EQ(H5Tget_class(type), H5T_STRING);
  H5Tclose(type);
  H5Dclose(scenario);
  const hid_t steps = H5Dopen2(file, "system/counters/steps", H5P_DEFAULT);
  const hid_t steps_type = H5Dget_type(steps);
  EXPECT_EQ(H5Tget_class(steps_type), H5T_INTEGER);
  H5Tclose(steps_type);
  H5Dclose(steps);
  H5Fclose(file);

  // snapshots.h5part: the same for every dataset of every step.
  const hid_t series = H5Fopen((out / "snapshots.h5part").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(series, 0);
  DatasetReport steps_report;
  ASSERT_GE(H5Ovisit2(series, H5_INDEX_NAME, H5_ITER_INC, visit_object, &steps_report, H5O_INFO_BASIC), 0);
  EXPECT_GT(steps_report.datasets, 3u * 23);  // t = 0, 0.005, 0.01: x, y, z and 20 point array components each
  for (const auto& d : steps_report.without_unit) ADD_FAILURE() << "snapshots.h5part: " << d << " has no unit";
  for (const auto& d : steps_report.without_description)
    ADD_FAILURE() << "snapshots.h5part: " << d << " has no description";
  H5Fclose(series);

  // Every .vtp has its time; the contact network series is there.
  std::size_t vtp_files = 0;
  for (const auto& e : fs::directory_iterator(out / "snapshots")) {
    ++vtp_files;
    EXPECT_NE(read(e.path()).find("Name=\"TIME\""), std::string::npos) << e.path();
  }
  EXPECT_GE(vtp_files, 9u) << "3 snapshots x (particles, contacts, walls)";
  EXPECT_TRUE(fs::exists(out / "contacts.pvd"));
}

}  // namespace
