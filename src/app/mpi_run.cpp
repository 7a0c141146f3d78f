// Every `#if SEDEM_HAVE_MPI` of the app layer: MPI start-up and the world, the Engine's collectives, the loop of
// ranks other than 0 (`follow`), and run_system's choice between a distributed and a serial run.
#include "app/mpi_run.hpp"

#include "app/fault_monitor.hpp"
#include "app/run_loop.hpp"
#include "app/stages.hpp"
#if SEDEM_HAVE_MPI
#include <mpi.h>

#include "parallel/mpi/domain.hpp"
#endif

namespace sedem::app {
namespace fs = std::filesystem;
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

#if SEDEM_HAVE_MPI
// A rank other than 0 of a distributed run: the same steps and collectives as rank 0's RunLoop, without outputs.
int follow(const Scenario& s, System& local, parallel::MpiDomain& domain, const io::RunProgress* resume_from) {
  const StopSignalScope signals;  // through the last step too (below)
  StagePlan plan(s, resume_from ? *resume_from : io::RunProgress{});
  int status = 0;
  while (local.time() < s.duration) {
    while (plan.next_time() <= local.time()) plan.begin_next(local, nullptr);
    const double stage_at = plan.next_time();
    const bool stage_step = local.time() + local.dt() >= stage_at && stage_at < s.duration;
    if (!stage_step && local.time() + local.dt() >= s.duration) break;  // the last step, after the loop
    domain.set_control(stop_signal() != 0 ? kStopDue : 0);
    if (stage_step)
      local.step_to(stage_at);
    else
      local.step();
    check_step(local);
    const int flags = domain.control();
    if (flags != 0) domain.gather(local.live_state());
    if (stage_step || (flags & kStageDue)) plan.begin_next(local, nullptr);
    if (flags & kStopDue) {
      status = kInterruptedStatus;
      break;
    }
  }
  if (status != 0) return status;
  // The handlers stay through the last step and rank 0's final outputs, as on rank 0 (run_loop.cpp).
  domain.gather(local.live_state());
  if (local.time() < s.duration) {  // rank 0 checkpoints the state before it, then all take it
    local.step_to(s.duration);
    check_step(local);
    domain.gather(local.live_state());
  }
  domain.stats(local.live_state(), local.phase_times());
  return 0;
}
#endif

}  // namespace

int run_processes(int argc, char** argv, CommandLine command_line) {
#if SEDEM_HAVE_MPI
  // MPI only under mpirun: a plain `sedem` stays a serial program (no MPI start-up).
  if (parallel::launched_with_mpi()) {
    int provided = 0, rank = 0, ranks = 1;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);  // OpenMP threads never call MPI
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    const int rc = command_line(argc, argv, rank, ranks);
    // A failure on one rank may leave the others in a collective: end them all with its status.
    if (ranks > 1 && rc != 0 && rc != kInterruptedStatus) MPI_Abort(MPI_COMM_WORLD, rc);
    MPI_Finalize();
    return rc;
  }
#endif
  return command_line(argc, argv, 0, 1);
}

bool distributed() { return world().second > 1; }

bool is_root() { return world().first == 0; }

void Engine::propose(int flags) const {
#if SEDEM_HAVE_MPI
  if (domain) domain->set_control(flags);
#endif
  (void)flags;
}

int Engine::agreed(int flags) const {
#if SEDEM_HAVE_MPI
  if (domain) return domain->control();
#endif
  return flags;
}

void Engine::sync(System& view) const {
#if SEDEM_HAVE_MPI
  if (domain)
    if (const SystemState* state = domain->gather(local->live_state())) {
      view.restore(*state);
      view.take_fluid_column(*local);  // the column's slabs are not part of the state: they are the last step's
    }
#else
  (void)view;
#endif
}

int Engine::ranks() const {
#if SEDEM_HAVE_MPI
  if (domain) return domain->size();
#endif
  return 1;
}

nlohmann::ordered_json Engine::rank_summary(double imbalance) const {
  nlohmann::ordered_json summary;
#if SEDEM_HAVE_MPI
  if (domain) {
    const parallel::DomainStats ranks = domain->stats(local->live_state(), local->phase_times());
    summary = {
        {"ranks", domain->size()},
        {"particles_per_rank_min", ranks.min_owned},
        {"particles_per_rank_max", ranks.max_owned},
        {"ghosts_per_rank_max", ranks.max_ghosts},
        {"phase_seconds_max",
         {{"neighbors", ranks.phase_max[0]}, {"forces", ranks.phase_max[1]}, {"integration", ranks.phase_max[2]}}},
        {"decompositions", ranks.rebalances},
        {"migrations", ranks.migrated},
        {"imbalance_threshold", imbalance}};
  }
#else
  (void)imbalance;
#endif
  return summary;
}

int run_system(const Scenario& scenario, const fs::path& dir, const RunOptions& options, System full,
               const io::RunProgress* resume_from) {
#if SEDEM_HAVE_MPI
  if (distributed()) {
    parallel::MpiDomain domain(MPI_COMM_WORLD, options.imbalance);
    if (domain.rank() == 0) {
      System view = full;  // rank 0 writes the outputs from this copy, refreshed by gathers
      full.attach(domain);
      return run_loop(scenario, dir, options, std::move(view), resume_from, Engine{&full, &domain});
    }
    full.attach(domain);
    return follow(scenario, full, domain, resume_from);
  }
#endif
  return run_loop(scenario, dir, options, std::move(full), resume_from, Engine{});
}

}  // namespace sedem::app
