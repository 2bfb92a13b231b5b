#pragma once
// shard::Exchange over an MPI communicator (boundcheck-mpi).

#include <mpi.h>

#include <cstdint>

#include "app/shard/trial_split_impl.h"

namespace boundcheck::mpi {

class MpiExchange : public shard::Exchange {
 public:
  // The most bytes one MPI call of an exchange moves (MPI counts are int); a larger part
  // goes in rounds (mpi_exchange.cc), so no part or run size is refused for it.
  static constexpr std::int64_t kRoundBytes = std::int64_t{1} << 30;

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
