// ParaView output: one VTK XML PolyData (.vtp) file per frame, binary appended, and the .pvd collection
// that lists the frames with their times.
#pragma once
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/particles.hpp"

namespace sedem::io {

// An extra per-point array (Float64). values are point-major: v0[0..components), v1[...], ...
struct PointArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

// Writes p as points (one vertex cell each) with point data radius (Float64), species (Int32), id (Int64),
// velocity (Float64 x3) and the extra arrays, raw-appended (UInt64 headers, little-endian), atomically.
// Throws RuntimeError when an extra array has the wrong size, no name or a name already used.
void write_vtp(const std::filesystem::path& path, const Particles& p, const std::vector<PointArray>& extra);

// A .pvd collection; file names are relative to the .pvd file's directory. write() rewrites it atomically.
class PvdSeries {
 public:
  explicit PvdSeries(std::filesystem::path pvd_path) : pvd_path_(std::move(pvd_path)) {}
  void add(double time, const std::string& relative_file) { entries_.emplace_back(time, relative_file); }
  void write() const;
  const std::filesystem::path& path() const { return pvd_path_; }

 private:
  std::filesystem::path pvd_path_;
  std::vector<std::pair<double, std::string>> entries_;  // time [s], file
};

}  // namespace sedem::io
