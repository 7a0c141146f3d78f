// The team's workers, the chunk claims of a loop (a compare-and-swap on generation and chunk together, so a late
// member can never take a chunk of the next loop), and the waits: a short busy spin, yields, then a futex sleep.
#include "parallel/team.hpp"

#include "parallel/for_each.hpp"

#include <chrono>
#include <cstdlib>

namespace sedem::parallel {
namespace {

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Waits until `done(value)` holds: spins with pauses for up to 50 us (the gap between two loops of a step is shorter),
// then sleeps on `value` (counted in `sleepers`, so that whoever changes it knows to notify). No yield: with other
// work on the machine, a yield hands the core to it for a whole time slice, while a sleeper is woken at once.
template <class T, class Done>
T wait_until(const std::atomic<T>& value, std::atomic<int>& sleepers, Done done) {
  T now = value.load(std::memory_order_acquire);
  if (done(now)) return now;
  const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(50);
  for (int i = 1;; ++i) {
    cpu_relax();
    now = value.load(std::memory_order_acquire);
    if (done(now)) return now;
    if (i % 64 == 0 && std::chrono::steady_clock::now() >= until) break;
  }
  sleepers.fetch_add(1, std::memory_order_seq_cst);
  while (!done(now = value.load(std::memory_order_seq_cst))) value.wait(now, std::memory_order_seq_cst);
  sleepers.fetch_sub(1, std::memory_order_relaxed);
  return now;
}

int default_threads() {
  if (const char* env = std::getenv("OMP_NUM_THREADS")) {
    const int n = std::atoi(env);
    if (n > 0) return n;
  }
  const unsigned cores = std::thread::hardware_concurrency();
  return cores > 0 ? static_cast<int>(cores) : 1;
}

}  // namespace

Team& Team::instance() {
  static Team team;
  return team;
}

Team::Team() { set_threads(default_threads()); }

Team::~Team() { stop(); }

void Team::stop() {
  if (workers_.empty()) return;
  stopping_.store(true, std::memory_order_seq_cst);
  generation_.fetch_add(1, std::memory_order_seq_cst);
  generation_.notify_all();
  for (std::thread& t : workers_) t.join();
  workers_.clear();
  stopping_.store(false, std::memory_order_seq_cst);
}

void Team::set_threads(int threads) {
  threads = threads < 1 ? 1 : (threads > kMaxThreads ? kMaxThreads : threads);
  if (threads == threads_) return;
  stop();
  threads_ = threads;
  // Each worker waits for the loops after this generation (read here: a worker may start after the next change).
  const std::uint32_t now = generation_.load(std::memory_order_acquire);
  for (int m = 1; m < threads_; ++m) workers_.emplace_back([this, m, now] { work(m, now); });
}

void Team::take_chunks(std::uint32_t generation, int member) {
  std::uint64_t v = next_.load(std::memory_order_acquire);
  while (true) {
    const std::uint64_t limit = limit_.load(std::memory_order_acquire);
    // Both words must name this loop: a late member sees the next loop's and takes nothing.
    if (static_cast<std::uint32_t>(v >> 32) != generation || static_cast<std::uint32_t>(limit >> 32) != generation)
      return;
    const auto chunks = static_cast<std::uint32_t>(limit);
    if (static_cast<std::uint32_t>(v) >= chunks) return;
    if (!next_.compare_exchange_weak(v, v + 1, std::memory_order_acq_rel, std::memory_order_acquire)) continue;
    // The loop cannot end before this chunk is done: its function and context stay valid.
    function_(context_, static_cast<std::uint32_t>(v), member);
    if (done_.fetch_add(1, std::memory_order_acq_rel) + 1 == chunks && sleepers_.load(std::memory_order_seq_cst) > 0)
      done_.notify_all();
    v = next_.load(std::memory_order_acquire);
  }
}

void Team::work(int member, std::uint32_t seen) {
  while (true) {
    seen = wait_until(generation_, sleepers_, [seen](std::uint32_t g) { return g != seen; });
    if (stopping_.load(std::memory_order_acquire)) return;
    take_chunks(seen, member);
  }
}

void Team::run_erased(std::uint32_t chunks, Function function, void* context) {
  const std::uint32_t generation = generation_.load(std::memory_order_relaxed) + 1;
  function_ = function;
  context_ = context;
  done_.store(0, std::memory_order_relaxed);
  limit_.store(static_cast<std::uint64_t>(generation) << 32 | chunks, std::memory_order_release);
  next_.store(static_cast<std::uint64_t>(generation) << 32, std::memory_order_release);
  generation_.store(generation, std::memory_order_seq_cst);
  if (sleepers_.load(std::memory_order_seq_cst) > 0) generation_.notify_all();
  take_chunks(generation, 0);
  wait_until(done_, sleepers_, [chunks](std::uint32_t d) { return d == chunks; });
}

void set_threads(int threads) { Team::instance().set_threads(threads); }

namespace {
// SEDEM_SERIAL_BELOW overrides the default (for tests of the parallel paths on small systems).
std::size_t initial_serial_below() {
  if (const char* env = std::getenv("SEDEM_SERIAL_BELOW")) {
    char* end = nullptr;
    const unsigned long long n = std::strtoull(env, &end, 10);
    if (end != env && *end == '\0') return static_cast<std::size_t>(n);
  }
  return kDefaultSerialBelow;
}
std::atomic<std::size_t> serial_below_threshold{initial_serial_below()};
}  // namespace
std::size_t serial_below() { return serial_below_threshold.load(std::memory_order_relaxed); }
void set_serial_below(std::size_t n) { serial_below_threshold.store(n, std::memory_order_relaxed); }
int threads() { return Team::instance().threads(); }

}  // namespace sedem::parallel
