// The run loop: stepping, output scheduling, checkpoint timing, stop signals (SIGINT, SIGTERM, SIGHUP), the
// progress line, and the note on faults that says which checkpoint is kept.
#include "app/run_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "app/check.hpp"
#include "app/checkpointing.hpp"
#include "app/contact_network.hpp"
#include "app/fault_monitor.hpp"
#include "app/feed.hpp"
#include "app/outputs.hpp"
#include "app/stages.hpp"
#include "core/error.hpp"
#include "core/memory.hpp"
#include "io/atomic_file.hpp"
#include "io/csv.hpp"
#include "io/h5part.hpp"
#include "io/vtk.hpp"
#include "parallel/team.hpp"
#include "parallel/thread_tuner.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

namespace sedem::app {
namespace fs = std::filesystem;
namespace {

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }

// The first checkpoint of a fresh run comes after this much wall time (or checkpoint_interval if that is shorter),
// so that an early kill leaves something to resume; the others follow every checkpoint_interval.
constexpr double kFirstCheckpointSeconds = 30;

// The next output time after t: `next` advanced by whole intervals (summed, as sedem always scheduled its outputs),
// or, when that would take more than 1000 additions (an interval far below the step), the first multiple
// k * interval > t (k counted), so that no interval, however small against t, can make the schedule spin.
double next_output_time(double next, double t, double interval) {
  for (int i = 0; i < 1000 && next <= t; ++i) next += interval;
  if (next > t) return next;
  const double k = std::floor(t / interval) + 1;
  next = k * interval;
  if (next <= t) next = (k + 1) * interval;
  if (next <= t) next = std::nextafter(t, std::numeric_limits<double>::infinity());
  return next;
}

const char* stopped_by(int sig) { return sig == SIGINT ? "interrupted" : sig == SIGHUP ? "hung up" : "terminated"; }

// The last checkpoint a run has on disk, for the message of a fault.
struct CheckpointRecord {
  bool exists = false;
  double time = 0;
  std::int64_t steps = 0;
  std::string note(const fs::path& dir) const {
    if (!exists)
      return fmt::format(
          ". No checkpoint was written (the first comes after at most {:g} s of wall time): fix the cause "
          "and start again with `sedem run ... --force`",
          kFirstCheckpointSeconds);
    return fmt::format(
        ". The last good checkpoint is kept: {} at t = {:.6g} s (step {}); fix the cause, then continue "
        "it with `sedem resume {}` (a numerical fault recurs unless its cause changed) or start again "
        "with --force",
        (dir / "checkpoint.h5").string(), time, steps, dir.string());
  }
};

// The checksums of the streamed files' first bytes as the checkpoint recorded them, verified before either is
// reopened (so a refused resume renames nothing).
std::pair<std::uint64_t, std::uint64_t> verified_streams(const fs::path& dir, const io::RunProgress* p) {
  if (!p) return {io::kFnvOffset, io::kFnvOffset};
  auto expected = [&](std::uint64_t sum) {
    return p->has_checksums ? std::optional<std::uint64_t>(sum) : std::nullopt;
  };
  const std::uint64_t series =
      io::verify_stream(dir / "timeseries.csv", p->timeseries_bytes, expected(p->timeseries_checksum));
  const std::uint64_t tracks = io::verify_stream(dir / "tracks.csv", p->tracks_bytes, expected(p->tracks_checksum));
  return {series, tracks};
}

// The run loop and its outputs, for a fresh run and for a resumed one.
class RunLoop {
 public:
  RunLoop(const Scenario& scenario, fs::path dir, const RunOptions& options, System system,
          const io::RunProgress* resume_from, Engine engine, CheckpointRecord& record)
      : s_(scenario),
        dir_(std::move(dir)),
        options_(options),
        sys_(std::move(system)),
        record_(record),
        sums_(verified_streams(dir_, resume_from)),
        timeseries_(resume_from ? io::AtomicStream(dir_ / "timeseries.csv", resume_from->timeseries_bytes, sums_.first)
                                : io::AtomicStream(dir_ / "timeseries.csv")),
        tracks_(resume_from ? io::AtomicStream(dir_ / "tracks.csv", resume_from->tracks_bytes, sums_.second)
                            : io::AtomicStream(dir_ / "tracks.csv")),
        pvd_(dir_ / "snapshots.pvd"),
        contacts_pvd_(dir_ / "contacts.pvd"),
        faults_(scenario, sys_),
        series_(scenario, sys_.particles()),
        engine_(engine),
        live_(engine.local ? engine.local : &sys_),
        plan_(s_, resume_from ? *resume_from : io::RunProgress{}),
        feed_(s_, resume_from ? FeedProgress{resume_from->feed_count, resume_from->feed_owed, resume_from->feed_volume}
                              : FeedProgress{}) {
    if (feed_.active() && live_ != &sys_) throw RuntimeError("[feed] in a distributed run");  // run_scenario refuses
    tracked_ = tracked_slots(s_, sys_.particles());
    // Profiles at times already passed were written before the checkpoint.
    while (next_profile_ < s_.profile_times.size() && s_.profile_times[next_profile_] <= sys_.time()) ++next_profile_;
    if (resume_from) {
      progress_ = *resume_from;
      for (std::size_t k = 0; k < progress_.pvd_times.size(); ++k)
        pvd_.add(progress_.pvd_times[k], progress_.pvd_files[k]);
      pvd_.write();
      resume_contacts_pvd();
      if (s_.h5part) resume_h5part();
    } else {
      timeseries_.write(series_.header());
      tracks_.write(tracks_header());
      emit(false);
      if (s_.snapshot_interval <= 0) snapshot(sys_.contact_summary());  // the first snapshot is at t = 0
    }
  }

