// The files a run writes: the output-directory policy, timeseries.csv (its rows also give summary.json's final
// values), profiles, tracks, VTP snapshots, particles_final.csv and summary.json.
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/particles.hpp"
#include "integrate/system.hpp"
#include "scenario/scenario.hpp"

namespace sedem::app {

// Refuses a directory that holds something other than a sedem run, or a run unless --force. Returns whether an
// old run must be removed (done only once the new input has been fully validated).
bool check_output(const std::filesystem::path& dir, bool force);

// Slots of the particles named by [output] track; InputError if an id does not exist.
std::vector<std::size_t> tracked_slots(const Scenario& s, const Particles& p);

// Human-readable duration: "42 s", "3.5 min", "2.1 h", "4.0 days"; "unknown" when not finite.
std::string format_duration(double seconds);

// The columns of timeseries.csv for the scenario (the piston's only with a piston).
std::vector<std::string> timeseries_columns(const Scenario& s);

// t0 = 9 mu0 L0 / (2 r_ref^2 drho g), r_ref the largest radius (§10); NaN without settling.
double reference_time(const Scenario& s, const Particles& p);

// One row of timeseries.csv, in the order of timeseries_columns.
std::vector<double> timeseries_row(const Scenario& s, double t0, const System& sys, const ContactSummary& c);

// profiles/profile_<t>.csv: per slab of the packing's height, the concentration (all and per species), the paper's
// layer pressure averaged over the particles with centres in the slab, and the slab stress sigma_zz (§10).
void write_profile(const std::filesystem::path& dir, const Scenario& s, const System& sys, const ContactSummary& c);

// tracks.csv: its header, and the row of the particle in `slot` at time t.
std::string tracks_header();
std::string track_row(double t, const Particles& p, std::size_t slot);

// particles_final.csv: id, species, radius, position, velocity, contacts and the paper's pressure p_i.
void write_particles_csv(const std::filesystem::path& path, const System& sys, const ContactSummary& c);

// A VTP snapshot of the particles with their contacts and pressure p_i.
void write_snapshot(const std::filesystem::path& path, const System& sys, const ContactSummary& c);

// What summary.json reports of the run besides the system's state.
struct RunTimes {
  double wall = 0;                 // of the whole run, resumed sessions included [s]
  std::int64_t session_steps = 0;  // steps of this session
  double session_wall = 0;         // wall time of this session [s]
  double output_seconds = 0;       // spent writing outputs, all sessions [s]
};

// summary.json: build, sizes, steps, times and throughput (that of this session), phase times, the final values
// of the time-series columns, C and mu. `mpi`: the block of a distributed run (null: none). Returns the throughput
// in particle-steps/s.
double write_summary(const std::filesystem::path& dir, const Scenario& s, const System& sys, const PhaseTimes& phases,
                     const RunTimes& times, const std::vector<std::string>& columns, const std::vector<double>& final_values,
                     const nlohmann::ordered_json& mpi);

}  // namespace sedem::app
