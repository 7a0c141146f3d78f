// HDF5 checkpoint writer and reader of format 6 (and 5, the history per list entry; 4, also without rotation). Layout
// (`h5dump checkpoint.h5` prints it; every dataset has a `unit` and a `description` attribute, "1" when dimensionless,
// "text" for strings): /format_version, /scenario (the resolved TOML, one string), /progress/<name>, /system/rotation,
// /system/<particle field>, /system/controller/<name>, /system/counters/<name>, /system/pairs/*, /system/walls/<wall
// name>/*, /system/piston/<name>. Every dataset is chunked with the Fletcher-32 filter, so HDF5 itself verifies each
// one on read. Formats 2 and 3 are read by checkpoint_legacy.cpp.
#include "io/checkpoint.hpp"

#include <type_traits>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/memory.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint_fields.hpp"
#include "io/checkpoint_legacy.hpp"
#include "io/hdf5_file.hpp"

namespace sedem::io {
namespace {

using hdf5::Meta;

// The rolling and twisting springs are written only by rotating runs (and read only from them).
void write_history(hdf5::Writer& w, const std::string& group, const physics::ContactHistory& h, bool rotation) {
  physics::ContactHistory::for_each_field([&](const char* name, auto field, auto) {
    if (rotation || !physics::ContactHistory::rotation_field(name))
      w.vector(group + "/" + name, h.*field, history_field_meta(name));
  });
}

void read_history(const hdf5::Reader& r, const std::string& group, physics::ContactHistory& h, bool rotation) {
  physics::ContactHistory::for_each_field([&](const char* name, auto field, auto) {
    using T = typename std::remove_reference_t<decltype(h.*field)>::value_type;
    if (rotation || !physics::ContactHistory::rotation_field(name)) h.*field = r.vector<T>(group + "/" + name);
  });
}

}  // namespace

void write_checkpoint(const std::filesystem::path& path, const std::string& scenario_toml, const RunProgress& r,
                      const SystemState& s) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  // Written by HDF5 straight from the state's arrays into path.tmp (no copy of the state, no file image in memory).
  write_file_atomic_by(path, [&](const std::filesystem::path& tmp) {
    // The HDF5 1.10 file format: its object headers hold the many small named datasets and their attributes at a
    // fraction of the cost of the 1.8 layout (readable by HDF5 >= 1.10, h5py, ParaView).
    hdf5::Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    if (!access.ok() || H5Pset_libver_bounds(access, H5F_LIBVER_V110, H5F_LIBVER_V110) < 0)
      throw RuntimeError("checkpoint: cannot set the HDF5 file format");
    hdf5::Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, access), H5Fclose);
    if (!file.ok()) throw RuntimeError(fmt::format("checkpoint: cannot create {}", tmp.string()));
    hdf5::Writer w(file);
    w.scalar<std::int64_t>("format_version", kCheckpointFormat, {"1", "sedem checkpoint layout version"});
    w.text("scenario", scenario_toml, {"text", "the resolved scenario (TOML) that this run follows"});

