// The writers of a run's files (timeseries.csv rows from one column table, profiles, tracks, snapshots,
// particles_final.csv, summary.json).
#include "app/outputs.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iterator>
#include <limits>
#include <string_view>

#include <fmt/format.h>

#include <sedem_commit.hpp>  // SEDEM_COMMIT, generated at build time (cmake/commit_stamp.cmake)
#include "analysis/stress.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/csv.hpp"
#include "io/h5part.hpp"
#include "io/vtk.hpp"
#include "parallel/team.hpp"
#include "physics/body/drag.hpp"

namespace sedem::app {
namespace fs = std::filesystem;
namespace {

// t0 = 9 mu0 L0 / (2 r_ref^2 drho g), r_ref the largest radius (§10); NaN without settling.
double reference_time(const Scenario& s, const Particles& p) {
  double r_ref = 0, density = s.material.density;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.radius[i] > r_ref) {
      r_ref = p.radius[i];
      if (!s.species.empty()) density = s.species[static_cast<std::size_t>(p.species[i])].material.density;
    }
  const double drho = s.buoyancy ? density - s.fluid_density : density;
  const double t0 = physics::settling_time_scale(s.viscosity, s.height, r_ref, drho, s.g);
  return std::isfinite(t0) && t0 > 0 ? t0 : std::numeric_limits<double>::quiet_NaN();
}

double top_of_particles(const Particles& p) {
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.z[i] + p.radius[i]);
  return top;
}

double largest_radius(const Particles& p) {
  double r = 0;
  for (double x : p.radius) r = std::max(r, x);
  return r;
}

analysis::Diagnostics diagnostics(const System& sys, const ContactSummary& c) {
  const Particles& p = sys.particles();
  const analysis::DiagnosticSettings settings{
      .width = sys.box().width,
      .periodic = sys.box().periodic,
      .diameter = 2 * largest_radius(p),
      .c_star = 0.3,
      .z_max = top_of_particles(p) + 2 * largest_radius(p)};  // a slab above the top
  return analysis::compute_diagnostics(p, c.contacts, c.pairs, settings);
}

// The cake's specific resistance alpha = (R_tot - R_m) / (rho_s (1 - phi_L) h_L) [m/kg]; NaN without a cake.
double specific_cake_resistance(const System& sys) {
  if (!sys.has_piston()) return std::nan("");
  const walls::PistonState& ps = sys.piston();
  const double cake = ps.resistance - sys.model().piston.filter_resistance();
  const Particles& p = sys.particles();
  double mass = 0;
  for (std::size_t i = 0; i < p.size(); ++i) mass += p.mass[i];
  const double rho_s = mass / sys.model().fluid.solid_volume();
  const double solids = rho_s * (1 - ps.cake_porosity) * ps.cake_height;  // [kg/m^2]
  return cake > 0 && solids > 0 ? cake / solids : std::nan("");
}

// The column coupling's excess pressure p' at the floor (MODEL.md §17) [Pa]: below a piston the outlet's P0 plus the
// filter's mu0 R_m q (q = -J the filtrate flux); without one the open top's p' = 0 minus the column's difference.
double column_floor_pressure(const Scenario& s, const System& sys) {
  const FluidColumn& c = *sys.fluid_column();
  if (sys.has_piston()) return s.outlet_pressure - s.viscosity * sys.model().piston.filter_resistance() * c.net_flux();
  return -c.pressure_difference();
}

// The column coupling's p'(h_c) - p'(0) across the cake [Pa]: h_c the piston's cake height, or H_sed without a piston.
double cake_pressure_drop(const SeriesSample& x) {
  const double h = x.system.has_piston() ? x.system.piston().cake_height : x.diagnostics.sediment_height;
  return x.system.fluid_column()->pressure_at(h);
}

// The piston's particle pressure P_part = F_part / S [Pa].
double particle_pressure_on_piston(const System& sys) { return sys.piston().particle_force / sys.piston_area(); }

}  // namespace

std::vector<std::size_t> tracked_slots(const Scenario& s, const Particles& p) {
  std::vector<std::size_t> slots;
  for (std::int64_t id : s.track) {
    const auto it = std::find(p.id.begin(), p.id.end(), id);
    if (it == p.id.end())
      throw InputError(fmt::format("{}: [output] track = {}: no particle has this id (ids are 0..{})", s.source_file,
                                   id, p.id.empty() ? 0 : p.id.size() - 1));
    slots.push_back(static_cast<std::size_t>(it - p.id.begin()));
  }
  return slots;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds)) return "unknown";
  if (seconds < 120) return fmt::format("{:.0f} s", seconds);
  if (seconds < 7200) return fmt::format("{:.1f} min", seconds / 60);
  if (seconds < 172800) return fmt::format("{:.1f} h", seconds / 3600);
  return fmt::format("{:.1f} days", seconds / 86400);
}

