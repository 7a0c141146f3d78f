// The run loop with its outputs (timeseries.csv, tracks.csv, snapshots/*.vtp + snapshots.pvd,
// particles_final.csv, summary.json), the progress line, and the estimates printed by `sedem check`.
#include "app/runner.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/random.hpp"
#include "integrate/system.hpp"
#include "io/atomic_file.hpp"
#include "io/csv.hpp"
#include "io/vtk.hpp"
#include "physics/body/drag.hpp"
#include "physics/contact/effective.hpp"
#include "physics/dlvo.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

namespace sedem::app {
namespace fs = std::filesystem;
namespace {

const std::vector<std::string> kTimeseriesColumns = {
    "time", "dt", "steps", "kinetic_energy", "max_speed", "contacts", "wall_contacts", "mean_coordination",
    "floor_force", "max_overlap_ratio", "neighbor_builds"};

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds)) return "unknown";
  if (seconds < 120) return fmt::format("{:.0f} s", seconds);
  if (seconds < 7200) return fmt::format("{:.1f} min", seconds / 60);
  if (seconds < 172800) return fmt::format("{:.1f} h", seconds / 3600);
  return fmt::format("{:.1f} days", seconds / 86400);
}

// Refuses a directory that holds something other than a sedem run, or a run unless --force.
void prepare_output(const fs::path& dir, bool force) {
  if (!fs::exists(dir)) return;
  if (!fs::is_directory(dir)) throw InputError(fmt::format("--output {}: exists and is not a directory", dir.string()));
  if (fs::is_empty(dir)) return;
  const bool is_run = fs::exists(dir / "scenario.resolved.toml");
  if (!is_run)
    throw InputError(fmt::format("--output {}: directory is not empty and holds no sedem run; choose another "
                                 "directory",
                                 dir.string()));
  if (!force)
    throw InputError(fmt::format("--output {}: holds a finished or partial run; pass --force to replace it",
                                 dir.string()));
  fs::remove_all(dir);
}

std::vector<double> timeseries_row(const System& sys, const ContactSummary& c) {
  const double n = static_cast<double>(std::max<std::size_t>(1, sys.particles().size()));
  return {sys.time(),
          sys.dt(),
          static_cast<double>(sys.steps()),
          sys.kinetic_energy(),
          sys.max_speed(),
          static_cast<double>(c.pair_contacts),
          static_cast<double>(c.wall_contacts),
          (2.0 * static_cast<double>(c.pair_contacts) + static_cast<double>(c.wall_contacts)) / n,
          c.floor_force,
          c.max_overlap_ratio,
          static_cast<double>(sys.neighbor_builds())};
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

void write_snapshot(const fs::path& dir, int index, const System& sys, const ContactSummary& c, io::PvdSeries& pvd) {
  const Particles& p = sys.particles();
  io::PointArray contacts{"contacts", 1, {}}, pressure{"pressure", 1, {}};
  contacts.values.reserve(p.size());
  pressure.values.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    contacts.values.push_back(c.contacts[i]);
    pressure.values.push_back(c.elastic_sum[i] / (4 * units::pi * p.radius[i] * p.radius[i]));
  }
  const std::string name = fmt::format("snapshots/snapshot_{:06d}.vtp", index);
  io::write_vtp(dir / name, p, {contacts, pressure});
  pvd.add(sys.time(), name);
  pvd.write();
}

}  // namespace

