// The ranks as threads of one process (`sedem run --ranks N`): each rank's thread allocates its own System, so no two
// ranks write within the same pages, and what they exchange passes through a Board they share. On machines that
// charge the threads of one process for working within the same memory (README, Performance) this steps like MPI
// processes, without MPI. The results are those of MPI ranks: bitwise the serial run.
#pragma once
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "parallel/ranks/comm.hpp"

namespace sedem::parallel {

// What the ranks of one process share: one slot per rank that only its rank writes, with the rank's count of
// barriers passed (the barrier: each rank counts itself in, then waits for every other rank's count).
class ThreadBoard {
 public:
  explicit ThreadBoard(int size);
  int size() const { return size_; }
  // Returns once every rank has called it (the same number of times); throws RanksAborted after abort().
  void wait(int rank);
  // A rank failed: every later wait, and every wait for a rank that has not entered it, throws RanksAborted, so that
  // no rank waits for it for ever (a barrier that all ranks entered before is still passed).
  void abort();

  struct alignas(64) Slot {
    std::atomic<std::uint64_t> barriers{0};  // barriers this rank has entered
    // Published by value, alternately in the two buffers (a rank rewrites one only after the next collective's
    // barrier, which every reader of the one before has passed): the maxima and sums, the per-step exchange.
    std::vector<char> copy[2];
    // Published by pointer, valid until the collective's closing barrier: gathers and the exchanges at list builds.
    const void* data = nullptr;
    std::size_t count = 0;
  };
  std::vector<Slot> slots;

 private:
  static constexpr std::uint64_t kAborted = std::uint64_t{1} << 62;  // a flag added to every count by abort()
  static constexpr std::uint64_t kCount = kAborted - 1;
  int size_;
  alignas(64) std::atomic<int> sleepers_{0};
  std::atomic<bool> aborted_{false};
};

class ThreadComm final : public Comm {
 public:
  ThreadComm(ThreadBoard& board, int rank) : board_(board), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return board_.size(); }
  void max(double* values, std::size_t count) override;
  void max(std::int64_t* values, std::size_t count) override;
  void sum(std::int64_t* values, std::size_t count) override;
  void barrier() override { board_.wait(rank_); }
  std::vector<std::size_t> gather_counts(const void* mine, std::size_t count, std::size_t unit, bool to_all) override;
  void gather_items(void* all, const std::vector<std::size_t>& counts) override;
  std::vector<char> exchange(const std::vector<std::vector<char>>& out, std::vector<std::size_t>& offsets) override;
  void exchange_doubles(const double* send, const std::size_t* send_at, double* recv, const std::size_t* recv_at,
                        double* maximum) override;

 private:
  // This rank's value buffer of the current collective, `bytes` long; the next collective uses the other one.
  char* publish(std::size_t bytes);
  const char* published(int rank) const { return board_.slots[rank].copy[parity_].data(); }
  template <class T, class Op>
  void reduce(T* values, std::size_t count, Op op);

  ThreadBoard& board_;
  int rank_;
  unsigned parity_ = 0;
  std::size_t unit_ = 0;  // the gather between its two calls
};

}  // namespace sedem::parallel
