// The messages between the ranks of a decomposition, whatever carries them: MPI processes (MpiComm, built with
// SEDEM_MPI=ON) or threads of one process with memory of their own (ThreadComm). Every call is collective: all ranks
// make the same calls in the same order. Byte streams of mixed records (Packer, Reader) and the typed gathers sit on
// top of it.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace sedem::parallel {

class Comm {
 public:
  virtual ~Comm() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Each value replaced by its maximum (or sum) over all ranks: exact, whatever the order.
  virtual void max(double* values, std::size_t count) = 0;
  virtual void max(std::int64_t* values, std::size_t count) = 0;
  virtual void sum(std::int64_t* values, std::size_t count) = 0;
  virtual void barrier() = 0;
  // A gather in two calls: gather_counts publishes this rank's `count` items of `unit` bytes at `mine` (valid until
  // gather_items returns) and returns every rank's count, on every rank (to_all) or on rank 0 only (empty elsewhere);
  // gather_items then writes them, in rank order, to `all` (room for their sum) on the ranks that received counts.
  virtual std::vector<std::size_t> gather_counts(const void* mine, std::size_t count, std::size_t unit,
                                                 bool to_all) = 0;
  virtual void gather_items(void* all, const std::vector<std::size_t>& counts) = 0;
  // Sends out[r] to rank r; returns what every rank sent here, concatenated in rank order, with the byte offsets of
  // each source (offsets[r] .. offsets[r + 1]).
  virtual std::vector<char> exchange(const std::vector<std::vector<char>>& out, std::vector<std::size_t>& offsets) = 0;
  // The per-step exchange of fixed size: send[send_at[r] .. send_at[r + 1]) goes to rank r and arrives in
  // recv[recv_at[s] .. recv_at[s + 1]) from rank s (both sides know the sizes; size() + 1 offsets each); *maximum
  // is replaced by its maximum over the ranks (as max()), carried by the same messages where it can be.
  virtual void exchange_doubles(const double* send, const std::size_t* send_at, double* recv,
                                const std::size_t* recv_at, double* maximum) = 0;
};

// What a rank throws out of a collective when another rank failed (ThreadComm): the other's error is the one to
// report.
struct RanksAborted : std::runtime_error {
  RanksAborted() : std::runtime_error("another rank of this run failed") {}
};

// Every rank's `mine`, concatenated in rank order, on every rank (to_all) or into `all` on rank 0 (empty elsewhere).
template <class T>
void gather(Comm& comm, const std::vector<T>& mine, std::vector<T>& all, bool to_all) {
  const std::vector<std::size_t> counts = comm.gather_counts(mine.data(), mine.size(), sizeof(T), to_all);
  all.resize(std::accumulate(counts.begin(), counts.end(), std::size_t{0}));
  comm.gather_items(all.data(), counts);
}

// Byte streams of mixed records for the irregular exchanges at list builds (migration, ghosts).
class Packer {
 public:
  template <class T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  std::vector<char> bytes;
};

class Reader {
 public:
  Reader(const char* begin, const char* end) : p_(begin), end_(end) {}
  template <class T>
  T get() {
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  bool done() const { return p_ >= end_; }

 private:
  const char* p_;
  const char* end_;
};

}  // namespace sedem::parallel