  // Runs to the scenario's duration. Returns 0 when finished, kInterruptedStatus after SIGINT/SIGTERM/SIGHUP.
  int run() {
    const auto wall_start = std::chrono::steady_clock::now();
    const double wall_before = progress_.wall_seconds;
    auto wall_now = [&] {
      return wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    };
    StopSignalScope signals;  // through the final outputs too (below), and kept once they are complete
    release_free_memory();    // the setup's and the first outputs' temporaries
    System& live = *live_;    // the stepping system (this rank's share in a distributed run)
    const std::size_t n = sys_.particles().size();
    const std::int64_t steps_before = live.steps();
    auto last_progress = std::chrono::steady_clock::now(), last_checkpoint = last_progress;
    std::int64_t last_steps = live.steps();
    int status = 0;
    // A resumed run already has its checkpoint; a fresh one writes its first early.
    double checkpoint_every = record_.exists ? running().checkpoint_interval
                                             : std::min(kFirstCheckpointSeconds, running().checkpoint_interval);
    // The team size by measurement (parallel/thread_tuner.hpp) unless fixed or distributed (a probe would slow all).
    std::optional<parallel::ThreadTuner> tuner;
    if (!options_.fixed_threads && engine_.ranks() == 1 && parallel::threads() > 1) tuner.emplace(parallel::threads());
    struct TeamSize {  // the run's own size again on every way out of the loop (an end, a stop, a fault)
      int size;
      ~TeamSize() { parallel::set_threads(size); }
    } restore{parallel::threads()};
    while (live.time() < s_.duration) {
      while (plan_.next_time() <= live.time()) begin_stage(live);  // a stage at the start (or at a resumed time)
      // Decided before the step, for the time it will reach (time + dt is exactly what step() adds; a stage's start
      // time, when the step would pass it), so that a distributed run agrees on them within the step's own reduction.
      const double stage_at = plan_.next_time();
      const bool stage_step = live.time() + live.dt() >= stage_at && stage_at < s_.duration;
      const double t = stage_step ? stage_at : live.time() + live.dt();
      if (t >= s_.duration) break;  // the last step, after the loop
      auto now = std::chrono::steady_clock::now();
      int flags = stage_step ? kOutputDue : 0;  // the stage's first row
      if (plan_.pending()) flags |= kStageDue;
      if (t >= progress_.next_series || (!tracked_.empty() && t >= progress_.next_track) ||
          (running().snapshot_interval > 0 && t >= progress_.next_snapshot) ||
          (next_profile_ < s_.profile_times.size() && t >= s_.profile_times[next_profile_]))
        flags |= kOutputDue;
      if (std::chrono::duration<double>(now - last_checkpoint).count() >= checkpoint_every) flags |= kCheckpointDue;
      if (stop_signal() != 0) flags |= kStopDue;
      engine_.propose(flags);
      const double before = live.time();
      if (stage_step)
        live.step_to(stage_at);
      else
        live.step();
      check_step(live);
      feed_.after_step(live, live.time() - before);
      flags = engine_.agreed(flags);
      const auto step_began = now;
      now = std::chrono::steady_clock::now();
      if (tuner) {
        const int size = tuner->after_step(live.steps(), std::chrono::duration<double>(now - step_began).count());
        if (size != parallel::threads()) parallel::set_threads(size);  // between steps: the same bits at any size
      }
      if (flags != 0) engine_.sync(sys_);
      const bool stage_begins = stage_step || (flags & kStageDue);
      if (stage_begins) begin_stage(live);
      if (flags & kOutputDue || stage_begins) emit(false, stage_begins);
      if (flags & kStopDue) {
        checkpoint(wall_now());
        fmt::print(stderr, "sedem: {} at t = {:.6g} s (step {}): checkpoint written; continue with `sedem resume {}`\n",
                   stopped_by(stop_signal()), sys_.time(), sys_.steps(), dir_.string());
        status = kInterruptedStatus;
        break;
      }
      if (flags & kCheckpointDue) {
        checkpoint(wall_now());
        last_checkpoint = now;
        checkpoint_every = running().checkpoint_interval;
      }
      // The view of a distributed run is freed until the next output, once every stage has begun (begin_stage).
      if (flags != 0 && plan_.index() >= plan_.count()) engine_.release(sys_);
      const double since = std::chrono::duration<double>(now - last_progress).count();
      if (!options_.quiet && since >= running().progress_interval) {
        const double steps_per_s = static_cast<double>(live.steps() - last_steps) / since;
        const double eta = eta_seconds(live.time(), s_.duration, wall_now());
        fmt::print(stderr,
                   "sedem: t = {:.4g} / {:.4g} s ({:4.1f} %)  dt = {:.3g} s  {:.3g} steps/s  {:.3g} particle-steps/s  "
                   "ETA {}{}{}\n",
                   live.time(), s_.duration, 100 * live.time() / s_.duration, live.dt(), steps_per_s,
                   steps_per_s * static_cast<double>(n), format_duration(eta),
                   tuner && tuner->current() < tuner->most()
                       ? fmt::format("  on {} of {} threads", tuner->current(), tuner->most())
                       : std::string(),
                   live.has_piston() ? fmt::format("  piston z = {:.4g} mm, {} contacts", 1e3 * live.piston().position,
                                                   live.piston().contacts)
                                     : std::string());
        last_progress = now;
        last_steps = live.steps();
      }
    }
    if (tuner) {  // the final step, outputs and summary on the run's own size
      session_thread_seconds_ = tuner->seconds_at();
      parallel::set_threads(tuner->most());
    }
    if (status != 0) return status;
    // The handlers stay through the final outputs: a stop signal now (a scheduler's SIGTERM, a late Ctrl-C) lets
    // them finish, so that the run directory is complete, instead of killing the process half-way through them.
    // The last step ends exactly at the duration. The checkpoint holds the state before it, so `resume --until`
    // continues exactly as an uninterrupted longer run would (with the full step here; the final off-interval row
    // and snapshot are dropped and rewritten), and `resume` of this finished checkpoint, should the final outputs
    // fail (a kill, a full disk), takes the same last step and writes them again. summary.json comes last, so its
    // presence means the run directory is complete. (A checkpoint from before this rule holds t >= duration and
    // has no last step left.)
    engine_.sync(sys_);
    if (live.time() < s_.duration) {
      checkpoint(wall_now());
      live.step_to(s_.duration);
      check_step(live);
      engine_.sync(sys_);
    }
    rank_summary_ = engine_.rank_summary(options_.imbalance);
    finished(*live_, engine_.domain);
    finish(wall_now(), sys_.steps() - steps_before, wall_now() - wall_before);
    if (stop_signal() != 0)
      fmt::print(stderr, "sedem: {} during the final outputs: they were completed, and the run is finished\n",
                 stopped_by(stop_signal()));
    signals.keep();
    return 0;
  }