const std::vector<SeriesColumn>& series_table() {
  using X = const SeriesSample&;
  constexpr auto kA = SeriesColumn::kAlways, kP = SeriesColumn::kPiston, kS = SeriesColumn::kStaged,
                 kF = SeriesColumn::kFed, kC = SeriesColumn::kColumn;
  static const std::vector<SeriesColumn> table = {
      {"time", "s", kA, [](X x) { return x.system.time(); }},
      {"dt", "s", kA, [](X x) { return x.system.dt(); }},
      {"steps", "1", kA, [](X x) { return static_cast<double>(x.system.steps()); }},
      {"kinetic_energy", "J", kA, [](X x) { return x.system.kinetic_energy(); }},
      {"max_speed", "m/s", kA, [](X x) { return x.system.max_speed(); }},
      {"contacts", "1", kA, [](X x) { return static_cast<double>(x.contacts.pair_contacts); }},
      {"wall_contacts", "1", kA, [](X x) { return static_cast<double>(x.contacts.wall_contacts); }},
      {"mean_coordination", "1", kA,
       [](X x) {
         const double n = static_cast<double>(std::max<std::size_t>(1, x.system.particles().size()));
         return (2.0 * static_cast<double>(x.contacts.pair_contacts) + static_cast<double>(x.contacts.wall_contacts)) /
                n;
       }},
      {"floor_force", "N", kA, [](X x) { return x.contacts.floor_force; }},
      {"max_overlap_ratio", "1", kA, [](X x) { return x.contacts.max_overlap_ratio; }},
      {"neighbor_builds", "1", kA, [](X x) { return static_cast<double>(x.system.neighbor_builds()); }},
      // §10 diagnostics
      {"sediment_height", "m", kA, [](X x) { return x.diagnostics.sediment_height; }},
      {"paper_layer_height", "m", kA, [](X x) { return x.diagnostics.paper_layer_height; }},
      {"suspension_interface", "m", kA, [](X x) { return x.diagnostics.suspension_interface; }},
      {"porosity_bulk", "1", kA, [](X x) { return x.diagnostics.porosity_bulk; }},
      {"porosity_full", "1", kA, [](X x) { return x.diagnostics.porosity_full; }},
      {"clusters", "1", kA, [](X x) { return static_cast<double>(x.diagnostics.clusters.count); }},
      {"mean_cluster_size", "1", kA, [](X x) { return x.diagnostics.clusters.mean_size; }},
      {"largest_cluster", "1", kA, [](X x) { return static_cast<double>(x.diagnostics.clusters.largest); }},
      {"segregation_index", "1", kA, [](X x) { return x.diagnostics.segregation_index; }},
      {"time_over_t0", "1", kA, [](X x) { return x.system.time() / x.t0; }},
      {"height_over_L0", "1", kA, [](X x) { return x.diagnostics.sediment_height / x.scenario.height; }},
      // the piston (§8); NaN in a stage without one
      {"piston_position", "m", kP, [](X x) { return x.system.piston().position; }},
      {"piston_velocity", "m/s", kP, [](X x) { return x.system.piston().velocity; }},
      {"piston_contacts", "1", kP, [](X x) { return static_cast<double>(x.system.piston().contacts); }},
      {"piston_particle_pressure", "Pa", kP, [](X x) { return particle_pressure_on_piston(x.system); }},
      {"pressure_drop", "Pa", kP,
       [](X x) {
         return x.system.piston_pressure() - x.scenario.outlet_pressure - particle_pressure_on_piston(x.system);
       }},
      {"cake_height", "m", kP, [](X x) { return x.system.piston().cake_height; }},
      {"cake_porosity", "1", kP, [](X x) { return x.system.piston().cake_porosity; }},
      {"filtrate_volume", "m^3/m^2", kP, [](X x) { return x.system.piston_start() - x.system.piston().position; }},
      // a staged protocol ([[stage]])
      {"stage", "1", kS, [](X x) { return static_cast<double>(x.stage); }},
      {"piston_pressure", "Pa", kS, [](X x) { return x.system.piston_pressure(); }},
      {"total_resistance", "1/m", kS,
       [](X x) { return x.system.has_piston() ? x.system.piston().resistance : std::nan(""); }},
      // alpha = (R_tot - R_m) / w, w = rho_s (1 - phi_L) h_L the cake's solids per filter area (Kozeny–Carman)
      {"specific_cake_resistance", "m/kg", kS, [](X x) { return specific_cake_resistance(x.system); }},
      // a feed ([feed])
      {"particles", "1", kF, [](X x) { return static_cast<double>(x.system.particles().size()); }},
      {"fed_volume", "m^3", kF, [](X x) { return x.fed_volume; }},
      // the column coupling (MODEL.md §17): p' the fluid's pressure in excess of the hydrostatic one
      {"column_pressure_drop", "Pa", kC, [](X x) { return x.system.fluid_column()->pressure_difference(); }},
      {"cake_pressure_drop", "Pa", kC, [](X x) { return cake_pressure_drop(x); }},
      {"filter_pressure_drop", "Pa", kC,
       [](X x) {
         return x.system.has_piston() ? column_floor_pressure(x.scenario, x.system) - x.scenario.outlet_pressure
                                      : std::nan("");
       }},
      {"fluid_force_z", "N", kC, [](X x) { return x.system.fluid_column()->total_force_z(); }},
  };
  return table;
}

