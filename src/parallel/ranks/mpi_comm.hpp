// The ranks as MPI processes (built with SEDEM_MPI=ON): Comm over an MPI communicator, with MPI's 2^31-item limit of
// one call checked.
#pragma once
#include <mpi.h>

#include "parallel/ranks/comm.hpp"

namespace sedem::parallel {

class MpiComm final : public Comm {
 public:
  explicit MpiComm(MPI_Comm comm);
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void max(double* values, std::size_t count) override;
  void max(std::int64_t* values, std::size_t count) override;
  void sum(std::int64_t* values, std::size_t count) override;
  void barrier() override;
  std::vector<std::size_t> gather_counts(const void* mine, std::size_t count, std::size_t unit, bool to_all) override;
  void gather_items(void* all, const std::vector<std::size_t>& counts) override;
  std::vector<char> exchange(const std::vector<std::vector<char>>& out, std::vector<std::size_t>& offsets) override;
  void exchange_doubles(const double* send, const std::size_t* send_at, double* recv, const std::size_t* recv_at,
                        double* maximum) override;

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  // The gather between its two calls: what this rank sends, as items of one MPI type of `unit` bytes.
  const void* mine_ = nullptr;
  int count_ = 0;
  bool to_all_ = false;
  MPI_Datatype item_ = MPI_DATATYPE_NULL;
  std::vector<MPI_Request> requests_;  // the per-step exchange's: nothing is allocated per step
};

// Whether this process was started by mpirun with more than one rank (MPI is then initialised by main).
bool launched_with_mpi();

}  // namespace sedem::parallel