 private:
  void snapshot(const ContactSummary& c) {
    const std::int64_t index = progress_.snapshot_index++;
    const std::string name = fmt::format("snapshots/snapshot_{:06d}.vtp", index);
    std::optional<ContactNetwork> net;
    if (s_.contact_network) net = contact_network(sys_, s_.height);
    const SnapshotData data = snapshot_data(s_, sys_, c, net ? std::move(net->stress) : std::vector<double>{});
    io::write_vtp(dir_ / name, sys_.particles(), data.arrays, data.field);
    if (s_.h5part) write_h5part_snapshot(dir_ / h5part_step_file(index), index, sys_, data);
    if (net) {
      const io::FieldData field{sys_.time(), {{"wall_names", wall_names()}}};
      write_contacts(dir_ / contacts_file(index), sys_, net->contacts, field);
      io::write_vtp(dir_ / walls_file(index), net->walls, field);
      contacts_pvd_.add(sys_.time(), contacts_file(index), 0);
      contacts_pvd_.add(sys_.time(), walls_file(index), 1);
      contacts_pvd_.write();
    }
    pvd_.add(sys_.time(), name);
    progress_.pvd_times.push_back(sys_.time());
    progress_.pvd_files.push_back(name);
    pvd_.write();
  }

  static std::string h5part_step_file(std::int64_t index) { return fmt::format("snapshots/step_{:06d}.h5part", index); }

