// The MPI helpers of mpi_util.hpp that are not templates.
#include "parallel/mpi/mpi_util.hpp"

#include <algorithm>
#include <limits>

#include <fmt/format.h>

#include "core/error.hpp"

namespace sedem::parallel::mpi_util {

void check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw RuntimeError(fmt::format("MPI error {} in {}", code, what));
}

int to_int(std::size_t n, const char* what) {
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw RuntimeError(
        fmt::format("MPI message of {} items in {} exceeds the 2^31 items of one MPI call (too many "
                    "particles for one rank or for the gathers to rank 0)",
                    n, what));
  return static_cast<int>(n);
}

std::vector<double> gather_to_all(MPI_Comm comm, int size, const std::vector<double>& mine, const char* what) {
  int count = to_int(mine.size(), what);
  std::vector<int> counts(size), displs(size + 1, 0);
  check(MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm), "MPI_Allgather");
  for (int r = 0; r < size; ++r) displs[r + 1] = displs[r] + counts[r];
  std::vector<double> all(static_cast<std::size_t>(displs[size]));
  check(MPI_Allgatherv(mine.data(), count, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, comm),
        "MPI_Allgatherv");
  return all;
}

std::vector<char> exchange(MPI_Comm comm, const std::vector<std::vector<char>>& out, std::vector<int>& offsets) {
  const int size = static_cast<int>(out.size());
  std::vector<int> send_counts(size), recv_counts(size), send_displs(size + 1, 0);
  for (int r = 0; r < size; ++r) send_counts[r] = to_int(out[r].size(), "an exchange");
  check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm), "MPI_Alltoall");
  offsets.assign(size + 1, 0);
  for (int r = 0; r < size; ++r) {
    send_displs[r + 1] = send_displs[r] + send_counts[r];
    offsets[r + 1] = offsets[r] + recv_counts[r];
  }
  std::vector<char> flat(static_cast<std::size_t>(send_displs[size]));
  for (int r = 0; r < size; ++r) std::copy(out[r].begin(), out[r].end(), flat.begin() + send_displs[r]);
  std::vector<char> in(static_cast<std::size_t>(offsets[size]));
  check(MPI_Alltoallv(flat.data(), send_counts.data(), send_displs.data(), MPI_BYTE, in.data(), recv_counts.data(),
                      offsets.data(), MPI_BYTE, comm),
        "MPI_Alltoallv");
  return in;
}

}  // namespace sedem::parallel::mpi_util
