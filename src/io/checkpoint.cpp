// HDF5 checkpoint writer and reader. Layout: /format_version, /scenario (resolved TOML as bytes),
// /progress/*, /system/* (particle arrays, scalars), /system/pairs/*, /system/walls/<k>/*. Every dataset is
// chunked with the Fletcher-32 filter, so HDF5 itself verifies each one on read.
#include "io/checkpoint.hpp"

#include <hdf5.h>

#include <algorithm>
#include <type_traits>

#include <fmt/format.h>

#include "core/error.hpp"
#include "io/atomic_file.hpp"

namespace sedem::io {
namespace {

template <class T>
hid_t h5_type() {
  if constexpr (std::is_same_v<T, double>)
    return H5T_NATIVE_DOUBLE;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return H5T_NATIVE_INT64;
  else if constexpr (std::is_same_v<T, std::uint64_t>)
    return H5T_NATIVE_UINT64;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return H5T_NATIVE_INT32;
  else if constexpr (std::is_same_v<T, std::uint32_t>)
    return H5T_NATIVE_UINT32;
  else
    return H5T_NATIVE_UINT8;
}

// An HDF5 handle closed by the given function when it goes out of scope.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id_; }
  bool ok() const { return id_ >= 0; }
  hid_t release() {  // the caller closes it (and checks the result)
    const hid_t id = id_;
    id_ = -1;
    return id;
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

class Writer {
 public:
  explicit Writer(hid_t file) : file_(file) {}

  void group(const std::string& name) {
    Handle g(H5Gcreate2(file_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    check(g.ok(), name);
  }

  template <class T>
  void vector(const std::string& name, const std::vector<T>& v) {
    const hsize_t n = v.size();
    Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
    Handle props(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    if (n > 0) {
      const hsize_t chunk = std::min<hsize_t>(n, 1 << 16);
      check(H5Pset_chunk(props, 1, &chunk) >= 0 && H5Pset_fletcher32(props) >= 0, name);
    }
    Handle set(H5Dcreate2(file_, name.c_str(), h5_type<T>(), space, H5P_DEFAULT, props, H5P_DEFAULT), H5Dclose);
    check(set.ok(), name);
    if (n > 0) check(H5Dwrite(set, h5_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0, name);
  }
  template <class T>
  void scalar(const std::string& name, T value) {
    vector(name, std::vector<T>{value});
  }
  void text(const std::string& name, const std::string& s) {
    vector(name, std::vector<std::uint8_t>(s.begin(), s.end()));
  }

 private:
  static void check(bool ok, const std::string& name) {
    if (!ok) throw RuntimeError(fmt::format("checkpoint: cannot write dataset {}", name));
  }
  hid_t file_;
};

class Reader {
 public:
  Reader(hid_t file, std::string path) : file_(file), path_(std::move(path)) {}

  template <class T>
  std::vector<T> vector(const std::string& name) const {
    Handle set(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!set.ok()) fail(name, "missing");
    Handle space(H5Dget_space(set), H5Sclose);
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    if (n < 0) fail(name, "unreadable");
    std::vector<T> v(static_cast<std::size_t>(n));
    if (n > 0 && H5Dread(set, h5_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      fail(name, "checksum mismatch or unreadable data (the file is corrupted)");
    return v;
  }
  template <class T>
  T scalar(const std::string& name) const {
    const auto v = vector<T>(name);
    if (v.size() != 1) fail(name, "expected one value");
    return v[0];
  }
  std::string text(const std::string& name) const {
    const auto v = vector<std::uint8_t>(name);
    return {v.begin(), v.end()};
  }

 private:
  [[noreturn]] void fail(const std::string& name, const std::string& what) const {
    throw RuntimeError(fmt::format("checkpoint {}: dataset {}: {}", path_, name, what));
  }
  hid_t file_;
  std::string path_;
};

std::string join(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += n + "\n";
  return s;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t end; (end = s.find('\n', start)) != std::string::npos; start = end + 1)
    out.push_back(s.substr(start, end - start));
  return out;
}

}  // namespace

void write_checkpoint(const std::filesystem::path& path, const std::string& scenario_toml, const RunProgress& r,
                      const SystemState& s) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  // Written by HDF5 straight from the state's arrays into path.tmp (no copy of the state, no file image in memory).
  write_file_atomic_by(path, [&](const std::filesystem::path& tmp) {
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!file.ok()) throw RuntimeError(fmt::format("checkpoint: cannot create {}", tmp.string()));
    Writer w(file);
    w.scalar<std::int64_t>("format_version", kCheckpointFormat);
    w.text("scenario", scenario_toml);

    w.group("progress");
    w.vector<double>("progress/times", {r.next_series, r.next_track, r.next_snapshot, r.last_series_time,
                                        r.wall_seconds, r.output_seconds});
    w.vector<std::uint64_t>("progress/counts",
                            {static_cast<std::uint64_t>(r.snapshot_index), r.timeseries_bytes, r.tracks_bytes});
    w.vector<std::uint64_t>("progress/checksums", {r.timeseries_checksum, r.tracks_checksum});
    w.vector("progress/pvd_times", r.pvd_times);
    w.text("progress/pvd_files", join(r.pvd_files));

    w.group("system");
    Particles::for_each_field([&](const char* name, auto field, unsigned roles) {
      if (roles & Particles::kSaved) w.vector(std::string("system/") + name, s.particles.*field);
    });
    w.vector<double>("system/controller", {s.dt, s.time, s.step_vmax, s.step_amax, s.step_ratio_min});
    w.vector<std::int64_t>("system/counters", {s.steps, s.neighbor_builds});
    w.group("system/pairs");
    w.vector("system/pairs/offsets", s.pairs.offsets);
    w.vector("system/pairs/neighbors", s.pairs.neighbors);
    physics::ContactHistory::for_each_field(
        [&](const char* name, auto field, auto) { w.vector(std::string("system/pairs/") + name, s.history.*field); });
    w.group("system/walls");
    for (int k = 0; k < kWallCount; ++k) {
      const std::string g = fmt::format("system/walls/{}", k);
      w.group(g);
      physics::ContactHistory::for_each_field(
          [&](const char* name, auto field, auto) { w.vector(g + "/" + name, s.walls[k].*field); });
    }
    const walls::PistonState& ps = s.piston;
    w.vector<double>("system/piston", {ps.position, ps.velocity, ps.particle_force, ps.stiffness, ps.cake_height,
                                       ps.cake_porosity, ps.resistance});
    w.vector<std::int64_t>("system/piston_counters", {ps.contacts, ps.cake_step});
    if (H5Fclose(file.release()) < 0) throw RuntimeError(fmt::format("checkpoint: cannot write {}", tmp.string()));
  });
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!std::filesystem::exists(path)) throw RuntimeError(fmt::format("checkpoint {}: no such file", path.string()));
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok())
    throw RuntimeError(fmt::format("checkpoint {}: not a readable HDF5 file (corrupted or truncated)", path.string()));
  Reader r(file, path.string());
  const auto version = r.scalar<std::int64_t>("format_version");
  if (version != kCheckpointFormat && version != 2)
    throw RuntimeError(fmt::format("checkpoint {}: format version {}, this sedem reads versions 2 and {}",
                                   path.string(), version, kCheckpointFormat));
  Checkpoint c;
  c.scenario_toml = r.text("scenario");

  const auto times = r.vector<double>("progress/times");
  const auto counts = r.vector<std::uint64_t>("progress/counts");
  if (times.size() != 6 || counts.size() != 3)
    throw RuntimeError(fmt::format("checkpoint {}: progress datasets have the wrong size", path.string()));
  RunProgress& p = c.progress;
  p.next_series = times[0];
  p.next_track = times[1];
  p.next_snapshot = times[2];
  p.last_series_time = times[3];
  p.wall_seconds = times[4];
  p.output_seconds = times[5];
  p.snapshot_index = static_cast<std::int64_t>(counts[0]);
  p.timeseries_bytes = counts[1];
  p.tracks_bytes = counts[2];
  if (version >= 3) {
    const auto checksums = r.vector<std::uint64_t>("progress/checksums");
    if (checksums.size() != 2)
      throw RuntimeError(fmt::format("checkpoint {}: progress/checksums has the wrong size", path.string()));
    p.has_checksums = true;
    p.timeseries_checksum = checksums[0];
    p.tracks_checksum = checksums[1];
  }
  p.pvd_times = r.vector<double>("progress/pvd_times");
  p.pvd_files = split(r.text("progress/pvd_files"));

  SystemState& s = c.system;
  Particles::for_each_field([&](const char* name, auto field, unsigned roles) {
    using T = typename std::remove_reference_t<decltype(s.particles.*field)>::value_type;
    if (roles & Particles::kSaved) s.particles.*field = r.vector<T>(std::string("system/") + name);
  });
  const std::size_t n = s.particles.x.size();
  s.particles.mass.assign(n, 0.0);  // derived fields follow from the scenario
  s.particles.inv_mass.assign(n, 0.0);
  const auto controller = r.vector<double>("system/controller");
  const auto counters = r.vector<std::int64_t>("system/counters");
  if (controller.size() != 5 || counters.size() != 2)
    throw RuntimeError(fmt::format("checkpoint {}: system datasets have the wrong size", path.string()));
  s.dt = controller[0];
  s.time = controller[1];
  s.step_vmax = controller[2];
  s.step_amax = controller[3];
  s.step_ratio_min = controller[4];
  s.steps = counters[0];
  s.neighbor_builds = counters[1];
  s.pairs.offsets = r.vector<std::uint32_t>("system/pairs/offsets");
  s.pairs.neighbors = r.vector<std::uint32_t>("system/pairs/neighbors");
  physics::ContactHistory::for_each_field([&](const char* name, auto field, auto) {
    using T = typename std::remove_reference_t<decltype(s.history.*field)>::value_type;
    s.history.*field = r.vector<T>(std::string("system/pairs/") + name);
    for (int k = 0; k < kWallCount; ++k) s.walls[k].*field = r.vector<T>(fmt::format("system/walls/{}/{}", k, name));
  });
  const auto piston = r.vector<double>("system/piston");
  const auto piston_counters = r.vector<std::int64_t>("system/piston_counters");
  if (piston.size() != 7 || piston_counters.size() != 2)
    throw RuntimeError(fmt::format("checkpoint {}: system/piston datasets have the wrong size", path.string()));
  s.piston = {piston[0], piston[1], piston[2], piston[3],         piston_counters[0],
              piston[4], piston[5], piston[6], piston_counters[1]};
  Particles::for_each_field([&](const char* name, auto field, unsigned roles) {
    if ((roles & Particles::kSaved) && (s.particles.*field).size() != n)
      throw RuntimeError(fmt::format("checkpoint {}: system/{} has {} values for {} particles", path.string(), name,
                                     (s.particles.*field).size(), n));
  });
  return c;
}

}  // namespace sedem::io
