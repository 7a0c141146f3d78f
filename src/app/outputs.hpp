// The files a run writes: the time-series table (timeseries.csv and summary.json's
// final values), profiles, tracks, VTP snapshots, particles_final.csv and summary.json.
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/diagnostics.hpp"
#include "core/particles.hpp"
#include "integrate/system.hpp"
#include "io/hdf5_file.hpp"
#include "io/vtk.hpp"
#include "scenario/scenario.hpp"

namespace sedem::app {

// Slots of the particles named by [output] track; InputError if an id does not exist.
std::vector<std::size_t> tracked_slots(const Scenario& s, const Particles& p);

// Human-readable duration: "42 s", "3.5 min", "2.1 h", "4.0 days"; "unknown" when not finite.
std::string format_duration(double seconds);

// What the value of a time-series column is computed from: one state of the run.
struct SeriesSample {
  const Scenario& scenario;
  const System& system;
  const ContactSummary& contacts;
  const analysis::Diagnostics& diagnostics;  // of system and contacts (§10)
  double t0;                                 // the reference time t0 [s]; NaN without settling
  std::int64_t stage;                        // the [[stage]] running (0: the base scenario)
  double fed_volume;                         // solids volume a feed added so far [m^3]
};

// One column of timeseries.csv: its name (the header), its unit, and its value at a sample.
struct SeriesColumn {
  const char* name;
  const char* unit;
  enum When { kAlways, kPiston, kStaged, kFed, kColumn };
  // in every run, in runs with a piston (in some stage), in staged runs, in runs with a feed, in runs with the column
  // coupling (fluid.coupling = "column")
  When when;
  double (*value)(const SeriesSample&);
};

// Every column, in file order.
const std::vector<SeriesColumn>& series_table();

// The columns of one scenario's timeseries.csv, and its header and rows.
class TimeSeriesColumns {
 public:
  // t0 from the largest particle of `p` (§10).
  TimeSeriesColumns(const Scenario& s, const Particles& p);
  const std::vector<const SeriesColumn*>& columns() const { return columns_; }
  std::string header() const;
  // s: the scenario of the running stage (the base scenario without stages).
  std::vector<double> values(const Scenario& s, const System& sys, const ContactSummary& c, std::int64_t stage = 0,
                             double fed_volume = 0) const;

 private:
  std::vector<const SeriesColumn*> columns_;
  double t0_;
};

// profiles/profile_<t>.csv: per slab of the packing's height, the concentration (all and per species), the paper's
// layer pressure averaged over the particles with centres in the slab, and the slab stress sigma_zz (§10); with the
// column coupling also the fluid's superficial velocity j_f and its excess pressure p' at the slab's centre.
void write_profile(const std::filesystem::path& dir, const Scenario& s, const System& sys, const ContactSummary& c);

// tracks.csv: its header, and the row of the particle in `slot` at time t.
std::string tracks_header();
std::string track_row(double t, const Particles& p, std::size_t slot);

// particles_final.csv: id, species, radius, position, velocity, contacts and the paper's pressure p_i.
void write_particles_csv(const std::filesystem::path& path, const System& sys, const ContactSummary& c);

// The name of each species index ("species0" for a scenario without [[species]]).
std::vector<std::string> species_names(const Scenario& s);

// What a snapshot holds besides the particle arrays that write_vtp takes from Particles (radius, species, id,
// velocity): contacts, pressure p_i, force, angular_velocity (rotating runs) and, when `stress` is not empty, the
// Love-Weber stress tensor of each particle (9 per particle, Pa); the time and the species names as field data.
struct SnapshotData {
  std::vector<io::PointArray> arrays;
  io::FieldData field;
};
SnapshotData snapshot_data(const Scenario& s, const System& sys, const ContactSummary& c, std::vector<double> stress);

// The unit and meaning of each array of snapshot_data (the attributes of its H5Part datasets).
io::hdf5::Meta snapshot_array_meta(const std::string& name);

// A VTP snapshot of snapshot_data.
void write_snapshot(const std::filesystem::path& path, const Scenario& s, const System& sys, const ContactSummary& c,
                    std::vector<double> stress);

// The same snapshot as H5Part step `step` in its own file (io::write_h5part_step).
void write_h5part_snapshot(const std::filesystem::path& path, std::int64_t step, const System& sys,
                           const SnapshotData& data);

// What summary.json reports of the run besides the system's state.
struct RunTimes {
  double wall = 0;                       // of the whole run, resumed sessions included [s]
  std::int64_t session_steps = 0;        // steps of this session
  double session_wall = 0;               // wall time of this session [s]
  double output_seconds = 0;             // spent writing outputs, all sessions [s]
  std::map<int, double> thread_seconds;  // this session's wall time at each team size (empty: --fixed-threads) [s]
};

// summary.json: build, sizes, steps, times and throughput (that of this session), phase times, the final values
// of the time-series columns, C and mu. `ranks`: the block of a run over ranks, summary.json's "decomposition"
// (null: none). Returns the throughput in particle-steps/s.
double write_summary(const std::filesystem::path& dir, const Scenario& s, const System& sys, const PhaseTimes& phases,
                     const RunTimes& times, const TimeSeriesColumns& series, const std::vector<double>& final_values,
                     const nlohmann::ordered_json& ranks);

}  // namespace sedem::app
