// The run loop with its outputs (timeseries.csv, tracks.csv, snapshots/*.vtp + snapshots.pvd,
// particles_final.csv, summary.json), the progress line, and the estimates printed by `sedem check`.
#include "app/runner.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <limits>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "analysis/diagnostics.hpp"
#include "analysis/stress.hpp"
#include "core/error.hpp"
#include "integrate/system.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "io/csv.hpp"
#include "io/vtk.hpp"
#include "physics/body/drag.hpp"
#include "physics/contact/effective.hpp"
#include "physics/dlvo.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"
#if SEDEM_HAVE_MPI
#include "parallel/mpi/domain.hpp"
#endif

namespace sedem::app {
namespace fs = std::filesystem;
namespace {

const std::vector<std::string> kTimeseriesColumns = {
    "time", "dt", "steps", "kinetic_energy", "max_speed", "contacts", "wall_contacts", "mean_coordination",
    "floor_force", "max_overlap_ratio", "neighbor_builds",
    // §10 diagnostics
    "sediment_height", "paper_layer_height", "suspension_interface", "porosity_bulk", "porosity_full", "clusters",
    "mean_cluster_size", "largest_cluster", "segregation_index", "time_over_t0", "height_over_L0"};
const std::vector<std::string> kPistonColumns = {
    "piston_position", "piston_velocity", "piston_contacts", "piston_particle_pressure", "pressure_drop",
    "cake_height", "cake_porosity", "filtrate_volume"};

std::vector<std::string> timeseries_columns(const Scenario& s) {
  std::vector<std::string> columns = kTimeseriesColumns;
  if (s.piston_mode != "none") columns.insert(columns.end(), kPistonColumns.begin(), kPistonColumns.end());
  return columns;
}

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
  const analysis::DiagnosticSettings settings{.width = sys.box().width,
                                              .periodic = sys.box().periodic,
                                              .diameter = 2 * largest_radius(p),
                                              .c_star = 0.3,
                                              .z_max = top_of_particles(p) + 2 * largest_radius(p)};  // a slab above the top
  return analysis::compute_diagnostics(p, c.contacts, c.pairs, settings);
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds)) return "unknown";
  if (seconds < 120) return fmt::format("{:.0f} s", seconds);
  if (seconds < 7200) return fmt::format("{:.1f} min", seconds / 60);
  if (seconds < 172800) return fmt::format("{:.1f} h", seconds / 3600);
  return fmt::format("{:.1f} days", seconds / 86400);
}

// Refuses a directory that holds something other than a sedem run, or a run unless --force. Returns whether an
// old run must be removed (done only once the new input has been fully validated).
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
    const walls::PistonState& ps = sys.piston();
    const double p_part = ps.particle_force / sys.piston_area();
    row.insert(row.end(), {ps.position, ps.velocity, static_cast<double>(ps.contacts), p_part,
                           s.piston_pressure - s.outlet_pressure - p_part, ps.cake_height, ps.cake_porosity,
                           s.piston_start - ps.position});
  }
  return row;
}

// profiles/profile_<t>.csv: per slab of the packing's height, the concentration (all and per species), the paper's
// layer pressure averaged over the particles with centres in the slab, and the slab stress sigma_zz (§10).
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
  const std::vector<double> sigma = analysis::slab_stress_zz(sys.particles(), sys.box().width, sys.contacts(), bin, top);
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

void write_particles_csv(const fs::path& path, const System& sys, const ContactSummary& c) {
  const Particles& p = sys.particles();
  std::string text = "id,species,radius,x,y,z,vx,vy,vz,contacts,pressure\n";
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i];
    const double pressure = c.elastic_sum[i] / (4 * units::pi * r * r);  // paper p_i (§10)
    text += fmt::format("{},{},{:.10g},{:.17g},{:.17g},{:.17g},{:.10g},{:.10g},{:.10g},{},{:.10g}\n", p.id[i],
                        p.species[i], r, p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], c.contacts[i], pressure);
  }
  io::write_file_atomic(path, text);
}

void write_snapshot(const fs::path& path, const System& sys, const ContactSummary& c) {
  const Particles& p = sys.particles();
  io::PointArray contacts{"contacts", 1, {}}, pressure{"pressure", 1, {}};
  contacts.values.reserve(p.size());
  pressure.values.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    contacts.values.push_back(c.contacts[i]);
    pressure.values.push_back(c.elastic_sum[i] / (4 * units::pi * p.radius[i] * p.radius[i]));
  }
  io::write_vtp(path, p, {contacts, pressure});
}

}  // namespace