void run_scenario(const Scenario& scenario, const RunOptions& options) {
  const fs::path dir = options.output_dir.empty() ? fs::path(scenario.output) : options.output_dir;
  prepare_output(dir, options.force);
  if (options.threads > 0) omp_set_num_threads(options.threads);
  Particles initial = build_particles(scenario);  // may throw InputError: nothing written yet
  std::error_code ec;
  fs::create_directories(dir / "snapshots", ec);
  if (ec) throw RuntimeError(fmt::format("cannot create output directory {}: {}", dir.string(), ec.message()));
  Scenario resolved = scenario;
  resolved.output = dir.string();  // where this run actually went
  io::write_file_atomic(dir / "scenario.resolved.toml", to_resolved_toml(resolved));

  const auto wall_start = std::chrono::steady_clock::now();
  System sys(scenario, std::move(initial));
  const std::size_t n = sys.particles().size();
  const int threads = omp_get_max_threads();

  io::AtomicStream timeseries(dir / "timeseries.csv");
  timeseries.write(io::csv_header(kTimeseriesColumns));
  io::AtomicStream tracks(dir / "tracks.csv");
  tracks.write("time,id,x,y,z,vx,vy,vz\n");
  std::vector<std::size_t> tracked;  // slots of the tracked ids
  for (std::int64_t id : scenario.track) {
    const auto& ids = sys.particles().id;
    const auto it = std::find(ids.begin(), ids.end(), id);
    if (it == ids.end())
      throw InputError(fmt::format("{}: [output] track = {}: no particle has this id (ids are 0..{})",
                                   scenario.source_file, id, n == 0 ? 0 : n - 1));
    tracked.push_back(static_cast<std::size_t>(it - ids.begin()));
  }
  io::PvdSeries pvd(dir / "snapshots.pvd");
  int snapshot_index = 0;

  auto write_tracks = [&] {
    const Particles& p = sys.particles();
    for (std::size_t i : tracked)
      tracks.write(io::csv_row(std::vector<double>{sys.time(), static_cast<double>(p.id[i]), p.x[i], p.y[i], p.z[i],
                                                   p.vx[i], p.vy[i], p.vz[i]}));
  };
  double next_series = 0, next_track = 0, next_snapshot = 0, last_series_time = -1;
  double output_seconds = 0;
  auto emit = [&](bool final) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool series_due = (final && sys.time() > last_series_time) || sys.time() >= next_series;
    const bool snapshot_due = final || (scenario.snapshot_interval > 0 && sys.time() >= next_snapshot);
    if (series_due || snapshot_due) {
      const ContactSummary c = sys.contact_summary();
      if (series_due) {
        timeseries.write(io::csv_row(timeseries_row(sys, c)));
        last_series_time = sys.time();
        while (next_series <= sys.time()) next_series += scenario.timeseries_interval;
      }
      if (snapshot_due) {
        write_snapshot(dir, snapshot_index++, sys, c, pvd);
        if (scenario.snapshot_interval > 0)
          while (next_snapshot <= sys.time()) next_snapshot += scenario.snapshot_interval;
      }
    }
    if (!tracked.empty() && sys.time() >= next_track) {
      write_tracks();
      while (next_track <= sys.time()) next_track += scenario.track_interval;
    }
    output_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };

  // The first snapshot is at t = 0 even when snapshot_interval is 0.
  emit(false);
  if (scenario.snapshot_interval <= 0) {
    write_snapshot(dir, snapshot_index++, sys, sys.contact_summary(), pvd);
  }

  auto last_progress = std::chrono::steady_clock::now();
  std::int64_t last_steps = 0;
  double last_time = 0;
  while (sys.time() < scenario.duration) {
    sys.step();
    if (!std::isfinite(sys.dt()) || sys.dt() <= 0)
      throw RuntimeError(fmt::format("step {}, t = {:g} s: time step became {:g} s; the run is numerically unstable",
                                     sys.steps(), sys.time(), sys.dt()));
    if (sys.time() >= next_series || sys.time() >= next_track ||
        (scenario.snapshot_interval > 0 && sys.time() >= next_snapshot))
      emit(false);
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_progress).count();
    if (!options.quiet && since >= scenario.progress_interval) {
      const double steps_per_s = static_cast<double>(sys.steps() - last_steps) / since;
      const double sim_rate = (sys.time() - last_time) / since;
      const double eta = sim_rate > 0 ? (scenario.duration - sys.time()) / sim_rate : std::numeric_limits<double>::infinity();
      fmt::print(stderr, "sedem: t = {:.4g} / {:.4g} s ({:4.1f} %)  dt = {:.3g} s  {:.3g} steps/s  {:.3g} particle-steps/s  ETA {}\n",
                 sys.time(), scenario.duration, 100 * sys.time() / scenario.duration, sys.dt(), steps_per_s,
                 steps_per_s * static_cast<double>(n), format_duration(eta));
      last_progress = now;
      last_steps = sys.steps();
      last_time = sys.time();
    }
  }
  emit(true);
  const ContactSummary final_contacts = sys.contact_summary();
  write_particles_csv(dir / "particles_final.csv", sys, final_contacts);
  timeseries.commit();
  tracks.commit();

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const PhaseTimes& t = sys.phase_times();
  const auto final_row = timeseries_row(sys, final_contacts);
  nlohmann::ordered_json j;
  j["sedem_version"] = SEDEM_VERSION;
  j["commit"] = SEDEM_COMMIT;
  j["compiler"] = SEDEM_COMPILER;
  j["scenario"] = scenario.source_file;
  j["particles"] = n;
  j["threads"] = threads;
  j["steps"] = sys.steps();
  j["simulated_time"] = sys.time();
  j["mean_dt"] = sys.steps() > 0 ? sys.time() / static_cast<double>(sys.steps()) : 0.0;
  j["wall_seconds"] = wall;
  j["particle_steps_per_second"] = wall > 0 ? static_cast<double>(sys.steps()) * static_cast<double>(n) / wall : 0.0;
  j["neighbor_builds"] = sys.neighbor_builds();
  j["phase_seconds"] = {{"neighbors", t.neighbors}, {"forces", t.forces}, {"integration", t.integration},
                        {"output", output_seconds}};
  nlohmann::ordered_json fin;
  for (std::size_t k = 0; k < kTimeseriesColumns.size(); ++k) fin[kTimeseriesColumns[k]] = final_row[k];
  j["final"] = fin;
  j["concentration"] = sys.concentration();
  j["viscosity"] = sys.viscosity();
  io::write_file_atomic(dir / "summary.json", j.dump(2) + "\n");
  if (!options.quiet)
    fmt::print(stderr, "sedem: done: {} particles, {} steps, {:.4g} s simulated in {:.1f} s wall ({:.3g} particle-steps/s, "
                       "{} threads); results in {}\n",
               n, sys.steps(), sys.time(), wall, j["particle_steps_per_second"].get<double>(), threads, dir.string());
}