TimeSeriesColumns::TimeSeriesColumns(const Scenario& s, const Particles& p) : t0_(reference_time(s, p)) {
  bool piston = s.piston_mode != "none";
  for (const Stage& stage : s.stages) piston = piston || stage.scenario->piston_mode != "none";
  for (const SeriesColumn& column : series_table())
    if (column.when == SeriesColumn::kAlways || (column.when == SeriesColumn::kPiston && piston) ||
        (column.when == SeriesColumn::kStaged && !s.stages.empty()) ||
        (column.when == SeriesColumn::kFed && (s.feed_rate > 0 || s.feed_filtration)) ||
        (column.when == SeriesColumn::kColumn && s.fluid_coupling == "column"))
      columns_.push_back(&column);
}

std::string TimeSeriesColumns::header() const {
  std::vector<std::string> names;
  for (const SeriesColumn* column : columns_) names.push_back(io::csv_column(column->name, column->unit));
  return io::csv_header(names);
}

std::vector<double> TimeSeriesColumns::values(const Scenario& s, const System& sys, const ContactSummary& c,
                                              std::int64_t stage, double fed_volume) const {
  const analysis::Diagnostics d = diagnostics(sys, c);
  const SeriesSample sample{s, sys, c, d, t0_, stage, fed_volume};
  std::vector<double> row;
  row.reserve(columns_.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const SeriesColumn* column : columns_)
    row.push_back(column->when == SeriesColumn::kPiston && !sys.has_piston() ? nan : column->value(sample));
  return row;
}

void write_profile(const fs::path& dir, const Scenario& s, const System& sys, const ContactSummary& c) {
  const Particles& p = sys.particles();
  const double top = sys.has_piston() ? std::min(sys.piston().position, top_of_particles(p)) : top_of_particles(p);
  const auto bins = static_cast<std::size_t>(s.profile_bins);
  const double bin = top > 0 ? top / static_cast<double>(bins) : 1.0;
  const int ns = static_cast<int>(std::max<std::size_t>(1, s.species.size()));
  const analysis::Profile profile = analysis::concentration_profile(p, sys.box().width, bin, bins, ns);
  const std::vector<double> pressure = analysis::particle_pressure(p, c.elastic_sum);
  std::vector<double> pressure_sum(bins, 0.0), members(bins, 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.z[i] < 0 || p.z[i] >= top) continue;
    const auto k = std::min(bins - 1, static_cast<std::size_t>(p.z[i] / bin));
    pressure_sum[k] += pressure[i];
    members[k] += 1;
  }
  analysis::SlabStressZz slab_stress(sys.particles(), sys.box().width, bin, top);
  sys.for_each_contact([&](const ContactRecord& contact) { slab_stress.add(contact); });
  const std::vector<double> sigma = slab_stress.result();
  std::vector<std::string> header = {io::csv_column("z", "m"), io::csv_column("concentration", "1")};
  for (int k = 0; k < ns; ++k)
    header.push_back(
        io::csv_column("concentration_" + (s.species.empty() ? std::string("species0") : s.species[k].name), "1"));
  header.insert(header.end(), {io::csv_column("pressure", "Pa"), io::csv_column("sigma_zz", "Pa")});
  const FluidColumn* column = sys.fluid_column();
  if (column)
    header.insert(header.end(), {io::csv_column("fluid_flux", "m/s"), io::csv_column("fluid_pressure", "Pa")});
  const double floor_pressure = column ? column_floor_pressure(s, sys) : 0.0;
  std::string text = io::csv_header(header);
  for (std::size_t k = 0; k < bins; ++k) {
    std::vector<double> row = {profile.z[k], profile.concentration[k]};
    for (int a = 0; a < ns; ++a) row.push_back(profile.by_species[a][k]);
    row.push_back(members[k] > 0 ? pressure_sum[k] / members[k] : 0.0);
    row.push_back(k < sigma.size() ? sigma[k] : 0.0);
    if (column) {
      row.push_back(column->fluid_flux_at(profile.z[k]));
      row.push_back(floor_pressure + column->pressure_at(profile.z[k]));
    }
    text += io::csv_row(row);
  }
  std::error_code ec;
  fs::create_directories(dir / "profiles", ec);
  io::write_file_atomic(dir / "profiles" / fmt::format("profile_{:.6f}.csv", sys.time()), text);
}

