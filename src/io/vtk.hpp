// ParaView output: one VTK XML PolyData (.vtp) file per frame, binary appended, and the .pvd collection
// that lists the frames with their times.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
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

// The data of a whole file: TIME [s] (the frame's time, which ParaView shows and animates by) and named arrays of
// strings (a species' name per species index).
struct FieldData {
  double time = 0;
  std::vector<std::pair<std::string, std::vector<std::string>>> strings;
};

// Writes p as points (one vertex cell each) with point data radius (Float64), species (Int32), id (Int64),
// velocity (Float64 x3) and the extra arrays, raw-appended (UInt64 headers, little-endian), and the field data,
// atomically. Throws RuntimeError when an extra array has the wrong size, no name or a name already used.
void write_vtp(const std::filesystem::path& path, const Particles& p, const std::vector<PointArray>& extra,
               const FieldData& field);

// A per-point or per-cell array: Float64 values, or Int64 integers when `values` is empty; component-major per
// tuple (t0[0..components), t1[...], ...).
struct DataArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
  std::vector<std::int64_t> integers;
};

// Points and their cells: line segments or polygons (each cell lists its points in `connectivity`; `offsets` holds
// the end of each cell there).
struct PolyData {
  std::vector<double> points;  // x, y, z of each point [m]
  bool polygons = false;       // the cells are polygons; else lines (polylines)
  std::vector<std::int64_t> connectivity, offsets;
  std::vector<DataArray> point_data, cell_data;
};

// Writes d with the field data, atomically; RuntimeError when an array does not match the points or cells.
void write_vtp(const std::filesystem::path& path, const PolyData& d, const FieldData& field);

// An array made while the file is written, for data too large to hold twice (the contact network): produce(put)
// calls put(v) for every value in order, `tuples` x `components` of them (Int64 values when `integers`, else
// Float64). The values pass through a small buffer, so the file is never held in memory.
struct StreamedArray {
  using Put = std::function<void(double)>;
  using PutInteger = std::function<void(std::int64_t)>;
  std::string name;
  int components = 1;
  bool integers = false;
  std::function<void(const Put&)> produce;                 // Float64 arrays
  std::function<void(const PutInteger&)> produce_integers;  // Int64 arrays
};

// Polylines or polygons made while written: `points` points, `cells` cells and `connections` entries of the
// connectivity; `points_xyz` (3 components), `connectivity` and `offsets` (Int64) as in PolyData (their names are
// not used).
struct StreamedPolyData {
  std::size_t points = 0, cells = 0, connections = 0;
  bool polygons = false;
  StreamedArray points_xyz, connectivity, offsets;
  std::vector<StreamedArray> cell_data;
};

// Writes d with the field data, atomically. Throws RuntimeError (and leaves no file) when an array makes a number of
// values other than its size.
void write_vtp(const std::filesystem::path& path, const StreamedPolyData& d, const FieldData& field);

// A .pvd collection; file names are relative to the .pvd file's directory. write() rewrites it atomically.
class PvdSeries {
 public:
  explicit PvdSeries(std::filesystem::path pvd_path) : pvd_path_(std::move(pvd_path)) {}
  // A file at `time`; `part` numbers the datasets of one time (ParaView opens them as the blocks of one frame).
  void add(double time, const std::string& relative_file, int part = 0) {
    entries_.push_back({time, relative_file, part});
  }
  void write() const;
  const std::filesystem::path& path() const { return pvd_path_; }

 private:
  std::filesystem::path pvd_path_;
  struct Entry {
    double time;  // [s]
    std::string file;
    int part;
  };
  std::vector<Entry> entries_;
};

}  // namespace sedem::io