namespace {

// Slots of the particles named by [output] track; InputError if an id does not exist.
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

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }

// Fault checks at each output interval (§ faults): non-finite state, overlaps beyond a fraction of r, kinetic
// energy beyond anything gravity and adhesion could have supplied. Throws RuntimeError naming step, time, ids.
class FaultMonitor {
 public:
  FaultMonitor(const Scenario& s, const System& sys)
      : max_overlap_(s.max_overlap), has_input_(s.fluid_velocity_z != 0 || s.piston_mode != "none") {
    const Particles& p = sys.particles();
    double r_max = 0, f_ad = 0;
    for (const auto& sp : s.species) f_ad = std::max(f_ad, sp.material.adhesion);
    const EnergyBudget e = sys.energy();
    for (std::size_t i = 0; i < p.size(); ++i) r_max = std::max(r_max, p.radius[i]);
    // Energy scale: the potential energy of gravity above the floor plus the kinetic energy and a generous bound
    // on the adhesive binding energy (6 contacts per particle, overlaps of 1 % r).
    double potential = 0;
    for (std::size_t i = 0; i < p.size(); ++i) potential += std::abs(p.fz[i]) * std::max(p.z[i], 0.0);
    energy_bound_ = 10 * (std::abs(e.gravitational) + potential + e.kinetic + 6.0 * static_cast<double>(p.size()) *
                                                                               f_ad * 2 * r_max * 0.01 * r_max) +
                    1e-30;
  }

  void check(const System& sys, const ContactSummary& c) const {
    const Particles& p = sys.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double v[9] = {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.fx[i], p.fy[i], p.fz[i]};
      for (double x : v)
        if (!std::isfinite(x))
          fail(sys, fmt::format("particle id {} has a non-finite position, velocity or force", p.id[i]),
               "the time step is too large for the contact stiffness, or the input is inconsistent");
    }
    if (c.max_overlap_ratio > max_overlap_) {
      std::int64_t a = -1, b = -1;
      double worst = 0;
      sys.for_each_contact([&](const ContactRecord& r) {
        const double ratio = r.overlap / (r.j >= 0 ? std::min(p.radius[r.i], p.radius[r.j]) : p.radius[r.i]);
        if (ratio > worst) {
          worst = ratio;
          a = p.id[r.i];
          b = r.j >= 0 ? p.id[r.j] : -1;
        }
      });
      fail(sys,
           fmt::format("overlap {:.3g} of the radius between particle id {} and {} (limit [output] max_overlap = {:g})",
                       worst, a, b >= 0 ? fmt::format("particle id {}", b) : std::string("a wall"), max_overlap_),
           "E too soft for the loads (adhesion, piston): raise youngs_modulus within PHYSICS §9's bound, or the time "
           "step is too large");
    }
    if (!has_input_) {
      const double ke = sys.kinetic_energy();
      if (ke > energy_bound_)
        fail(sys, fmt::format("kinetic energy {:.3g} J exceeds 10x what gravity and adhesion can supply ({:.3g} J)", ke,
                              energy_bound_ / 10),
             "numerical instability: the time step is too large (lower collision_fraction or stiffness_fraction)");
    }
  }

 private:
  [[noreturn]] static void fail(const System& sys, const std::string& what, const std::string& cause) {
    throw RuntimeError(fmt::format("numerical fault at step {}, t = {:.6g} s: {}; likely cause: {}. The last good "
                                   "checkpoint is kept: fix the scenario and start again, or resume it",
                                   sys.steps(), sys.time(), what, cause));
  }
  double max_overlap_, energy_bound_ = 0;
  bool has_input_;
};

// Run-control decisions of a step, taken together by all ranks of a distributed run.
enum StepFlags : int { kOutputDue = 1, kCheckpointDue = 2, kStopDue = 4 };