std::string tracks_header() { return "time[s],id[1],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s]\n"; }

std::string track_row(double t, const Particles& p, std::size_t i) {
  return io::csv_row(
      std::vector<double>{t, static_cast<double>(p.id[i]), p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i]});
}

void write_particles_csv(const fs::path& path, const System& sys, const ContactSummary& c) {
  const Particles& p = sys.particles();
  const std::vector<double> pressure = analysis::particle_pressure(p, c.elastic_sum);  // paper p_i (§10)
  const bool spin = sys.rotation();  // a rotating run adds omega (a translation-only run writes what it always wrote)
  // Written in pieces of about 64 KiB, so that the text of the whole file is never in memory (275 B per particle).
  io::write_file_atomic_pieces(path, [&](const std::function<void(std::string_view)>& emit) {
    std::string text = "id[1],species[1],radius[m],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s],contacts[1],pressure[Pa]";
    text += spin ? ",wx[rad/s],wy[rad/s],wz[rad/s]\n" : "\n";
    auto out = std::back_inserter(text);
    for (std::size_t i = 0; i < p.size(); ++i) {
      fmt::format_to(out, "{},{},{:.10g},{:.17g},{:.17g},{:.17g},{:.10g},{:.10g},{:.10g},{},{:.10g}", p.id[i],
                     p.species[i], p.radius[i], p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], c.contacts[i],
                     pressure[i]);
      if (spin) fmt::format_to(out, ",{:.10g},{:.10g},{:.10g}", p.wx[i], p.wy[i], p.wz[i]);
      text += '\n';
      if (text.size() >= (std::size_t{1} << 16)) {
        emit(text);
        text.clear();
      }
    }
    emit(text);
  });
}

std::vector<std::string> species_names(const Scenario& s) {
  std::vector<std::string> names;
  for (const Species& sp : s.species) names.push_back(sp.name);
  if (s.species.empty()) names.emplace_back("species0");
  return names;
}

SnapshotData snapshot_data(const Scenario& s, const System& sys, const ContactSummary& c, std::vector<double> stress) {
  const Particles& p = sys.particles();
  io::PointArray contacts{"contacts", 1, {}}, pressure{"pressure", 1, analysis::particle_pressure(p, c.elastic_sum)};
  io::PointArray force{"force", 3, {}};  // the total force of the last step [N]
  contacts.values.reserve(p.size());
  force.values.reserve(3 * p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    contacts.values.push_back(c.contacts[i]);
    force.values.insert(force.values.end(), {p.fx[i], p.fy[i], p.fz[i]});
  }
  SnapshotData data;
  data.arrays = {std::move(contacts), std::move(pressure), std::move(force)};
  if (sys.rotation()) {  // omega [rad/s] of a rotating run
    io::PointArray spin{"angular_velocity", 3, {}};
    spin.values.reserve(3 * p.size());
    for (std::size_t i = 0; i < p.size(); ++i) spin.values.insert(spin.values.end(), {p.wx[i], p.wy[i], p.wz[i]});
    data.arrays.push_back(std::move(spin));
  }
  if (!stress.empty()) data.arrays.push_back({"stress", 9, std::move(stress)});
  data.field = io::FieldData{sys.time(), {{"species_names", species_names(s)}}};
  return data;
}

io::hdf5::Meta snapshot_array_meta(const std::string& name) {
  static const std::vector<std::pair<std::string, io::hdf5::Meta>> table = {
      {"contacts", {"1", "contacts of the particle (pairs and planes)"}},
      {"pressure", {"Pa", "the paper's particle pressure p_i (sum of the elastic normal forces / 4 pi r^2)"}},
      {"force", {"N", "total force on the particle in the last step"}},
      {"angular_velocity", {"rad/s", "angular velocity omega"}},
      {"stress", {"Pa", "Love-Weber stress tensor of the particle, row-major, compression positive"}},
  };
  for (const auto& [key, meta] : table)
    if (key == name) return meta;
  throw RuntimeError(fmt::format("snapshot array \"{}\" has no unit in snapshot_array_meta", name));
}