    w.group("progress", "where the run loop stands: output schedule, streamed files, snapshot series");
    w.scalar("progress/next_series", r.next_series, {"s", "time of the next timeseries.csv row"});
    w.scalar("progress/next_track", r.next_track, {"s", "time of the next tracks.csv rows"});
    w.scalar("progress/next_snapshot", r.next_snapshot, {"s", "time of the next snapshot"});
    w.scalar("progress/last_series_time", r.last_series_time, {"s", "time of the last timeseries.csv row (-1: none)"});
    w.scalar("progress/wall_seconds", r.wall_seconds, {"s", "wall time of the run so far, all sessions"});
    w.scalar("progress/output_seconds", r.output_seconds, {"s", "wall time spent writing outputs so far"});
    w.scalar("progress/snapshot_index", r.snapshot_index, {"1", "number of the next snapshot file"});
    w.scalar("progress/timeseries_bytes", r.timeseries_bytes, {"B", "length of timeseries.csv at this checkpoint"});
    w.scalar("progress/tracks_bytes", r.tracks_bytes, {"B", "length of tracks.csv at this checkpoint"});
    w.scalar("progress/timeseries_checksum", r.timeseries_checksum, {"1", "FNV-1a of those bytes of timeseries.csv"});
    w.scalar("progress/tracks_checksum", r.tracks_checksum, {"1", "FNV-1a of those bytes of tracks.csv"});
    w.scalar("progress/stage", r.stage, {"1", "the [[stage]] running (0: the base scenario)"});
    w.scalar("progress/stage_begun", r.stage_begun, {"s", "when the running stage began"});
    w.scalar<std::int64_t>("progress/stage_pending", r.stage_pending ? 1 : 0,
                           {"1", "1: the next stage's condition held at the last row (it begins after the next step)"});
    w.scalar<std::int64_t>("progress/stage_armed", r.stage_armed ? 1 : 0,
                           {"1", "1: the piston was faster than the next stage's piston_speed in this stage"});
    w.scalar("progress/stage_piston_start", r.stage_piston_start, {"m", "where the running piston started"});
    w.scalar("progress/stage_ramp_from", r.stage_ramp_from, {"Pa", "pressure the running stage's ramp starts from"});
    w.scalar("progress/feed_count", r.feed_count, {"1", "particles the feed added so far"});
    w.scalar("progress/feed_owed", r.feed_owed, {"m^3", "solids volume the feed owes (due, not yet placed)"});
    w.scalar("progress/feed_volume", r.feed_volume, {"m^3", "solids volume the feed added so far"});
    w.scalar("progress/settling_reference", r.settling_reference,
             {"m/s", "reference settling velocity v_t of the run's start (of the dead band v_h)"});
    w.vector("progress/pvd_times", r.pvd_times, {"s", "time of each snapshot written so far"});
    w.texts("progress/pvd_files", r.pvd_files, {"text", "file of each snapshot, relative to the run directory"});