// Where a run steps: its own System (serial), or this rank's share of it under an MPI decomposition. In the latter
// case the RunLoop's System is rank 0's full copy, refreshed from a gather whenever an output or a checkpoint is due.
struct Engine {
  System* local = nullptr;  // null: the RunLoop's System steps
#if SEDEM_HAVE_MPI
  parallel::MpiDomain* domain = nullptr;
#endif
  // Flags decided before a step (rank 0: outputs and checkpoints; any rank: a stop signal) ...
  void propose(int flags) const {
#if SEDEM_HAVE_MPI
    if (domain) domain->set_control(flags);
#endif
    (void)flags;
  }
  // ... and, after it, as all ranks agreed on them.
  int agreed(int flags) const {
#if SEDEM_HAVE_MPI
    if (domain) return domain->control();
#endif
    return flags;
  }
  void sync(System& view) const {
#if SEDEM_HAVE_MPI
    if (domain)
      if (const SystemState* state = domain->gather(local->live_state())) view.restore(*state);
#else
    (void)view;
#endif
  }
};

// The run loop and its outputs, for a fresh run and for a resumed one.
class RunLoop {
 public:
  RunLoop(const Scenario& scenario, fs::path dir, const RunOptions& options, System system,
          const io::RunProgress* resume_from, Engine engine = {})
      : s_(scenario),
        dir_(std::move(dir)),
        options_(options),
        sys_(std::move(system)),
        timeseries_(resume_from ? io::AtomicStream(dir_ / "timeseries.csv", resume_from->timeseries_bytes)
                                : io::AtomicStream(dir_ / "timeseries.csv")),
        tracks_(resume_from ? io::AtomicStream(dir_ / "tracks.csv", resume_from->tracks_bytes)
                            : io::AtomicStream(dir_ / "tracks.csv")),
        pvd_(dir_ / "snapshots.pvd"),
        faults_(scenario, sys_),
        columns_(timeseries_columns(scenario)),
        t0_(reference_time(scenario, sys_.particles())),
        engine_(engine),
        live_(engine.local ? engine.local : &sys_) {
    tracked_ = tracked_slots(s_, sys_.particles());
    // Profiles at times already passed were written before the checkpoint.
    while (next_profile_ < s_.profile_times.size() && s_.profile_times[next_profile_] <= sys_.time()) ++next_profile_;
    if (resume_from) {
      progress_ = *resume_from;
      for (std::size_t k = 0; k < progress_.pvd_times.size(); ++k) pvd_.add(progress_.pvd_times[k], progress_.pvd_files[k]);
      pvd_.write();
    } else {
      timeseries_.write(io::csv_header(columns_));
      tracks_.write("time,id,x,y,z,vx,vy,vz\n");
      emit(false);
      if (s_.snapshot_interval <= 0) snapshot(sys_.contact_summary());  // the first snapshot is at t = 0
    }
  }

  // Runs to the scenario's duration. Returns 0 when finished, kInterruptedStatus after SIGINT/SIGTERM.
  int run() {
    const auto wall_start = std::chrono::steady_clock::now();
    const double wall_before = progress_.wall_seconds;
    auto wall_now = [&] {
      return wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    };
    g_stop_signal = 0;
    auto old_int = std::signal(SIGINT, on_stop_signal);
    auto old_term = std::signal(SIGTERM, on_stop_signal);
    System& live = *live_;  // the stepping system (this rank's share in a distributed run)
    const std::size_t n = sys_.particles().size();
    const std::int64_t steps_before = live.steps();
    auto last_progress = std::chrono::steady_clock::now(), last_checkpoint = last_progress;
    std::int64_t last_steps = live.steps();
    double last_time = live.time();
    int status = 0;
    while (live.time() < s_.duration) {
      // Decided before the step, for the time it will reach (time + dt is exactly what step() adds), so that a
      // distributed run agrees on them within the step's own reduction.
      const double t = live.time() + live.dt();
      auto now = std::chrono::steady_clock::now();
      int flags = 0;
      if (t >= progress_.next_series || (!tracked_.empty() && t >= progress_.next_track) ||
          (s_.snapshot_interval > 0 && t >= progress_.next_snapshot) ||
          (next_profile_ < s_.profile_times.size() && t >= s_.profile_times[next_profile_]))
        flags |= kOutputDue;
      if (std::chrono::duration<double>(now - last_checkpoint).count() >= s_.checkpoint_interval) flags |= kCheckpointDue;
      if (g_stop_signal != 0) flags |= kStopDue;
      engine_.propose(flags);
      live.step();
      check_dt(live);
      flags = engine_.agreed(flags);
      now = std::chrono::steady_clock::now();
      if (flags != 0) engine_.sync(sys_);
      if (flags & kOutputDue) emit(false);
      if (flags & kStopDue) {
        checkpoint(wall_now());
        fmt::print(stderr, "sedem: {} at t = {:.6g} s (step {}): checkpoint written; continue with `sedem resume {}`\n",
                   g_stop_signal == SIGINT ? "interrupted" : "terminated", sys_.time(), sys_.steps(), dir_.string());
        status = kInterruptedStatus;
        break;
      }
      if (flags & kCheckpointDue) {
        checkpoint(wall_now());
        last_checkpoint = now;
      }
      const double since = std::chrono::duration<double>(now - last_progress).count();
      if (!options_.quiet && since >= s_.progress_interval) {
        const double steps_per_s = static_cast<double>(live.steps() - last_steps) / since;
        const double sim_rate = (live.time() - last_time) / since;
        const double eta = sim_rate > 0 ? (s_.duration - live.time()) / sim_rate : std::numeric_limits<double>::infinity();
        fmt::print(stderr,
                   "sedem: t = {:.4g} / {:.4g} s ({:4.1f} %)  dt = {:.3g} s  {:.3g} steps/s  {:.3g} particle-steps/s  "
                   "ETA {}{}\n",
                   live.time(), s_.duration, 100 * live.time() / s_.duration, live.dt(), steps_per_s,
                   steps_per_s * static_cast<double>(n), format_duration(eta),
                   live.has_piston() ? fmt::format("  piston z = {:.4g} mm, {} contacts", 1e3 * live.piston().position,
                                                   live.piston().contacts)
                                     : std::string());
        last_progress = now;
        last_steps = live.steps();
        last_time = live.time();
      }
    }
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
    if (status != 0) return status;
    engine_.sync(sys_);
#if SEDEM_HAVE_MPI
    if (engine_.domain) ranks_ = engine_.domain->stats(engine_.local->live_state(), engine_.local->phase_times());
#endif
    // The checkpoint at the end precedes the final outputs, so `resume --until` continues exactly as an
    // uninterrupted longer run would (the final off-interval row and snapshot are dropped and rewritten).
    checkpoint(wall_now());
    finish(wall_now(), sys_.steps() - steps_before, wall_now() - wall_before);
    return 0;
  }

