// Checkpoint formats 2 and 3: /scenario as uint8, /progress/times[6], /progress/counts[3], /progress/checksums[2]
// (format 3), /system/controller[5], /system/counters[2], /system/walls/<0..5>/*, /system/piston[7],
// /system/piston_counters[2]. Read only: sedem writes format 6 (io/checkpoint.cpp). And the per-entry pair history of
// formats 2 to 5, taken per pair.
#include "io/checkpoint_legacy.hpp"

#include <array>
#include <type_traits>

#include <fmt/format.h>

#include "core/error.hpp"

namespace sedem::io {

void finish_particles(Checkpoint& c, const std::string& path) {
  Particles& p = c.system.particles;
  const std::size_t n = p.x.size();
  p.mass.assign(n, 0.0);  // derived fields follow from the scenario
  p.inv_mass.assign(n, 0.0);
  Particles::for_each_field([&](const char* name, auto field, unsigned roles) {
    if ((roles & Particles::kSaved) && Particles::present(roles, c.system.rotation) && (p.*field).size() != n)
      throw RuntimeError(
          fmt::format("checkpoint {}: system/{} has {} values for {} particles", path, name, (p.*field).size(), n));
  });
}

void history_by_pair(SystemState& s, const std::string& path) {
  const std::vector<std::uint32_t>& offsets = s.pairs.offsets;
  const std::vector<std::uint32_t>& neighbors = s.pairs.neighbors;
  const std::size_t entries = neighbors.size();
  std::vector<std::uint32_t> upper_entries;  // each pair's entry in its lower-id particle's row, in list order
  upper_entries.reserve(entries / 2);
  for (std::size_t i = 0; i + 1 < offsets.size(); ++i) {
    if (offsets[i] > offsets[i + 1] || offsets[i + 1] > entries)
      throw RuntimeError(
          fmt::format("checkpoint {}: system/pairs/offsets is not a CSR index of {} entries", path, entries));
    for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k)
      if (neighbors[k] > i) upper_entries.push_back(k);
  }
  physics::ContactHistory::for_each_field([&](const char* name, auto field, auto) {
    auto& v = s.history.*field;
    if (v.empty()) return;
    if (v.size() != entries)
      throw RuntimeError(fmt::format("checkpoint {}: system/pairs/{} has {} values for {} list entries", path, name,
                                     v.size(), entries));
    std::remove_reference_t<decltype(v)> by_pair(upper_entries.size());
    for (std::size_t q = 0; q < upper_entries.size(); ++q) by_pair[q] = v[upper_entries[q]];
    v = std::move(by_pair);
  });
}

Checkpoint read_legacy_checkpoint(const hdf5::Reader& r, std::int64_t version) {
  const std::string& path = r.path();
  Checkpoint c;
  c.scenario_toml = r.bytes_as_text("scenario");

  const auto times = r.vector<double>("progress/times");
  const auto counts = r.vector<std::uint64_t>("progress/counts");
  if (times.size() != 6 || counts.size() != 3)
    throw RuntimeError(fmt::format("checkpoint {}: progress datasets have the wrong size", path));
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
      throw RuntimeError(fmt::format("checkpoint {}: progress/checksums has the wrong size", path));
    p.has_checksums = true;
    p.timeseries_checksum = checksums[0];
    p.tracks_checksum = checksums[1];
  }
  p.pvd_times = r.vector<double>("progress/pvd_times");
  const std::string files = r.bytes_as_text("progress/pvd_files");  // one name per line
  std::size_t start = 0;
  for (std::size_t end; (end = files.find('\n', start)) != std::string::npos; start = end + 1)
    p.pvd_files.push_back(files.substr(start, end - start));

  SystemState& s = c.system;
  Particles::for_each_field([&](const char* name, auto field, unsigned roles) {
    using T = typename std::remove_reference_t<decltype(s.particles.*field)>::value_type;
    if ((roles & Particles::kSaved) && Particles::present(roles, false))  // translation only
      s.particles.*field = r.vector<T>(std::string("system/") + name);
  });
  const auto controller = r.vector<double>("system/controller");
  const auto counters = r.vector<std::int64_t>("system/counters");
  if (controller.size() != 5 || counters.size() != 2)
    throw RuntimeError(fmt::format("checkpoint {}: system datasets have the wrong size", path));
  s.dt = controller[0];
  s.time = controller[1];
  s.step_vmax = controller[2];
  s.step_amax = controller[3];
  s.step_ratio_min = controller[4];
  s.steps = counters[0];
  s.neighbor_builds = counters[1];
  s.pairs.offsets = r.vector<std::uint32_t>("system/pairs/offsets");
  s.pairs.neighbors = r.vector<std::uint32_t>("system/pairs/neighbors");
  std::array<physics::ContactHistory, kWallCount> walls;  // per particle
  physics::ContactHistory::for_each_field([&](const char* name, auto field, auto) {
    using T = typename std::remove_reference_t<decltype(s.history.*field)>::value_type;
    if (physics::ContactHistory::rotation_field(name)) return;
    s.history.*field = r.vector<T>(std::string("system/pairs/") + name);
    for (int k = 0; k < kWallCount; ++k) walls[k].*field = r.vector<T>(fmt::format("system/walls/{}/{}", k, name));
  });
  for (int k = 0; k < kWallCount; ++k) s.walls[k] = physics::PlaneHistory::from_dense(walls[k], false);
  const auto piston = r.vector<double>("system/piston");
  const auto piston_counters = r.vector<std::int64_t>("system/piston_counters");
  if (piston.size() != 7 || piston_counters.size() != 2)
    throw RuntimeError(fmt::format("checkpoint {}: system/piston datasets have the wrong size", path));
  s.piston = {piston[0], piston[1], piston[2], piston[3],         piston_counters[0],
              piston[4], piston[5], piston[6], piston_counters[1]};
  history_by_pair(s, path);
  finish_particles(c, path);
  return c;
}

}  // namespace sedem::io