    w.group("system", "the engine's evolving state: particles (by slot), controller, pair list, contact history");
    w.scalar<std::int64_t>("system/rotation", s.rotation ? 1 : 0,
                           {"1", "1: the spheres rotate (omega, torques, rolling and twisting springs saved)"});
    Particles::for_each_field([&](const char* name, auto field, unsigned roles) {
      if ((roles & Particles::kSaved) && Particles::present(roles, s.rotation))
        w.vector(std::string("system/") + name, s.particles.*field, particle_field_meta(name));
    });
    w.group("system/controller", "the time-step controller");
    w.scalar("system/controller/dt", s.dt, {"s", "time step of the next step"});
    w.scalar("system/controller/time", s.time, {"s", "simulated time"});
    w.scalar("system/controller/step_vmax", s.step_vmax, {"m/s", "largest |v - v_l| of the last step"});
    w.scalar("system/controller/step_amax", s.step_amax, {"m/s^2", "largest |a| of the last step"});
    w.scalar("system/controller/step_ratio_min", s.step_ratio_min,
             {"s^2", "smallest m / sum(k_n + k_t) of the last step (the stiffness criterion)"});
    w.group("system/counters", "step counters");
    w.scalar("system/counters/steps", s.steps, {"1", "steps taken"});
    w.scalar("system/counters/neighbor_builds", s.neighbor_builds, {"1", "pair-list builds so far"});
    w.group("system/pairs", "the Verlet list (CSR) and the history of each pair (its upper entries, in list order)");
    w.vector("system/pairs/offsets", s.pairs.offsets, {"1", "CSR row offsets, one per particle slot plus one"});
    w.vector("system/pairs/neighbors", s.pairs.neighbors, {"1", "CSR neighbor slots"});
    write_history(w, "system/pairs", s.history, s.rotation);
    w.group("system/walls", "the history of each particle with each plane, one group per plane");
    for (int k = 0; k < kWallCount; ++k) {
      const std::string g = std::string("system/walls/") + wall_name(k);
      w.group(g, "contact history per particle slot with this plane");
      const physics::PlaneHistory& plane = s.walls[k];
      physics::ContactHistory::for_each_field([&](const char* name, auto field, auto) {  // per particle, 0 if far
        using T = typename std::remove_reference_t<decltype(plane.history.*field)>::value_type;
        if (s.rotation || !physics::ContactHistory::rotation_field(name))
          w.pieces<T>(
              g + "/" + name, plane.has_field(field) ? s.particles.size() : 0,
              [&](std::size_t begin, std::size_t count, T* out) { plane.dense_piece(field, begin, count, out); },
              history_field_meta(name));
      });
    }
    const walls::PistonState& ps = s.piston;
    w.group("system/piston", "the piston (PHYSICS §8)");
    w.scalar("system/piston/position", ps.position, {"m", "piston height z_p"});
    w.scalar("system/piston/velocity", ps.velocity, {"m/s", "piston velocity v_p"});
    w.scalar("system/piston/particle_force", ps.particle_force, {"N", "force of the particles on the piston F_part"});
    w.scalar("system/piston/stiffness", ps.stiffness, {"N/m", "contact stiffness of the piston k_p"});
    w.scalar("system/piston/cake_height", ps.cake_height, {"m", "cake height h_L"});
    w.scalar("system/piston/cake_porosity", ps.cake_porosity, {"1", "cake porosity phi_L"});
    w.scalar("system/piston/resistance", ps.resistance, {"1/m", "total resistance R_tot"});
    w.scalar("system/piston/contacts", ps.contacts, {"1", "particles touching the piston"});
    w.scalar("system/piston/cake_step", ps.cake_step, {"1", "step of the last cake update"});
    if (s.fluid_column) {  // the column coupling's share of the piston's law (MODEL.md §17)
      w.scalar("system/piston/column_resistance", ps.column_resistance,
               {"1/m", "the fluid column's resistance R_col in R_tot = R_m + R_col"});
      w.scalar("system/piston/column_pressure", ps.column_pressure,
               {"Pa", "the fluid column's pressure difference at zero net flux, A"});
    }
    if (H5Fclose(file.release()) < 0) throw RuntimeError(fmt::format("checkpoint: cannot write {}", tmp.string()));
  });
  // HDF5 keeps freed blocks on free lists of its own; handing them back keeps a run's memory at its state's while it
  // steps (0.35 KB per particle of the settled bed otherwise).
  H5garbage_collect();
  release_free_memory();  // and those of the C library, where they came back to
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!std::filesystem::exists(path)) throw RuntimeError(fmt::format("checkpoint {}: no such file", path.string()));
  hdf5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok())
    throw RuntimeError(fmt::format("checkpoint {}: not a readable HDF5 file (corrupted or truncated)", path.string()));
  const hdf5::Reader r(file, path.string());
  const auto version = r.scalar<std::int64_t>("format_version");
  if (version == 2 || version == 3) return read_legacy_checkpoint(r, version);
  if (version < 4 || version > kCheckpointFormat)
    throw RuntimeError(fmt::format("checkpoint {}: format version {}, this sedem reads versions 2 to {}", path.string(),
                                   version, kCheckpointFormat));
  Checkpoint c;
  c.scenario_toml = r.text("scenario");
  RunProgress& p = c.progress;
  p.next_series = r.scalar<double>("progress/next_series");
  p.next_track = r.scalar<double>("progress/next_track");
  p.next_snapshot = r.scalar<double>("progress/next_snapshot");
  p.last_series_time = r.scalar<double>("progress/last_series_time");
  p.wall_seconds = r.scalar<double>("progress/wall_seconds");
  p.output_seconds = r.scalar<double>("progress/output_seconds");
  p.snapshot_index = r.scalar<std::int64_t>("progress/snapshot_index");
  p.timeseries_bytes = r.scalar<std::uint64_t>("progress/timeseries_bytes");
  p.tracks_bytes = r.scalar<std::uint64_t>("progress/tracks_bytes");
  p.has_checksums = true;
  p.timeseries_checksum = r.scalar<std::uint64_t>("progress/timeseries_checksum");
  p.tracks_checksum = r.scalar<std::uint64_t>("progress/tracks_checksum");
  if (r.exists("progress/stage")) {  // written since staged protocols
    p.stage = r.scalar<std::int64_t>("progress/stage");
    p.stage_begun = r.scalar<double>("progress/stage_begun");
    p.stage_pending = r.scalar<std::int64_t>("progress/stage_pending") != 0;
    p.stage_armed = r.scalar<std::int64_t>("progress/stage_armed") != 0;
    p.stage_piston_start = r.scalar<double>("progress/stage_piston_start");
    p.stage_ramp_from = r.scalar<double>("progress/stage_ramp_from");
  }
  if (r.exists("progress/feed_count")) {  // written since the feed
    p.feed_count = r.scalar<std::int64_t>("progress/feed_count");
    p.feed_owed = r.scalar<double>("progress/feed_owed");
    p.feed_volume = r.scalar<double>("progress/feed_volume");
    p.settling_reference = r.scalar<double>("progress/settling_reference");
  }
  p.pvd_times = r.vector<double>("progress/pvd_times");
  p.pvd_files = r.texts("progress/pvd_files");
  if (p.pvd_files.size() != p.pvd_times.size()) r.fail("progress/pvd_files", "not one file per progress/pvd_times");

  SystemState& s = c.system;
  s.rotation = version >= 5 && r.scalar<std::int64_t>("system/rotation") != 0;  // format 4: translation only
  Particles::for_each_field([&](const char* name, auto field, unsigned roles) {
    using T = typename std::remove_reference_t<decltype(s.particles.*field)>::value_type;
    if ((roles & Particles::kSaved) && Particles::present(roles, s.rotation))
      s.particles.*field = r.vector<T>(std::string("system/") + name);
  });
  s.dt = r.scalar<double>("system/controller/dt");
  s.time = r.scalar<double>("system/controller/time");
  s.step_vmax = r.scalar<double>("system/controller/step_vmax");
  s.step_amax = r.scalar<double>("system/controller/step_amax");
  s.step_ratio_min = r.scalar<double>("system/controller/step_ratio_min");
  s.steps = r.scalar<std::int64_t>("system/counters/steps");
  s.neighbor_builds = r.scalar<std::int64_t>("system/counters/neighbor_builds");
  s.pairs.offsets = r.vector<std::uint32_t>("system/pairs/offsets");
  s.pairs.neighbors = r.vector<std::uint32_t>("system/pairs/neighbors");
  read_history(r, "system/pairs", s.history, s.rotation);
  if (version < 6) history_by_pair(s, path.string());
  for (int k = 0; k < kWallCount; ++k) {
    physics::ContactHistory per_particle;
    read_history(r, std::string("system/walls/") + wall_name(k), per_particle, s.rotation);
    s.walls[k] = physics::PlaneHistory::from_dense(per_particle, s.rotation);
  }
  walls::PistonState& ps = s.piston;
  ps.position = r.scalar<double>("system/piston/position");
  ps.velocity = r.scalar<double>("system/piston/velocity");
  ps.particle_force = r.scalar<double>("system/piston/particle_force");
  ps.stiffness = r.scalar<double>("system/piston/stiffness");
  ps.cake_height = r.scalar<double>("system/piston/cake_height");
  ps.cake_porosity = r.scalar<double>("system/piston/cake_porosity");
  ps.resistance = r.scalar<double>("system/piston/resistance");
  ps.contacts = r.scalar<std::int64_t>("system/piston/contacts");
  ps.cake_step = r.scalar<std::int64_t>("system/piston/cake_step");
  s.fluid_column = r.exists("system/piston/column_resistance");  // written by column-coupled runs only
  if (s.fluid_column) {
    ps.column_resistance = r.scalar<double>("system/piston/column_resistance");
    ps.column_pressure = r.scalar<double>("system/piston/column_pressure");
  }
  finish_particles(c, path.string());
  return c;
}

}  // namespace sedem::io