 private:
  void check_dt(const System& sys) const {
    if (!std::isfinite(sys.dt()) || sys.dt() <= 0)
      throw RuntimeError(fmt::format("numerical fault at step {}, t = {:g} s: the time step became {:g} s", sys.steps(),
                                     sys.time(), sys.dt()));
  }

  void snapshot(const ContactSummary& c) {
    const std::string name = fmt::format("snapshots/snapshot_{:06d}.vtp", progress_.snapshot_index++);
    write_snapshot(dir_ / name, sys_, c);
    pvd_.add(sys_.time(), name);
    progress_.pvd_times.push_back(sys_.time());
    progress_.pvd_files.push_back(name);
    pvd_.write();
  }

  void emit(bool final) {
    const auto t0 = std::chrono::steady_clock::now();
    const double t = sys_.time();
    const bool series_due = (final && t > progress_.last_series_time) || t >= progress_.next_series;
    const bool snapshot_due = final || (s_.snapshot_interval > 0 && t >= progress_.next_snapshot);
    const bool profile_now = final || profile_due();
    if (series_due || snapshot_due || profile_now) {
      const ContactSummary c = sys_.contact_summary();
      faults_.check(sys_, c);
      if (profile_now) {
        write_profile(dir_, s_, sys_, c);
        while (next_profile_ < s_.profile_times.size() && s_.profile_times[next_profile_] <= t) ++next_profile_;
      }
      if (series_due) {
        timeseries_.write(io::csv_row(timeseries_row(s_, t0_, sys_, c)));
        progress_.last_series_time = t;
        while (progress_.next_series <= t) progress_.next_series += s_.timeseries_interval;
      }
      if (snapshot_due) {
        snapshot(c);
        if (s_.snapshot_interval > 0)
          while (progress_.next_snapshot <= t) progress_.next_snapshot += s_.snapshot_interval;
      }
    }
    if (!tracked_.empty() && t >= progress_.next_track) {
      const Particles& p = sys_.particles();
      for (std::size_t i : tracked_)
        tracks_.write(io::csv_row(std::vector<double>{t, static_cast<double>(p.id[i]), p.x[i], p.y[i], p.z[i], p.vx[i],
                                                      p.vy[i], p.vz[i]}));
      while (progress_.next_track <= t) progress_.next_track += s_.track_interval;
    }
    progress_.output_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  void checkpoint(double wall_seconds) {
    timeseries_.sync();
    tracks_.sync();
    progress_.timeseries_bytes = timeseries_.size();
    progress_.tracks_bytes = tracks_.size();
    progress_.wall_seconds = wall_seconds;
    Scenario resolved = s_;
    resolved.output = dir_.string();
    io::write_checkpoint(dir_ / "checkpoint.h5", {to_resolved_toml(resolved), progress_, sys_.state()});
  }

  // wall: of the whole run, resumed sessions included; the throughput is that of this session.
  void finish(double wall, std::int64_t session_steps, double session_wall) {
    emit(true);
    const ContactSummary final_contacts = sys_.contact_summary();
    write_particles_csv(dir_ / "particles_final.csv", sys_, final_contacts);
    timeseries_.commit();
    tracks_.commit();
    const std::size_t n = sys_.particles().size();
    const PhaseTimes& t = live_->phase_times();
    const auto final_row = timeseries_row(s_, t0_, sys_, final_contacts);
    nlohmann::ordered_json j;
    j["sedem_version"] = SEDEM_VERSION;
    j["commit"] = SEDEM_COMMIT;
    j["compiler"] = SEDEM_COMPILER;
    j["scenario"] = s_.source_file;
    j["particles"] = n;
    j["threads"] = omp_get_max_threads();
#if SEDEM_HAVE_MPI
    if (engine_.domain)
      j["mpi"] = {{"ranks", engine_.domain->size()},
                  {"particles_per_rank_min", ranks_.min_owned},
                  {"particles_per_rank_max", ranks_.max_owned},
                  {"ghosts_per_rank_max", ranks_.max_ghosts},
                  {"phase_seconds_max",
                   {{"neighbors", ranks_.phase_max[0]}, {"forces", ranks_.phase_max[1]},
                    {"integration", ranks_.phase_max[2]}}},
                  {"decompositions", ranks_.rebalances},
                  {"migrations", ranks_.migrated},
                  {"imbalance_threshold", options_.imbalance}};
#endif
    j["steps"] = sys_.steps();
    j["simulated_time"] = sys_.time();
    j["mean_dt"] = sys_.steps() > 0 ? sys_.time() / static_cast<double>(sys_.steps()) : 0.0;
    j["wall_seconds"] = wall;
    j["session_steps"] = session_steps;
    j["session_wall_seconds"] = session_wall;
    j["particle_steps_per_second"] =
        session_wall > 0 ? static_cast<double>(session_steps) * static_cast<double>(n) / session_wall : 0.0;
    j["neighbor_builds"] = sys_.neighbor_builds();
    j["phase_seconds"] = {{"neighbors", t.neighbors},
                          {"forces", t.forces},
                          {"integration", t.integration},
                          {"output", progress_.output_seconds}};
    nlohmann::ordered_json fin;
    for (std::size_t k = 0; k < columns_.size(); ++k) fin[columns_[k]] = final_row[k];
    j["final"] = fin;
    j["concentration"] = sys_.concentration();
    j["viscosity"] = sys_.viscosity();
    io::write_file_atomic(dir_ / "summary.json", j.dump(2) + "\n");
    if (!options_.quiet)
      fmt::print(stderr,
                 "sedem: done: {} particles, {} steps, {:.4g} s simulated in {:.1f} s wall ({:.3g} particle-steps/s, "
                 "{}); results in {}\n",
                 n, sys_.steps(), sys_.time(), wall, j["particle_steps_per_second"].get<double>(),
                 ranks() > 1 ? fmt::format("{} ranks x {} threads", ranks(), omp_get_max_threads())
                             : fmt::format("{} threads", omp_get_max_threads()),
                 dir_.string());
  }

  Scenario s_;
  fs::path dir_;
  RunOptions options_;
  System sys_;
  io::AtomicStream timeseries_, tracks_;
  io::PvdSeries pvd_;
  FaultMonitor faults_;
  io::RunProgress progress_;
  std::vector<std::size_t> tracked_;
  std::vector<std::string> columns_;
  double t0_;
  Engine engine_;
  System* live_;
#if SEDEM_HAVE_MPI
  parallel::DomainStats ranks_;
#endif
  std::size_t next_profile_ = 0;

  int ranks() const {
#if SEDEM_HAVE_MPI
    if (engine_.domain) return engine_.domain->size();
#endif
    return 1;
  }

  bool profile_due() const {
    return next_profile_ < s_.profile_times.size() && sys_.time() >= s_.profile_times[next_profile_];
  }
};

#if SEDEM_HAVE_MPI
// A rank other than 0 of a distributed run: the same steps and collectives as rank 0's RunLoop, without outputs.
int follow(const Scenario& s, System& local, parallel::MpiDomain& domain) {
  g_stop_signal = 0;
  auto old_int = std::signal(SIGINT, on_stop_signal);
  auto old_term = std::signal(SIGTERM, on_stop_signal);
  int status = 0;
  while (local.time() < s.duration) {
    domain.set_control(g_stop_signal != 0 ? kStopDue : 0);
    local.step();
    if (!std::isfinite(local.dt()) || local.dt() <= 0)
      throw RuntimeError(fmt::format("numerical fault at step {}, t = {:g} s: the time step became {:g} s",
                                     local.steps(), local.time(), local.dt()));
    const int flags = domain.control();
    if (flags != 0) domain.gather(local.live_state());
    if (flags & kStopDue) {
      status = kInterruptedStatus;
      break;
    }
  }
  std::signal(SIGINT, old_int);
  std::signal(SIGTERM, old_term);
  if (status != 0) return status;
  domain.gather(local.live_state());
  domain.stats(local.live_state(), local.phase_times());
  return 0;
}
#endif

// Runs `full` (the whole system, on every rank) over the ranks of MPI_COMM_WORLD, or serially without MPI.
int run_system(const Scenario& scenario, const fs::path& dir, const RunOptions& options, System full,
               const io::RunProgress* resume_from) {
#if SEDEM_HAVE_MPI
  if (distributed()) {
    parallel::MpiDomain domain(MPI_COMM_WORLD, options.imbalance);
    if (domain.rank() == 0) {
      System view = full;  // rank 0 writes the outputs from this copy, refreshed by gathers
      full.attach(domain);
      RunLoop loop(scenario, dir, options, std::move(view), resume_from, Engine{&full, &domain});
      return loop.run();
    }
    full.attach(domain);
    return follow(scenario, full, domain);
  }
#endif
  RunLoop loop(scenario, dir, options, std::move(full), resume_from);
  return loop.run();
}

}  // namespace