void print_check(const Scenario& s) {
  Rng rng(s.seed);
  std::size_t total = 0;
  double solid_volume = 0, r_ref = 0, r_min = std::numeric_limits<double>::infinity();
  const Material* ref_material = &s.material;
  fmt::print("scenario: {}\n", s.source_file);
  if (s.insertion_mode == "random") {
    for (std::size_t k = 0; k < s.species.size(); ++k) {
      const auto radii = species_radii(s, k, rng);
      double v = 0;
      for (double r : radii) {
        v += (4.0 / 3.0) * units::pi * r * r * r;
        if (r > r_ref) ref_material = &s.species[k].material;
        r_ref = std::max(r_ref, r);
        r_min = std::min(r_min, r);
      }
      fmt::print("  species {} '{}': N = {} ({}), volume fraction {:.4g}\n", k, s.species[k].name, radii.size(),
                 s.species[k].distribution.kind, v / (s.width * s.width * s.height));
      total += radii.size();
      solid_volume += v;
    }
  } else {
    const Particles p = build_particles(s);
    for (std::size_t i = 0; i < p.size(); ++i) {
      solid_volume += (4.0 / 3.0) * units::pi * std::pow(p.radius[i], 3);
      r_ref = std::max(r_ref, p.radius[i]);
      r_min = std::min(r_min, p.radius[i]);
    }
    total = p.size();
    if (!s.species.empty()) ref_material = &s.species.front().material;
    fmt::print("  {} insertion: N = {}\n", s.insertion_mode, total);
  }
  const Material& m = *ref_material;
  const double c_domain = solid_volume / (s.width * s.width * s.height);
  const double c = s.fixed_concentration ? *s.fixed_concentration : c_domain;
  const double mu = s.viscosity_model == "constant" ? s.viscosity
                                                    : physics::krieger_dougherty(s.viscosity, c, s.concentration_cap);
  const double drho = s.buoyancy ? m.density - s.fluid_density : m.density;
  const double v_st = physics::stokes_velocity(r_ref, drho, s.g, s.viscosity);
  const double v_t = physics::stokes_velocity(r_ref, drho, s.g, mu);
  const double t0 = 9 * s.viscosity * s.height / (2 * r_ref * r_ref * drho * s.g);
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
  auto contact_time = [&](double m_eff, double k, double v) {
    return 2.9432 * std::pow(5 * m_eff * v * v / (4 * k), 0.4) / v;
  };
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
  constexpr double kBedRate = 4.5e6, kSuspensionRate = 2.0e7;
  const double ps = steps * static_cast<double>(total);
  fmt::print("  duration {:.4g} s -> about {:.3g} steps, {:.3g} particle-steps\n", s.duration, steps, ps);
  fmt::print("  estimated wall time on 1 thread: {} (suspension, {:.2g} particle-steps/s) to {} (settled bed, {:.2g} "
             "particle-steps/s)\n",
             format_duration(ps / kSuspensionRate), kSuspensionRate, format_duration(ps / kBedRate), kBedRate);
  if (m.dlvo) fmt::print("{}\n", physics::dlvo_report(*m.dlvo));
  // Softening bound (§9): max overlap <= 1 % r needs E* >= (3/4) F_max / (sqrt(R*) (0.01 r)^1.5).
  const double f_max = m.adhesion * r_ref + 10 * drho * (4.0 / 3.0) * units::pi * std::pow(r_ref, 3) * s.g;
  const double e_min = 0.75 * f_max / (std::sqrt(0.5 * r_ref) * std::pow(0.01 * r_ref, 1.5));
  fmt::print("  softening bound: E* >= {:.3g} Pa for overlaps <= 1 % r under adhesion + 10 weights (E* here {:.3g} Pa){}\n",
             e_min, e_eff, e_eff < e_min ? "  WARNING: too soft" : "");
}

}  // namespace sedem::app
