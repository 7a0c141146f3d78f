// The app's layer of runs over ranks: MPI start-up and the world (every `#if SEDEM_HAVE_MPI` of the app), the
// Engine's collectives, the loop of ranks other than 0 (`follow`), the ranks as threads of this process
// (`run_thread_ranks`) and run_system's choice between them and a serial run.
#include "app/ranks_run.hpp"

#include <exception>
#include <optional>
#include <thread>

#include "app/fault_monitor.hpp"
#include "app/run_loop.hpp"
#include "app/stages.hpp"
#include "core/memory.hpp"
#include "parallel/ranks/domain.hpp"
#include "parallel/ranks/thread_comm.hpp"
#include "parallel/team.hpp"
#if SEDEM_HAVE_MPI
#include <mpi.h>

#include "parallel/ranks/mpi_comm.hpp"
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

// A rank other than 0 of a distributed run: the same steps and collectives as rank 0's RunLoop, without outputs.
// An MPI process catches the stop signals itself; a rank on a thread leaves them to rank 0's loop, which proposes a
// stop for all.
int follow(const Scenario& s, System& local, parallel::RankDomain& domain, const io::RunProgress* resume_from,
           bool own_signals) {
  std::optional<StopSignalScope> signals;  // through the last step too (below)
  if (own_signals) signals.emplace();
  StagePlan plan(s, resume_from ? *resume_from : io::RunProgress{});
  int status = 0;
  while (local.time() < s.duration) {
    while (plan.next_time() <= local.time()) plan.begin_next(local, nullptr);
    const double stage_at = plan.next_time();
    const bool stage_step = local.time() + local.dt() >= stage_at && stage_at < s.duration;
    if (!stage_step && local.time() + local.dt() >= s.duration) break;  // the last step, after the loop
    domain.set_control(own_signals && stop_signal() != 0 ? kStopDue : 0);
    if (stage_step)
      local.step_to(stage_at);
    else
      local.step();
    check_step(local);
    const int flags = domain.control();
    if (flags != 0) domain.gather(local.live_state());
    if (stage_step || (flags & kStageDue)) plan.begin_next(local, nullptr);
    if (flags & (kStopDue | kCheckpointDue)) before_checkpoint(local, &domain);  // rank 0 writes one
    if (flags & kStopDue) {
      status = kInterruptedStatus;
      break;
    }
  }
  if (status != 0) return status;
  // The handlers stay through the last step and rank 0's final outputs, as on rank 0 (run_loop.cpp).
  domain.gather(local.live_state());
  if (local.time() < s.duration) {  // rank 0 checkpoints the state before it, then all take it
    before_checkpoint(local, &domain);
    local.step_to(s.duration);
    check_step(local);
    domain.gather(local.live_state());
  }
  domain.stats(local.live_state(), local.phase_times());
  finished(local, &domain);
  if (signals) signals->keep();  // as rank 0's finished run (run_loop.hpp)
  return 0;
}

// The ranks as threads: rank 0 on this thread (outputs, as under MPI), rank r > 0 on a thread of its own, each
// stepping on one thread. Each rank's thread builds its share from the whole state (read, never copied whole) in
// memory its thread allocates, so that no two ranks write within the same pages; rank 0's view for the outputs then
// takes the whole state over. The first error of any rank ends them all (the others leave their collectives with
// RanksAborted) and is thrown here.
int run_thread_ranks(const Scenario& scenario, const fs::path& dir, const RunOptions& options, System full,
                     const io::RunProgress* resume_from) {
  const int ranks = options.ranks;
  parallel::set_threads(1);  // the process's team: each rank's loops run on the rank's own thread
  full.release_buffers();    // copied below, without the buffers the next step sizes anew
  // The whole state, read by every rank's attach (no rank copies it), then rank 0's view of it for the outputs.
  State whole = full.take_state();
  parallel::ThreadBoard board(ranks);
  std::vector<std::exception_ptr> errors(ranks);
  std::vector<int> status(ranks, 0);
  auto as_rank = [&](int r, auto&& body) {
    try {
      status[r] = body();
    } catch (const parallel::RanksAborted&) {  // another rank's error is the one to report
    } catch (...) {
      errors[r] = std::current_exception();
      board.abort();
    }
  };
  std::vector<std::thread> threads;
  try {
    for (int r = 1; r < ranks; ++r)
      threads.emplace_back([&, r] {
        as_rank(r, [&] {
          parallel::ThreadComm comm(board, r);
          System local = full;  // all but the state: the share comes from `whole`
          comm.barrier();       // every rank has its copy: rank 0 may attach `full`
          parallel::RankDomain domain(comm, options.imbalance);
          local.attach(domain, &whole);
          comm.barrier();  // done with `whole`
          return follow(scenario, local, domain, resume_from, false);
        });
      });
  } catch (...) {  // no thread for a rank: the ranks started leave their first barrier
    board.abort();
    for (std::thread& t : threads) t.join();
    throw;
  }
  as_rank(0, [&] {
    parallel::ThreadComm comm(board, 0);
    System view = full;  // rank 0 writes the outputs from this one, refreshed by gathers
    comm.barrier();
    parallel::RankDomain domain(comm, options.imbalance);
    full.attach(domain, &whole);
    comm.barrier();
    view.put_state(std::move(whole));
    return run_loop(scenario, dir, options, std::move(view), resume_from, Engine{&full, &domain, true});
  });
  for (std::thread& t : threads) t.join();
  // The first error in rank order, except that a rank's own fault goes before rank 0's word of a fault elsewhere
  // (RemoteFault), and takes its note (the checkpoint kept).
  std::string note;
  for (int r = 0; r < ranks; ++r) {
    if (!errors[r]) continue;
    try {
      std::rethrow_exception(errors[r]);
    } catch (const RemoteFault& remote) {
      if (r == 0) note = remote.note;
    } catch (const RuntimeError& e) {
      throw RuntimeError(std::string(e.what()) + (r == 0 ? "" : note));
    }
    // anything else leaves this loop as it is
  }
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
  return status[0];
}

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

