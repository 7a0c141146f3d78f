// The board's barrier (each rank's count of barriers, the waits of parallel/wait.hpp) and the collectives of
// ThreadComm: by value through the alternating buffers (one barrier each), by pointer with a closing barrier (gathers,
// the exchanges at list builds).
#include "parallel/ranks/thread_comm.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "core/error.hpp"
#include "parallel/wait.hpp"

namespace sedem::parallel {
namespace {

// The maximum of two doubles over the ranks: NaN wins, as in the serial maxima of a step (block_max), whichever rank
// holds it.
double larger(double a, double b) { return std::isnan(a) || a >= b ? a : b; }

}  // namespace

ThreadBoard::ThreadBoard(int size) : slots(static_cast<std::size_t>(size)), size_(size) {}

void ThreadBoard::wait(int rank) {
  if (aborted_.load(std::memory_order_acquire)) throw RanksAborted();
  // This rank's count, added to (an abort may have set its flag meanwhile); the add releases its publications.
  const std::uint64_t entered = (slots[rank].barriers.fetch_add(1, std::memory_order_seq_cst) + 1) & kCount;
  if (sleepers_.load(std::memory_order_seq_cst) > 0) slots[rank].barriers.notify_all();
  for (int r = 0; r < size_; ++r) {
    if (r == rank) continue;
    // Each other rank has entered this barrier (it cannot be further on: that needs this rank's count), or the run
    // was aborted before it did. A barrier every rank entered is passed, even when an abort came after.
    const std::uint64_t seen = wait_until(slots[r].barriers, sleepers_, [entered](std::uint64_t v) {
      return (v & kCount) >= entered || (v & kAborted) != 0;
    });
    if ((seen & kCount) < entered) throw RanksAborted();
  }
}

void ThreadBoard::abort() {
  if (aborted_.exchange(true, std::memory_order_seq_cst)) return;  // once: the flag bit is set once per slot
  for (Slot& slot : slots) {
    slot.barriers.fetch_add(kAborted, std::memory_order_seq_cst);
    slot.barriers.notify_all();
  }
}

char* ThreadComm::publish(std::size_t bytes) {
  std::vector<char>& buffer = board_.slots[rank_].copy[parity_];
  buffer.resize(bytes);
  return buffer.data();
}

template <class T, class Op>
void ThreadComm::reduce(T* values, std::size_t count, Op op) {
  std::memcpy(publish(count * sizeof(T)), values, count * sizeof(T));
  board_.wait(rank_);
  for (std::size_t k = 0; k < count; ++k) {
    T v;
    std::memcpy(&v, published(0) + k * sizeof(T), sizeof(T));
    for (int r = 1; r < size(); ++r) {
      T w;
      std::memcpy(&w, published(r) + k * sizeof(T), sizeof(T));
      v = op(v, w);
    }
    values[k] = v;
  }
  parity_ ^= 1u;
}

void ThreadComm::max(double* values, std::size_t count) { reduce(values, count, larger); }

void ThreadComm::max(std::int64_t* values, std::size_t count) {
  reduce(values, count, [](std::int64_t a, std::int64_t b) { return std::max(a, b); });
}

void ThreadComm::sum(std::int64_t* values, std::size_t count) {
  // Wrapping, as MPI_SUM does on its integers (the fixed-point sums' limbs rely on exact two's complement).
  reduce(values, count, [](std::int64_t a, std::int64_t b) {
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) + static_cast<std::uint64_t>(b));
  });
}

std::vector<std::size_t> ThreadComm::gather_counts(const void* mine, std::size_t count, std::size_t unit, bool to_all) {
  board_.slots[rank_].data = mine;
  board_.slots[rank_].count = count;
  unit_ = unit;
  board_.wait(rank_);
  if (!to_all && rank_ != 0) return {};
  std::vector<std::size_t> counts(size());
  for (int r = 0; r < size(); ++r) counts[r] = board_.slots[r].count;
  return counts;
}

void ThreadComm::gather_items(void* all, const std::vector<std::size_t>& counts) {
  char* to = static_cast<char*>(all);
  for (std::size_t r = 0; r < counts.size(); ++r) {
    if (counts[r] > 0) std::memcpy(to, board_.slots[r].data, counts[r] * unit_);
    to += counts[r] * unit_;
  }
  board_.wait(rank_);  // every rank's items stay where they are until all have been read
}

std::vector<char> ThreadComm::exchange(const std::vector<std::vector<char>>& out, std::vector<std::size_t>& offsets) {
  board_.slots[rank_].data = &out;
  board_.wait(rank_);
  auto from = [&](int r) -> const std::vector<char>& {
    return (*static_cast<const std::vector<std::vector<char>>*>(board_.slots[r].data))[rank_];
  };
  offsets.assign(size() + 1, 0);
  for (int r = 0; r < size(); ++r) offsets[r + 1] = offsets[r] + from(r).size();
  std::vector<char> in(offsets[size()]);
  for (int r = 0; r < size(); ++r) std::copy(from(r).begin(), from(r).end(), in.begin() + offsets[r]);
  board_.wait(rank_);
  return in;
}

void ThreadComm::exchange_doubles(const double* send, const std::size_t* send_at, double* recv,
                                  const std::size_t* recv_at, double* maximum) {
  // This rank's offsets, its maximum, then its doubles, by value: one barrier.
  const std::size_t n = static_cast<std::size_t>(size()) + 1, offsets = n * sizeof(std::size_t);
  const std::size_t head = offsets + sizeof(double);
  char* buffer = publish(head + send_at[size()] * sizeof(double));
  std::memcpy(buffer, send_at, offsets);
  std::memcpy(buffer + offsets, maximum, sizeof(double));
  if (send_at[size()] > 0) std::memcpy(buffer + head, send, send_at[size()] * sizeof(double));
  board_.wait(rank_);
  for (int r = 0; r < size(); ++r) {
    const char* theirs = published(r);
    std::size_t first = 0, last = 0;
    std::memcpy(&first, theirs + rank_ * sizeof(std::size_t), sizeof(std::size_t));
    std::memcpy(&last, theirs + (rank_ + 1) * sizeof(std::size_t), sizeof(std::size_t));
    if (last - first != recv_at[r + 1] - recv_at[r])
      throw RuntimeError(fmt::format("ghost update: rank {} sends {} values to rank {}, which expects {}", r,
                                     last - first, rank_, recv_at[r + 1] - recv_at[r]));
    if (last > first)
      std::memcpy(recv + recv_at[r], theirs + head + first * sizeof(double), (last - first) * sizeof(double));
  }
  double all = 0;
  for (int r = 0; r < size(); ++r) {
    double v;
    std::memcpy(&v, published(r) + offsets, sizeof(double));
    all = r == 0 ? v : larger(all, v);
  }
  *maximum = all;
  parity_ ^= 1u;
}

}  // namespace sedem::parallel
