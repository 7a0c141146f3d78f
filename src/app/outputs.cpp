// The writers of a run's files (timeseries.csv, profiles, tracks, snapshots, particles_final.csv, summary.json)
// and the policy for the output directory.
#include "app/outputs.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "analysis/diagnostics.hpp"
#include "analysis/stress.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/csv.hpp"
#include "io/vtk.hpp"
#include "physics/body/drag.hpp"

namespace sedem::app {
namespace fs = std::filesystem;
namespace {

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
  const analysis::DiagnosticSettings settings{.width = sys.box().width,
                                              .periodic = sys.box().periodic,
                                              .diameter = 2 * largest_radius(p),
                                              .c_star = 0.3,
                                              .z_max = top_of_particles(p) + 2 * largest_radius(p)};  // a slab above the top
  return analysis::compute_diagnostics(p, c.contacts, c.pairs, settings);
}

const std::vector<std::string> kTimeseriesColumns = {
    "time", "dt", "steps", "kinetic_energy", "max_speed", "contacts", "wall_contacts", "mean_coordination",
    "floor_force", "max_overlap_ratio", "neighbor_builds",
    // §10 diagnostics
    "sediment_height", "paper_layer_height", "suspension_interface", "porosity_bulk", "porosity_full", "clusters",
    "mean_cluster_size", "largest_cluster", "segregation_index", "time_over_t0", "height_over_L0"};
const std::vector<std::string> kPistonColumns = {
    "piston_position", "piston_velocity", "piston_contacts", "piston_particle_pressure", "pressure_drop",
    "cake_height", "cake_porosity", "filtrate_volume"};

}  // namespace

bool check_output(const fs::path& dir, bool force) {
  if (!fs::exists(dir)) return false;
  if (!fs::is_directory(dir)) throw InputError(fmt::format("--output {}: exists and is not a directory", dir.string()));
  if (fs::is_empty(dir)) return false;
  const bool is_run = fs::exists(dir / "scenario.resolved.toml");
  if (!is_run)
    throw InputError(fmt::format("--output {}: directory is not empty and holds no sedem run; choose another "
                                 "directory",
                                 dir.string()));
  if (!force)
    throw InputError(fmt::format("--output {}: holds a finished or partial run; pass --force to replace it",
                                 dir.string()));
  return true;
}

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

std::vector<std::string> timeseries_columns(const Scenario& s) {
  std::vector<std::string> columns = kTimeseriesColumns;
  if (s.piston_mode != "none") columns.insert(columns.end(), kPistonColumns.begin(), kPistonColumns.end());
  return columns;
}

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

std::vector<double> timeseries_row(const Scenario& s, double t0, const System& sys, const ContactSummary& c) {
  const double n = static_cast<double>(std::max<std::size_t>(1, sys.particles().size()));
  const analysis::Diagnostics d = diagnostics(sys, c);
  std::vector<double> row = {sys.time(),
          sys.dt(),
          static_cast<double>(sys.steps()),
          sys.kinetic_energy(),
          sys.max_speed(),
          static_cast<double>(c.pair_contacts),
          static_cast<double>(c.wall_contacts),
          (2.0 * static_cast<double>(c.pair_contacts) + static_cast<double>(c.wall_contacts)) / n,
          c.floor_force,
          c.max_overlap_ratio,
          static_cast<double>(sys.neighbor_builds()),
          d.sediment_height,
          d.paper_layer_height,
          d.suspension_interface,
          d.porosity_bulk,
          d.porosity_full,
          static_cast<double>(d.clusters.count),
          d.clusters.mean_size,
          static_cast<double>(d.clusters.largest),
          d.segregation_index,
          sys.time() / t0,
          d.sediment_height / s.height};
  if (sys.has_piston()) {
    const PistonState& ps = sys.piston();
    const double p_part = ps.particle_force / sys.piston_area();
    row.insert(row.end(), {ps.position, ps.velocity, static_cast<double>(ps.contacts), p_part,
                           s.piston_pressure - s.outlet_pressure - p_part, ps.cake_height, ps.cake_porosity,
                           s.piston_start - ps.position});
  }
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
  const std::vector<double> sigma = analysis::slab_stress_zz(sys, bin, top);
  std::vector<std::string> header = {"z", "concentration"};
  for (int k = 0; k < ns; ++k)
    header.push_back("concentration_" + (s.species.empty() ? std::string("species0") : s.species[k].name));
  header.insert(header.end(), {"pressure", "sigma_zz"});
  std::string text = io::csv_header(header);
  for (std::size_t k = 0; k < bins; ++k) {
    std::vector<double> row = {profile.z[k], profile.concentration[k]};
    for (int a = 0; a < ns; ++a) row.push_back(profile.by_species[a][k]);
    row.push_back(members[k] > 0 ? pressure_sum[k] / members[k] : 0.0);
    row.push_back(k < sigma.size() ? sigma[k] : 0.0);
    text += io::csv_row(row);
  }
  std::error_code ec;
  fs::create_directories(dir / "profiles", ec);
  io::write_file_atomic(dir / "profiles" / fmt::format("profile_{:.6f}.csv", sys.time()), text);
}

std::string tracks_header() { return "time,id,x,y,z,vx,vy,vz\n"; }

std::string track_row(double t, const Particles& p, std::size_t i) {
  return io::csv_row(std::vector<double>{t, static_cast<double>(p.id[i]), p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i],
                                         p.vz[i]});
}

void write_particles_csv(const fs::path& path, const System& sys, const ContactSummary& c) {
  const Particles& p = sys.particles();
  const std::vector<double> pressure = analysis::particle_pressure(p, c.elastic_sum);  // paper p_i (§10)
  std::string text = "id,species,radius,x,y,z,vx,vy,vz,contacts,pressure\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    text += fmt::format("{},{},{:.10g},{:.17g},{:.17g},{:.17g},{:.10g},{:.10g},{:.10g},{},{:.10g}\n", p.id[i],
                        p.species[i], p.radius[i], p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], c.contacts[i],
                        pressure[i]);
  io::write_file_atomic(path, text);
}

void write_snapshot(const fs::path& path, const System& sys, const ContactSummary& c) {
  const Particles& p = sys.particles();
  io::PointArray contacts{"contacts", 1, {}}, pressure{"pressure", 1, analysis::particle_pressure(p, c.elastic_sum)};
  contacts.values.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) contacts.values.push_back(c.contacts[i]);
  io::write_vtp(path, p, {contacts, pressure});
}

double write_summary(const fs::path& dir, const Scenario& s, const System& sys, const PhaseTimes& phases,
                     const RunTimes& times, const std::vector<std::string>& columns, const std::vector<double>& final_values,
                     const nlohmann::ordered_json& mpi) {
  const std::size_t n = sys.particles().size();
  nlohmann::ordered_json j;
  j["sedem_version"] = SEDEM_VERSION;
  j["commit"] = SEDEM_COMMIT;
  j["compiler"] = SEDEM_COMPILER;
  j["scenario"] = s.source_file;
  j["particles"] = n;
  j["threads"] = omp_get_max_threads();
  if (!mpi.is_null()) j["mpi"] = mpi;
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
  nlohmann::ordered_json fin;
  for (std::size_t k = 0; k < columns.size(); ++k) fin[columns[k]] = final_values[k];
  j["final"] = fin;
  j["concentration"] = sys.concentration();
  j["viscosity"] = sys.viscosity();
  io::write_file_atomic(dir / "summary.json", j.dump(2) + "\n");
  return rate;
}

}  // namespace sedem::app
