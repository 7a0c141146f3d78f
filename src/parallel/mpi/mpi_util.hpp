// Small MPI helpers of the domain: error checks, call-size limits, byte streams of mixed records, typed gathers and
// the irregular all-to-all exchange of byte streams.
#pragma once
#include <mpi.h>

#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

namespace sedem::parallel::mpi_util {

void check(int code, const char* what);
// n as an MPI count; throws RuntimeError above the 2^31 items of one MPI call.
int to_int(std::size_t n, const char* what);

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

template <class T>
MPI_Datatype mpi_type() {
  if constexpr (std::is_same_v<T, double>)
    return MPI_DOUBLE;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return MPI_INT64_T;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return MPI_INT32_T;
  else if constexpr (std::is_same_v<T, std::uint32_t>)
    return MPI_UINT32_T;
  else {
    static_assert(std::is_same_v<T, std::uint8_t>, "add the MPI type of this field");
    return MPI_UINT8_T;
  }
}

// Every rank's `mine`, concatenated in rank order, on every rank.
std::vector<double> gather_to_all(MPI_Comm comm, int size, const std::vector<double>& mine, const char* what);

// The concatenation of every rank's `mine`, in rank order, into `all` on rank 0 (empty elsewhere).
template <class T>
void gather_to_root(MPI_Comm comm, int rank, int size, const std::vector<T>& mine, std::vector<T>& all) {
  int count = to_int(mine.size(), "the gather to rank 0");
  std::vector<int> counts(size), displs(size + 1, 0);
  check(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm), "MPI_Gather");
  if (rank == 0)
    for (int r = 0; r < size; ++r) {
      displs[r + 1] = displs[r] + counts[r];
      to_int(static_cast<std::size_t>(displs[r]) + static_cast<std::size_t>(counts[r]), "the gather to rank 0");
    }
  all.resize(rank == 0 ? static_cast<std::size_t>(displs[size]) : 0);
  check(
      MPI_Gatherv(mine.data(), count, mpi_type<T>(), all.data(), counts.data(), displs.data(), mpi_type<T>(), 0, comm),
      "MPI_Gatherv");
}

// Sends out[r] to rank r and returns what every rank sent here, concatenated in rank order, with the byte offsets of
// each source (offsets[r] .. offsets[r + 1]).
std::vector<char> exchange(MPI_Comm comm, const std::vector<std::vector<char>>& out, std::vector<int>& offsets);

}  // namespace sedem::parallel::mpi_util
