// A persistent team of threads for the particle loops. A loop is cut into chunks, and each member has a home share of
// them, the same contiguous block in every loop: member m starts on the m-th block, so the particles of one block stay
// in one core's cache from loop to loop and step to step. A member that finishes its block takes the chunks left in
// the others' (from their ends), so one that is late (its core busy with other work) costs nothing. Members wait for
// the next loop by spinning briefly, then sleeping. The calling thread is member 0.
#pragma once
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

namespace sedem::parallel {

class Team {
 public:
  static constexpr int kMaxThreads = 256;

  // The team of this process (created on first use).
  static Team& instance();
  ~Team();

  // Members of the team, the calling thread included (1 to kMaxThreads). Not to be called while a loop runs.
  void set_threads(int threads);
  int threads() const { return threads_; }

  // Calls job(chunk, member) once for every chunk in [0, chunks), spread over the members, and returns when all
  // chunks are done. Chunks must be independent of each other.
  template <class Job>
  void run(std::uint32_t chunks, Job&& job) {
    if (threads_ <= 1 || chunks <= 1) {
      for (std::uint32_t c = 0; c < chunks; ++c) job(c, 0);
      return;
    }
    run_erased(
        chunks, [](void* ctx, std::uint32_t chunk, int member) { (*static_cast<Job*>(ctx))(chunk, member); }, &job);
  }

 private:
  Team();
  using Function = void (*)(void*, std::uint32_t, int);
  void run_erased(std::uint32_t chunks, Function function, void* context);
  // Claims and runs chunks of the loop of generation `generation` until none is left: its own block's from the front,
  // then the other blocks' from the back.
  void take_chunks(std::uint32_t generation, int member);
  // Claims one chunk of block b (from the front or the back); false when the block is empty or of another loop.
  bool claim(int b, std::uint32_t generation, bool front, std::uint32_t& chunk);
  void work(int member, std::uint32_t seen);
  void stop();

  int threads_ = 0;
  std::vector<std::thread> workers_;
  Function function_ = nullptr;
  void* context_ = nullptr;
  // Block b of a loop: the chunks [first, last) not yet claimed, in one word with the loop's generation, so that a
  // late member can never take a chunk of the next loop; one cache line per block.
  struct alignas(64) Block {
    std::atomic<std::uint64_t> range{0};  // generation << 40 | first << 20 | last
  };
  static constexpr std::uint32_t kMaxChunks = (1u << 20) - 1;
  Block blocks_[kMaxThreads];
  std::atomic<std::uint32_t> generation_{0};  // what waiting members watch: bumped for each loop and to stop
  std::atomic<std::uint32_t> chunks_{0};      // chunks of the current loop
  std::atomic<std::uint32_t> done_{0};        // chunks finished in the current loop
  std::atomic<int> sleepers_{0};              // threads blocked in a wait (a notify is needed)
  std::atomic<bool> stopping_{false};
};

// The team's size: what parallel::for_each and max_reduce use. Default: OMP_NUM_THREADS if set, else the cores.
void set_threads(int threads);
int threads();

}  // namespace sedem::parallel