  // snapshots.h5part (with [output] h5part): each snapshot is written as a step file of its own, atomically; at the
  // end of the run they are copied into the series, written atomically too, and removed. So the series is never
  // half-written, and a resumed run rewrites the steps after its checkpoint as it rewrites their .vtp files (never
  // listing a step twice). A resumed run whose step files were already gathered (`resume --until` of a finished
  // run) takes the steps before its checkpoint back out of snapshots.h5part first.
  void resume_h5part() const {
    for (std::int64_t k = 0; k < progress_.snapshot_index; ++k) {
      const fs::path step = dir_ / h5part_step_file(k);
      if (fs::exists(step) || io::extract_h5part_step(dir_ / "snapshots.h5part", k, step)) continue;
      throw RuntimeError(fmt::format(
          "cannot continue the H5Part series: snapshot {} is neither in {} nor in {} (was [output] h5part off when "
          "it was written?)",
          k, step.string(), (dir_ / "snapshots.h5part").string()));
    }
  }

  void write_h5part_series() const {
    std::vector<fs::path> steps;
    for (std::int64_t k = 0; k < progress_.snapshot_index; ++k) steps.push_back(dir_ / h5part_step_file(k));
    io::write_h5part_series(dir_ / "snapshots.h5part", steps, species_names(s_));
    std::error_code ec;
    for (const fs::path& step : steps) fs::remove(step, ec);
    // Steps of an earlier session beyond this run's end (a resume with a shorter --until) are no longer part of it.
    for (std::int64_t k = progress_.snapshot_index; fs::remove(dir_ / h5part_step_file(k), ec); ++k) {
    }
  }

  static std::string contacts_file(std::int64_t index) { return fmt::format("snapshots/contacts_{:06d}.vtp", index); }
  static std::string walls_file(std::int64_t index) { return fmt::format("snapshots/walls_{:06d}.vtp", index); }
  static std::vector<std::string> wall_names() {
    std::vector<std::string> names;
    for (int w = 0; w < kWallCount; ++w) names.emplace_back(wall_name(w));
    return names;
  }

