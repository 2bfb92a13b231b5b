#pragma once
// shard::Exchange over an MPI communicator (boundcheck-mpi).

#include <mpi.h>

#include "app/shard/trial_split_impl.h"

namespace boundcheck::mpi {

class MpiExchange : public shard::Exchange {
 public:
  explicit MpiExchange(MPI_Comm comm);
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  std::vector<std::vector<char>> AllGather(std::span<const char> mine) override;
  std::vector<std::vector<char>> Gather(std::span<const char> mine) override;

 private:
  std::vector<std::vector<char>> Collect(std::span<const char> mine, bool everywhere);
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
};

}  // namespace boundcheck::mpi