namespace {

// {rank, ranks} of this process in MPI_COMM_WORLD; {0, 1} when MPI is not running.
std::pair<int, int> world() {
  int rank = 0, ranks = 1;
#if SEDEM_HAVE_MPI
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized) {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  }
#endif
  return {rank, ranks};
}

}  // namespace

bool distributed() { return world().second > 1; }

bool is_root() { return world().first == 0; }

int run_scenario(const Scenario& scenario, const RunOptions& options) {
  const fs::path dir = options.output_dir.empty() ? fs::path(scenario.output) : options.output_dir;
  const bool root = is_root();  // in a distributed run only rank 0 touches the output directory
  const bool replace = root ? check_output(dir, options.force) : false;
  if (options.threads > 0) omp_set_num_threads(options.threads);
  Particles initial = build_particles(scenario);  // may throw InputError: nothing written or removed yet
  tracked_slots(scenario, initial);                // likewise
  System system = build_system(scenario, std::move(initial));     // likewise (e.g. a piston without any resistance)
  if (!root) return run_system(scenario, dir, options, std::move(system), nullptr);
  if (replace) fs::remove_all(dir);
  std::error_code ec;
  fs::create_directories(dir / "snapshots", ec);
  if (ec) throw RuntimeError(fmt::format("cannot create output directory {}: {}", dir.string(), ec.message()));
  Scenario resolved = scenario;
  resolved.output = dir.string();  // where this run actually went
  io::write_file_atomic(dir / "scenario.resolved.toml", to_resolved_toml(resolved));  // also proves it is writable
  return run_system(scenario, dir, options, std::move(system), nullptr);
}

