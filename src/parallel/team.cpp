// The team's workers, the chunk claims of a loop (a compare-and-swap on a block's generation and range together, so a
// late member can never take a chunk of the next loop), and the waits: a short busy spin, then a futex sleep.
#include "parallel/team.hpp"

#include "parallel/for_each.hpp"
#include "parallel/wait.hpp"

#include <cstdlib>

namespace sedem::parallel {
namespace {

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

bool Team::claim(int b, std::uint32_t generation, bool front, std::uint32_t& chunk) {
  std::atomic<std::uint64_t>& range = blocks_[b].range;
  std::uint64_t v = range.load(std::memory_order_acquire);
  while (true) {
    if (static_cast<std::uint32_t>(v >> 40) != (generation & 0xffffffu)) return false;
    const auto first = static_cast<std::uint32_t>(v >> 20) & kMaxChunks,
               last = static_cast<std::uint32_t>(v) & kMaxChunks;
    if (first >= last) return false;
    const std::uint64_t taken = front ? v + (std::uint64_t{1} << 20) : v - 1;
    if (range.compare_exchange_weak(v, taken, std::memory_order_acq_rel, std::memory_order_acquire)) {
      chunk = front ? first : last - 1;
      return true;
    }
  }
}

void Team::take_chunks(std::uint32_t generation, int member) {
  std::uint32_t finished = 0, chunk = 0;
  // The loop cannot end before a claimed chunk is done: its function and context stay valid.
  while (claim(member, generation, true, chunk)) {
    function_(context_, chunk, member);
    ++finished;
  }
  for (int k = 1; k < threads_; ++k) {
    const int b = (member + k) % threads_;
    while (claim(b, generation, false, chunk)) {
      function_(context_, chunk, member);
      ++finished;
    }
  }
  if (finished == 0) return;
  const std::uint32_t chunks = chunks_.load(std::memory_order_relaxed);
  if (done_.fetch_add(finished, std::memory_order_acq_rel) + finished == chunks &&
      sleepers_.load(std::memory_order_seq_cst) > 0)
    done_.notify_all();
}

void Team::work(int member, std::uint32_t seen) {
  while (true) {
    seen = wait_until(generation_, sleepers_, [seen](std::uint32_t g) { return g != seen; });
    if (stopping_.load(std::memory_order_acquire)) return;
    take_chunks(seen, member);
  }
}

void Team::run_erased(std::uint32_t chunks, Function function, void* context) {
  if (chunks > kMaxChunks) chunks = kMaxChunks;  // for_each never cuts this many (Chunking: 16 per member)
  const std::uint32_t generation = generation_.load(std::memory_order_relaxed) + 1;
  function_ = function;
  context_ = context;
  chunks_.store(chunks, std::memory_order_relaxed);
  done_.store(0, std::memory_order_relaxed);
  const std::uint64_t tag = static_cast<std::uint64_t>(generation & 0xffffffu) << 40;
  for (int b = 0; b < threads_; ++b) {
    const std::uint64_t first = std::uint64_t{chunks} * b / threads_, last = std::uint64_t{chunks} * (b + 1) / threads_;
    blocks_[b].range.store(tag | first << 20 | last, std::memory_order_release);
  }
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