void write_snapshot(const fs::path& path, const Scenario& s, const System& sys, const ContactSummary& c,
                    std::vector<double> stress) {
  const SnapshotData data = snapshot_data(s, sys, c, std::move(stress));
  io::write_vtp(path, sys.particles(), data.arrays, data.field);
}

void write_h5part_snapshot(const fs::path& path, std::int64_t step, const System& sys, const SnapshotData& data) {
  std::vector<io::StepArray> extra;
  for (const io::PointArray& a : data.arrays) extra.push_back({&a, snapshot_array_meta(a.name)});
  io::write_h5part_step(path, step, sys.time(), sys.particles(), extra);
}

double write_summary(const fs::path& dir, const Scenario& s, const System& sys, const PhaseTimes& phases,
                     const RunTimes& times, const TimeSeriesColumns& series, const std::vector<double>& final_values,
                     const nlohmann::ordered_json& ranks) {
  const std::size_t n = sys.particles().size();
  nlohmann::ordered_json j;
  j["sedem_version"] = SEDEM_VERSION;
  j["commit"] = SEDEM_COMMIT;
  j["compiler"] = SEDEM_COMPILER;
  j["scenario"] = s.source_file;
  j["particles"] = n;
  // The threads that stepped: the team's, or one per rank where the ranks are threads.
  j["threads"] = !ranks.is_null() && ranks["over"] == "threads" ? ranks["ranks"].get<int>() : parallel::threads();
  if (!times.thread_seconds.empty()) {  // the sizes the run chose (parallel/thread_tuner.hpp)
    nlohmann::ordered_json at;
    for (const auto& [size, seconds] : times.thread_seconds) at[std::to_string(size)] = seconds;
    j["thread_seconds"] = at;
  }
  if (!ranks.is_null()) j["decomposition"] = ranks;
  j["steps"] = sys.steps();
  j["simulated_time"] = sys.time();
  j["mean_dt"] = sys.steps() > 0 ? sys.time() / static_cast<double>(sys.steps()) : 0.0;
  j["wall_seconds"] = times.wall;
  j["session_steps"] = times.session_steps;
  j["session_wall_seconds"] = times.session_wall;
  const double rate = times.session_wall > 0
                          ? static_cast<double>(times.session_steps) * static_cast<double>(n) / times.session_wall
                          : 0.0;
  j["particle_steps_per_second"] = rate;
  j["neighbor_builds"] = sys.neighbor_builds();
  j["phase_seconds"] = {{"neighbors", phases.neighbors},
                        {"forces", phases.forces},
                        {"integration", phases.integration},
                        {"output", times.output_seconds}};
  nlohmann::ordered_json fin, fin_units;
  for (std::size_t k = 0; k < series.columns().size(); ++k) {
    fin[series.columns()[k]->name] = final_values[k];
    fin_units[series.columns()[k]->name] = series.columns()[k]->unit;
  }
  j["final"] = fin;
  j["concentration"] = sys.concentration();
  j["viscosity"] = sys.viscosity();
  // The unit of every numeric entry ("1": dimensionless); an object's units as one string when they share it.
  nlohmann::ordered_json units = {{"particles", "1"},
                                  {"threads", "1"},
                                  {"thread_seconds", "s"},
                                  {"steps", "1"},
                                  {"simulated_time", "s"},
                                  {"mean_dt", "s"},
                                  {"wall_seconds", "s"},
                                  {"session_steps", "1"},
                                  {"session_wall_seconds", "s"},
                                  {"particle_steps_per_second", "1/s"},
                                  {"neighbor_builds", "1"},
                                  {"phase_seconds", "s"},
                                  {"final", fin_units},
                                  {"concentration", "1"},
                                  {"viscosity", "Pa s"}};
  if (times.thread_seconds.empty()) units.erase("thread_seconds");
  if (!ranks.is_null()) {
    nlohmann::ordered_json rank_units;
    for (const auto& [key, value] : ranks.items())
      if (!value.is_string()) rank_units[key] = key.ends_with("seconds_max") ? "s" : "1";
    units["decomposition"] = rank_units;
  }
  j["units"] = units;
  io::write_file_atomic(dir / "summary.json", j.dump(2) + "\n");
  return rate;
}

}  // namespace sedem::app