int resume_run(const fs::path& dir, std::optional<double> until, const RunOptions& options) {
  const fs::path file = dir / "checkpoint.h5";
  if (!fs::exists(file))
    throw InputError(fmt::format("{}: no checkpoint.h5 here; `sedem resume` continues a run that `sedem run` started",
                                 dir.string()));
  const io::Checkpoint c = io::read_checkpoint(file);
  Scenario scenario = load_scenario_string(c.scenario_toml, (dir / "scenario.resolved.toml").string()).scenario;
  if (until) {
    if (*until <= c.system.time)
      throw InputError(fmt::format("--until {:g}: expected a time after the checkpoint's t = {:.6g} s", *until,
                                   c.system.time));
    scenario.duration = *until;
  } else if (c.system.time >= scenario.duration) {
    throw InputError(fmt::format("{}: the run is finished (t = {:.6g} s); pass --until T to extend it", dir.string(),
                                 c.system.time));
  }
  if (options.threads > 0) omp_set_num_threads(options.threads);
  Particles p;
  p.resize(c.system.particles.size());
  p.x = c.system.particles.x;
  p.y = c.system.particles.y;
  p.z = c.system.particles.z;
  p.radius = c.system.particles.radius;
  p.id = c.system.particles.id;
  p.species = c.system.particles.species;
  System sys = build_system(scenario, std::move(p));
  sys.restore(c.system);
  if (until && is_root()) {  // the resolved scenario records the new duration
    Scenario resolved = scenario;
    resolved.output = dir.string();
    io::write_file_atomic(dir / "scenario.resolved.toml", to_resolved_toml(resolved));
  }
  return run_system(scenario, dir, options, std::move(sys), &c.progress);
}

