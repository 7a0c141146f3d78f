// Writes a checkpoint in the layout of formats 2 and 3 (what sedem wrote before format 4: the scenario as uint8
// bytes, unnamed vectors, walls as groups 0-5, no attributes), or of format 4 or 5 (format 6 with the pair history
// per list entry; format 4 also without /system/rotation), so that the tests can resume such a file.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "io/checkpoint.hpp"
#include "io/hdf5_file.hpp"
#include "neighbor/pair_list.hpp"

namespace sedem::test {

// The pair history of `s` per list entry, as formats 2 to 5 kept it: each pair in both of its rows, mirrored (odd
// fields negated) in the row of its higher-id particle.
inline physics::ContactHistory history_by_entry(const SystemState& s) {
  neighbor::PairList list = s.pairs;
  neighbor::link_pairs(list);  // a checkpoint is in id order: slot = id
  physics::ContactHistory h;
  h.assign_like(s.history, list.entries());
  for (std::size_t i = 0; i + 1 < list.offsets.size(); ++i)
    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k)
      h.copy_entry(k, s.history, list.slot[k], list.lower(i, k));
  return h;
}

// The checkpoint `c` rewritten at `path` in format 5 (what format 6 writes, with the pair history per list entry),
// or in format 4 (format 5 of a run without rotation, less /system/rotation).
inline void write_format45_checkpoint(const std::filesystem::path& path, const io::Checkpoint& c, int version) {
  namespace h = io::hdf5;
  if (version == 4 && c.system.rotation) throw std::runtime_error("format 4 has no rotation");
  std::filesystem::remove(path);
  io::write_checkpoint(path, c);
  h::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  if (!file.ok() || (version == 4 && H5Ldelete(file, "system/rotation", H5P_DEFAULT) < 0))
    throw std::runtime_error("cannot rewrite " + path.string());
  const physics::ContactHistory entries = history_by_entry(c.system);
  h::Writer w(file);
  physics::ContactHistory::for_each_field([&](const char* name, auto field, auto) {
    const auto& v = entries.*field;
    const std::string dataset = std::string("system/pairs/") + name;
    if (H5Lexists(file, dataset.c_str(), H5P_DEFAULT) <= 0) return;
    if (H5Ldelete(file, dataset.c_str(), H5P_DEFAULT) < 0) throw std::runtime_error("cannot rewrite " + path.string());
    using T = typename std::decay_t<decltype(v)>::value_type;
    w.bare(dataset, h::native_type<T>(), v.size(), v.data());
  });
  h::Handle format(H5Dopen2(file, "format_version", H5P_DEFAULT), H5Dclose);
  const std::int64_t old = version;
  if (!format.ok() || H5Dwrite(format, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &old) < 0)
    throw std::runtime_error("cannot rewrite " + path.string());
}

// The checkpoint `c` rewritten at `path` in format 3, or in format 2 (no /progress/checksums); formats 4 and 5 as
// above.
inline void write_legacy_checkpoint(const std::filesystem::path& path, const io::Checkpoint& c, int version) {
  namespace h = io::hdf5;
  if (version == 4 || version == 5) return write_format45_checkpoint(path, c, version);
  std::filesystem::remove(path);
  h::Handle file(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw std::runtime_error("cannot create " + path.string());
  h::Writer w(file);
  auto put = [&](const std::string& name, const auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    w.bare(name, h::native_type<T>(), v.size(), v.data());
  };
  auto text = [&](const std::string& name, const std::string& s) {
    put(name, std::vector<std::uint8_t>(s.begin(), s.end()));
  };
  const io::RunProgress& r = c.progress;
  const SystemState& s = c.system;
  put("format_version", std::vector<std::int64_t>{version});
  text("scenario", c.scenario_toml);
  w.group("progress", nullptr);
  put("progress/times", std::vector<double>{r.next_series, r.next_track, r.next_snapshot, r.last_series_time,
                                            r.wall_seconds, r.output_seconds});
  put("progress/counts",
      std::vector<std::uint64_t>{static_cast<std::uint64_t>(r.snapshot_index), r.timeseries_bytes, r.tracks_bytes});
  if (version >= 3) put("progress/checksums", std::vector<std::uint64_t>{r.timeseries_checksum, r.tracks_checksum});
  put("progress/pvd_times", r.pvd_times);
  std::string files;
  for (const auto& f : r.pvd_files) files += f + "\n";
  text("progress/pvd_files", files);
  w.group("system", nullptr);
  Particles::for_each_field([&](const char* name, auto field, unsigned roles) {
    if (roles & Particles::kSaved) put(std::string("system/") + name, s.particles.*field);
  });
  put("system/controller", std::vector<double>{s.dt, s.time, s.step_vmax, s.step_amax, s.step_ratio_min});
  put("system/counters", std::vector<std::int64_t>{s.steps, s.neighbor_builds});
  w.group("system/pairs", nullptr);
  put("system/pairs/offsets", s.pairs.offsets);
  put("system/pairs/neighbors", s.pairs.neighbors);
  const physics::ContactHistory entries = history_by_entry(s);
  physics::ContactHistory::for_each_field(
      [&](const char* name, auto field, auto) { put(std::string("system/pairs/") + name, entries.*field); });
  w.group("system/walls", nullptr);
  for (int k = 0; k < kWallCount; ++k) {
    const std::string g = fmt::format("system/walls/{}", k);
    w.group(g, nullptr);
    physics::ContactHistory::for_each_field(
        [&](const char* name, auto field, auto) { put(g + "/" + name, s.walls[k].dense(field, s.particles.size())); });
  }
  const walls::PistonState& ps = s.piston;
  put("system/piston", std::vector<double>{ps.position, ps.velocity, ps.particle_force, ps.stiffness, ps.cake_height,
                                           ps.cake_porosity, ps.resistance});
  put("system/piston_counters", std::vector<std::int64_t>{ps.contacts, ps.cake_step});
}

}  // namespace sedem::test