  // contacts.pvd of a resumed run: the contact files of the snapshots so far (by their number), those that exist
  // (a run resumed from an older sedem, or with the option off until then, has none for its earlier snapshots).
  void resume_contacts_pvd() {
    for (std::size_t k = 0; k < progress_.pvd_files.size(); ++k) {
      const std::string& file = progress_.pvd_files[k];
      const auto digits = file.find_last_of('_');
      if (digits == std::string::npos) continue;
      const std::int64_t index = std::strtoll(file.c_str() + digits + 1, nullptr, 10);
      if (!fs::exists(dir_ / contacts_file(index)) || !fs::exists(dir_ / walls_file(index))) continue;
      contacts_pvd_.add(progress_.pvd_times[k], contacts_file(index), 0);
      contacts_pvd_.add(progress_.pvd_times[k], walls_file(index), 1);
    }
    if (s_.contact_network) contacts_pvd_.write();
  }

  // The stage scenario running (intervals, the outlet pressure): the base scenario without stages.
  const Scenario& running() const { return plan_.current(); }

  // The next stage, on the stepping System and rank 0's copy (which reads its particles: kept until the last one).
  void begin_stage(System& live) {
    const std::string line = plan_.begin_next(live, live_ == &sys_ ? nullptr : &sys_);
    if (!options_.quiet) fmt::print(stderr, "sedem: {}\n", line);
  }