void print_check(const Scenario& s) {
  // Place the particles exactly as `run` would, so that check and run agree on validity (a random placement that
  // cannot fit fails here too).
  const Particles p = build_particles(s);
  tracked_slots(s, p);
  fmt::print("scenario: {}\n", s.source_file);
  const std::size_t total = p.size();
  const std::size_t nspecies = std::max<std::size_t>(1, s.species.size());
  std::vector<std::size_t> count(nspecies, 0);
  std::vector<double> volume(nspecies, 0.0);
  double solid_volume = 0, r_ref = 0, r_min = std::numeric_limits<double>::infinity();
  const Material* ref_material = s.species.empty() ? &s.material : &s.species.front().material;
  for (std::size_t i = 0; i < total; ++i) {
    const double r = p.radius[i], v = (4.0 / 3.0) * units::pi * r * r * r;
    const auto k = static_cast<std::size_t>(p.species[i]);
    ++count[k];
    volume[k] += v;
    solid_volume += v;
    if (r > r_ref && !s.species.empty()) ref_material = &s.species[k].material;
    r_ref = std::max(r_ref, r);
    r_min = std::min(r_min, r);
  }
  for (std::size_t k = 0; k < s.species.size(); ++k)
    fmt::print("  species {} '{}': N = {} ({}), volume fraction {:.4g}\n", k, s.species[k].name, count[k],
               s.species[k].distribution.kind, volume[k] / (s.width * s.width * s.height));
  if (s.insertion_mode != "random") fmt::print("  {} insertion: N = {}\n", s.insertion_mode, total);
  const Material& m = *ref_material;
  const double c_domain = solid_volume / (s.width * s.width * s.height);
  const double c = s.fixed_concentration ? *s.fixed_concentration : c_domain;
  const double mu = s.viscosity_model == "constant" ? s.viscosity
                                                    : physics::krieger_dougherty(s.viscosity, c, s.concentration_cap);
  const double drho = s.buoyancy ? m.density - s.fluid_density : m.density;
  const double v_st = physics::stokes_velocity(r_ref, drho, s.g, s.viscosity);
  const double v_t = physics::stokes_velocity(r_ref, drho, s.g, mu);
  const double t0 = physics::settling_time_scale(s.viscosity, s.height, r_ref, drho, s.g);
  fmt::print("  N = {} particles, domain concentration C = {:.5g}, C used in mu(C) = {:.5g}, mu/mu0 = {:.6g}\n", total,
             c_domain, c, mu / s.viscosity);
  fmt::print("  t0 = 9 mu0 L0/(2 r^2 drho g) = {:.5g} s   v_St = {:.5g} m/s   v_t with mu(C) = {:.5g} m/s\n", t0, v_st,
             v_t);

  // Hertz contact time at v_St for a pair of the largest particles, and dt estimates (§9).
  const double mass = m.density * (4.0 / 3.0) * units::pi * std::pow(r_min, 3);
  const double e_eff = physics::effective_youngs(m.youngs_modulus, m.poisson_ratio, m.youngs_modulus, m.poisson_ratio);
  const double k_h = physics::hertz_stiffness(e_eff, 0.5 * r_ref, s.hertz == "paper");
  const double k_h_wall = physics::hertz_stiffness(s.rigid_walls ? m.youngs_modulus / (1 - m.poisson_ratio * m.poisson_ratio) : e_eff, r_ref, s.hertz == "paper");
  const double m_ref = m.density * (4.0 / 3.0) * units::pi * std::pow(r_ref, 3);
  const auto contact_time = physics::hertz_contact_time;
  const double tc = v_st > 0 ? contact_time(0.5 * m_ref, k_h, v_st) : 0.0;
  fmt::print("  Hertz contact time at v_St: pair {:.4g} s, sphere-wall {:.4g} s\n", tc,
             v_st > 0 ? contact_time(m_ref, k_h_wall, v_st) : 0.0);
  double dt = s.dt_value;
  if (s.dt_mode != "fixed") {
    const double v_c = 2 * v_t;
    const double k_max = std::max(k_h, k_h_wall);
    const double dt_coll = v_c > 0 ? s.collision_fraction * contact_time(0.5 * mass, k_max, v_c) : 1e300;
    // A bed contact carries adhesion plus ~10 buoyant weights; about 6 contacts per particle, k_t/k_n ~ 0.89.
    const double w_b = drho * (4.0 / 3.0) * units::pi * std::pow(r_ref, 3) * s.g;
    const double load = m.adhesion * r_ref + 10 * w_b;
    const double k_n = 1.5 * std::pow(k_h, 2.0 / 3.0) * std::cbrt(load);
    const double dt_stat = load > 0 ? s.stiffness_fraction * std::sqrt(mass / (6 * 1.89 * k_n)) : 1e300;
    const double dt_drag = mu > 0 ? s.drag_fraction * mass / physics::stokes_coefficient(mu, r_min) : 1e300;
    dt = std::min({dt_coll, dt_stat, dt_drag});
    fmt::print("  dt estimate: collision {:.3g} s, stiffness (settled bed) {:.3g} s, drag {:.3g} s -> {:.3g} s\n",
               dt_coll, dt_stat, dt_drag, dt);
  } else {
    fmt::print("  fixed dt = {:.4g} s ({:.1f} steps per pair contact time)\n", dt, tc > 0 ? tc / dt : 0.0);
  }
  const double steps = s.duration / dt;
  // Throughput of one thread measured on the project's 2-core machine (README, Performance): a settling
  // suspension (examples/demo.toml, first 0.1 s) and the settled bed of bench/scenarios/settled_bed.toml.
  constexpr double kBedRate = 6.5e6, kSuspensionRate = 2.4e7;
  const double ps = steps * static_cast<double>(total);
  fmt::print("  duration {:.4g} s -> about {:.3g} steps, {:.3g} particle-steps\n", s.duration, steps, ps);
  fmt::print("  estimated wall time on 1 thread: {} (suspension, {:.2g} particle-steps/s) to {} (settled bed, {:.2g} "
             "particle-steps/s)\n",
             format_duration(ps / kSuspensionRate), kSuspensionRate, format_duration(ps / kBedRate), kBedRate);
  if (m.dlvo) fmt::print("{}\n", physics::dlvo_report(*m.dlvo));
  if (s.piston_mode != "none") {
    // Before the piston meets the cake only R_m resists: v_p = -(P_press - P0) / (mu0 R_m) (§8).
    const double v_free = s.filter_resistance > 0 ? (s.piston_pressure - s.outlet_pressure) / (s.viscosity * s.filter_resistance)
                                                  : std::numeric_limits<double>::infinity();
    fmt::print("  piston ({}): P_press = {:.4g} Pa, R_m = {:.4g} 1/m, free speed {:.4g} m/s: from z = {:.4g} mm to the "
               "sediment's final height takes about {:.3g} s\n",
               s.piston_mode, s.piston_pressure, s.filter_resistance, v_free, 1e3 * s.piston_start,
               (s.piston_start - solid_volume / (s.width * s.width * 0.6)) / v_free);
  }
  // Softening bound (§9): max overlap <= 1 % r needs E* >= (3/4) F_max / (sqrt(R*) (0.01 r)^1.5).
  const double f_max = m.adhesion * r_ref + 10 * drho * (4.0 / 3.0) * units::pi * std::pow(r_ref, 3) * s.g;
  const double e_min = 0.75 * f_max / (std::sqrt(0.5 * r_ref) * std::pow(0.01 * r_ref, 1.5));
  fmt::print("  softening bound: E* >= {:.3g} Pa for overlaps <= 1 % r under adhesion + 10 weights (E* here {:.3g} Pa){}\n",
             e_min, e_eff, e_eff < e_min ? "  WARNING: too soft" : "");
}

}  // namespace sedem::app
