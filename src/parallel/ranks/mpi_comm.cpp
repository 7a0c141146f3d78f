// Comm over MPI: each call is the MPI collective of the same name (the exchanges: all-to-all of the byte counts, then
// of the bytes; the per-step one: non-blocking point-to-point messages to the ranks with something to send).
#include "parallel/ranks/mpi_comm.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>

#include <fmt/format.h>

#include "core/error.hpp"

namespace sedem::parallel {
namespace {

void check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw RuntimeError(fmt::format("MPI error {} in {}", code, what));
}

// n as an MPI count; throws RuntimeError above the 2^31 items of one MPI call.
int to_int(std::size_t n, const char* what) {
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw RuntimeError(
        fmt::format("MPI message of {} items in {} exceeds the 2^31 items of one MPI call (too many "
                    "particles for one rank or for the gathers to rank 0)",
                    n, what));
  return static_cast<int>(n);
}

}  // namespace

bool launched_with_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"}) {
    const char* s = std::getenv(v);
    if (s && std::atoi(s) > 0) return true;
  }
  return false;
}

MpiComm::MpiComm(MPI_Comm comm) : comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

void MpiComm::max(double* values, std::size_t count) {
  check(MPI_Allreduce(MPI_IN_PLACE, values, to_int(count, "a maximum"), MPI_DOUBLE, MPI_MAX, comm_), "MPI_Allreduce");
}

void MpiComm::max(std::int64_t* values, std::size_t count) {
  check(MPI_Allreduce(MPI_IN_PLACE, values, to_int(count, "a maximum"), MPI_INT64_T, MPI_MAX, comm_), "MPI_Allreduce");
}

void MpiComm::sum(std::int64_t* values, std::size_t count) {
  check(MPI_Allreduce(MPI_IN_PLACE, values, to_int(count, "a sum"), MPI_INT64_T, MPI_SUM, comm_), "MPI_Allreduce");
}

void MpiComm::barrier() { check(MPI_Barrier(comm_), "MPI_Barrier"); }

std::vector<std::size_t> MpiComm::gather_counts(const void* mine, std::size_t count, std::size_t unit, bool to_all) {
  mine_ = mine;
  count_ = to_int(count, "a gather");
  to_all_ = to_all;
  check(MPI_Type_contiguous(to_int(unit, "a gather's item"), MPI_BYTE, &item_), "MPI_Type_contiguous");
  check(MPI_Type_commit(&item_), "MPI_Type_commit");
  std::vector<int> counts(size_);
  if (to_all)
    check(MPI_Allgather(&count_, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_), "MPI_Allgather");
  else
    check(MPI_Gather(&count_, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_), "MPI_Gather");
  if (!to_all && rank_ != 0) return {};
  return {counts.begin(), counts.end()};
}

void MpiComm::gather_items(void* all, const std::vector<std::size_t>& counts) {
  std::vector<int> n(size_, 0), displs(size_ + 1, 0);
  for (std::size_t r = 0; r < counts.size(); ++r) {
    n[r] = static_cast<int>(counts[r]);
    displs[r + 1] = to_int(static_cast<std::size_t>(displs[r]) + counts[r], "a gather");
  }
  const int code = to_all_ ? MPI_Allgatherv(mine_, count_, item_, all, n.data(), displs.data(), item_, comm_)
                           : MPI_Gatherv(mine_, count_, item_, all, n.data(), displs.data(), item_, 0, comm_);
  MPI_Type_free(&item_);
  check(code, "MPI_Gatherv");
}

std::vector<char> MpiComm::exchange(const std::vector<std::vector<char>>& out, std::vector<std::size_t>& offsets) {
  std::vector<int> send_counts(size_), recv_counts(size_), send_displs(size_ + 1, 0), recv_displs(size_ + 1, 0);
  for (int r = 0; r < size_; ++r) send_counts[r] = to_int(out[r].size(), "an exchange");
  check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm_), "MPI_Alltoall");
  for (int r = 0; r < size_; ++r) {
    send_displs[r + 1] = to_int(static_cast<std::size_t>(send_displs[r]) + out[r].size(), "an exchange");
    recv_displs[r + 1] = to_int(static_cast<std::size_t>(recv_displs[r]) + recv_counts[r], "an exchange");
  }
  std::vector<char> flat(static_cast<std::size_t>(send_displs[size_]));
  for (int r = 0; r < size_; ++r) std::copy(out[r].begin(), out[r].end(), flat.begin() + send_displs[r]);
  std::vector<char> in(static_cast<std::size_t>(recv_displs[size_]));
  check(MPI_Alltoallv(flat.data(), send_counts.data(), send_displs.data(), MPI_BYTE, in.data(), recv_counts.data(),
                      recv_displs.data(), MPI_BYTE, comm_),
        "MPI_Alltoallv");
  offsets.assign(recv_displs.begin(), recv_displs.end());
  return in;
}

void MpiComm::exchange_doubles(const double* send, const std::size_t* send_at, double* recv, const std::size_t* recv_at,
                               double* maximum) {
  max(maximum, 1);
  requests_.clear();
  for (int r = 0; r < size_; ++r) {
    if (recv_at[r + 1] == recv_at[r]) continue;
    requests_.emplace_back();
    check(MPI_Irecv(recv + recv_at[r], to_int(recv_at[r + 1] - recv_at[r], "the ghost update"), MPI_DOUBLE, r, 17,
                    comm_, &requests_.back()),
          "MPI_Irecv");
  }
  for (int r = 0; r < size_; ++r) {
    if (send_at[r + 1] == send_at[r]) continue;
    requests_.emplace_back();
    check(MPI_Isend(send + send_at[r], to_int(send_at[r + 1] - send_at[r], "the ghost update"), MPI_DOUBLE, r, 17,
                    comm_, &requests_.back()),
          "MPI_Isend");
  }
  check(MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
}

}  // namespace sedem::parallel