  // stage_row: a stage began at this time; its first row is written whatever the schedule.
  void emit(bool final, bool stage_row = false) {
    const auto t0 = std::chrono::steady_clock::now();
    const double t = sys_.time();
    const bool series_due = ((final || stage_row) && t > progress_.last_series_time) || t >= progress_.next_series;
    // At the end, a snapshot unless the last one is already of this time (a scheduled snapshot at the final step, or
    // a resumed finished checkpoint, would otherwise be listed twice in snapshots.pvd at one time).
    const bool has_snapshot_now = !progress_.pvd_times.empty() && progress_.pvd_times.back() == t;
    const bool snapshot_due =
        (final && !has_snapshot_now) || (running().snapshot_interval > 0 && t >= progress_.next_snapshot);
    const bool profile_now = final || profile_due();
    if (series_due || snapshot_due || profile_now) {
      const ContactSummary c = sys_.contact_summary();
      faults_.check(sys_, c);
      if (profile_now) {
        write_profile(dir_, s_, sys_, c);
        while (next_profile_ < s_.profile_times.size() && s_.profile_times[next_profile_] <= t) ++next_profile_;
      }
      if (series_due) {
        timeseries_.write(io::csv_row(series_.values(running(), sys_, c, plan_.index(), feed_.progress().volume)));
        progress_.last_series_time = t;
        if (plan_.test_condition(sys_, c) && !options_.quiet)
          fmt::print(stderr,
                     "sedem: t = {:.6g} s: the condition of the next stage holds; it begins after the next "
                     "step\n",
                     t);
        progress_.next_series = next_output_time(progress_.next_series, t, running().timeseries_interval);
      }
      if (snapshot_due) {
        snapshot(c);
        if (running().snapshot_interval > 0)
          progress_.next_snapshot = next_output_time(progress_.next_snapshot, t, running().snapshot_interval);
      }
    }
    // At the end also when the track time, accumulated interval by interval, lands a rounding error after it (a
    // duration on the interval): a row written at this time already would have moved next_track a whole interval on.
    const bool track_due =
        t >= progress_.next_track || (final && t >= progress_.next_track - 1e-9 * running().track_interval);
    if (!tracked_.empty() && track_due) {
      const Particles& p = sys_.particles();
      for (std::size_t i : tracked_) tracks_.write(track_row(t, p, i));
      progress_.next_track = next_output_time(progress_.next_track, t, running().track_interval);
    }
    progress_.output_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  // Never from a non-finite state: the fault is raised instead, and the previous checkpoint stays.
  void checkpoint(double wall_seconds) {
    check_finite(sys_);
    before_checkpoint(*live_, engine_.domain);
    timeseries_.sync();
    tracks_.sync();
    progress_.timeseries_bytes = timeseries_.size();
    progress_.tracks_bytes = tracks_.size();
    progress_.has_checksums = true;
    progress_.timeseries_checksum = timeseries_.checksum();
    progress_.tracks_checksum = tracks_.checksum();
    progress_.wall_seconds = wall_seconds;
    plan_.save(progress_);
    progress_.feed_count = feed_.progress().fed;
    progress_.feed_owed = feed_.progress().owed;
    progress_.feed_volume = feed_.progress().volume;
    progress_.settling_reference = sys_.reference_settling_velocity();
    write_checkpoint(dir_, s_, progress_, sys_);
    record_ = {true, sys_.time(), sys_.steps()};
  }

  // wall: of the whole run, resumed sessions included; the throughput is that of this session.
  void finish(double wall, std::int64_t session_steps, double session_wall) {
    emit(true);
    if (s_.h5part) write_h5part_series();
    const ContactSummary final_contacts = sys_.contact_summary();
    write_particles_csv(dir_ / "particles_final.csv", sys_, final_contacts);
    timeseries_.commit();
    tracks_.commit();
    const std::size_t n = sys_.particles().size();
    const double rate = write_summary(
        dir_, s_, sys_, live_->phase_times(),
        {wall, session_steps, session_wall, progress_.output_seconds, session_thread_seconds_}, series_,
        series_.values(running(), sys_, final_contacts, plan_.index(), feed_.progress().volume), rank_summary_);
    const int ranks = engine_.ranks();
    if (!options_.quiet)
      fmt::print(stderr,
                 "sedem: done: {} particles, {} steps, {:.4g} s simulated in {:.1f} s wall ({:.3g} particle-steps/s, "
                 "{}); results in {}\n",
                 n, sys_.steps(), sys_.time(), wall, rate,
                 engine_.on_threads ? fmt::format("{} ranks on threads", ranks)
                 : ranks > 1        ? fmt::format("{} ranks x {} threads", ranks, parallel::threads())
                                    : fmt::format("{} threads", parallel::threads()),
                 dir_.string());
  }

  bool profile_due() const {
    return next_profile_ < s_.profile_times.size() && sys_.time() >= s_.profile_times[next_profile_];
  }

  Scenario s_;
  fs::path dir_;
  RunOptions options_;
  System sys_;
  CheckpointRecord& record_;
  std::pair<std::uint64_t, std::uint64_t> sums_;  // of the streamed files' resumed bytes
  io::AtomicStream timeseries_, tracks_;
  io::PvdSeries pvd_, contacts_pvd_;  // the particles; the contact network and the planes (parts 0 and 1)
  FaultMonitor faults_;
  io::RunProgress progress_;
  std::vector<std::size_t> tracked_;
  TimeSeriesColumns series_;
  Engine engine_;
  System* live_;
  StagePlan plan_;
  Feed feed_;
  nlohmann::ordered_json rank_summary_;           // summary.json's block on the ranks of a distributed run
  std::map<int, double> session_thread_seconds_;  // wall time at each team size the tuner chose (empty: none)
  std::size_t next_profile_ = 0;
};

}  // namespace

double eta_seconds(double t, double duration, double wall_so_far) {
  if (!(t > 0)) return std::numeric_limits<double>::infinity();
  return std::max(0.0, duration - t) * wall_so_far / t;
}

StopSignals catch_stop_signals() {
  g_stop_signal = 0;
  const SignalHandler old_int = std::signal(SIGINT, on_stop_signal);
  const SignalHandler old_term = std::signal(SIGTERM, on_stop_signal);
  const SignalHandler old_hup = std::signal(SIGHUP, on_stop_signal);
  return {old_int, old_term, old_hup};
}

int stop_signal() { return g_stop_signal; }

void release_stop_signals(const StopSignals& previous) {
  std::signal(SIGINT, previous.old_int);
  std::signal(SIGTERM, previous.old_term);
  std::signal(SIGHUP, previous.old_hup);
}

int run_loop(const Scenario& scenario, const fs::path& dir, const RunOptions& options, System system,
             const io::RunProgress* resume_from, const Engine& engine) {
  CheckpointRecord record{resume_from != nullptr, system.time(), system.steps()};
  try {
    RunLoop loop(scenario, dir, options, std::move(system), resume_from, engine, record);
    return loop.run();
  } catch (const RemoteFault& e) {
    throw RemoteFault(e.base, record.note(dir));
  } catch (const RuntimeError& e) {
    throw RuntimeError(std::string(e.what()) + record.note(dir));
  }
}

}  // namespace sedem::app