int mpi_ranks() { return world().second; }

void Engine::propose(int flags) const {
  if (domain) domain->set_control(flags);
}

int Engine::agreed(int flags) const { return domain ? domain->control() : flags; }

void Engine::sync(System& view) const {
  if (domain) {
    view.gather_from(*local);
    view.take_fluid_column(*local);  // the column's slabs are not part of the state: they are the last step's
  }
}

void before_checkpoint(System& live, parallel::RankDomain* domain) {
  live.release_buffers();
  if (domain) domain->barrier();  // every rank's released, so that the trim below finds them free
  release_free_memory();
}

void finished(System& live, parallel::RankDomain* domain) {
  if (domain) live.release_state();  // the share: rank 0's view holds the whole state now
  before_checkpoint(live, domain);   // and the buffers, on every rank before rank 0's final outputs
}

void Engine::release(System& view) const {
  if (domain) {
    view.release_gathered();
    release_free_memory();
  }
}

int Engine::ranks() const { return domain ? domain->size() : 1; }

nlohmann::ordered_json Engine::rank_summary(double imbalance) const {
  nlohmann::ordered_json summary;
  if (domain) {
    const parallel::DomainStats ranks = domain->stats(local->live_state(), local->phase_times());
    summary = {
        {"ranks", domain->size()},
        {"over", on_threads ? "threads" : "MPI processes"},
        {"particles_per_rank_min", ranks.min_owned},
        {"particles_per_rank_max", ranks.max_owned},
        {"ghosts_per_rank_max", ranks.max_ghosts},
        {"phase_seconds_max",
         {{"neighbors", ranks.phase_max[0]}, {"forces", ranks.phase_max[1]}, {"integration", ranks.phase_max[2]}}},
        {"decompositions", ranks.rebalances},
        {"migrations", ranks.migrated},
        {"imbalance_threshold", imbalance}};
  }
  return summary;
}

int run_system(const Scenario& scenario, const fs::path& dir, const RunOptions& options, System full,
               const io::RunProgress* resume_from) {
#if SEDEM_HAVE_MPI
  if (distributed()) {
    parallel::MpiComm comm(MPI_COMM_WORLD);
    parallel::RankDomain domain(comm, options.imbalance);
    if (domain.rank() == 0) {
      System view = full;  // rank 0 writes the outputs from this copy, refreshed by gathers
      full.attach(domain);
      return run_loop(scenario, dir, options, std::move(view), resume_from, Engine{&full, &domain});
    }
    full.attach(domain);
    return follow(scenario, full, domain, resume_from, true);
  }
#endif
  RunOptions chosen = options;
  if (chosen.ranks == 0)
    chosen.ranks = ranks_for(full.particles().size(), options.threads > 0 ? options.threads : parallel::threads(),
                             scenario.feed_rate > 0 || scenario.feed_filtration);
  if (chosen.ranks > 1) return run_thread_ranks(scenario, dir, chosen, std::move(full), resume_from);
  return run_loop(scenario, dir, options, std::move(full), resume_from, Engine{});
}

}  // namespace sedem::app
