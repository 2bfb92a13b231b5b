#include "app/mpi/mpi_exchange.h"

#include <fmt/format.h>

#include <limits>

#include "lib/errors.h"

namespace boundcheck::mpi {

MpiExchange::MpiExchange(MPI_Comm comm) : comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

std::vector<std::vector<char>> MpiExchange::Collect(std::span<const char> mine, bool everywhere) {
  // MPI counts are int: one part must stay below 2 GiB (a simulate part of
  // ~10^6 trials at the default grids is ~1 GB; split further with more ranks).
  if (mine.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw InputError(
        fmt::format("boundcheck-mpi: a part of {} bytes exceeds MPI's 2 GiB message "
                    "limit; use more ranks",
                    mine.size()));
  }
  const int count = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(size_));
  if (everywhere) {
    MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_);
  } else {
    MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_);
  }
  std::vector<int> offsets(static_cast<std::size_t>(size_), 0);
  long long total = 0;
  for (int r = 0; r < size_; ++r) {
    offsets[static_cast<std::size_t>(r)] = static_cast<int>(total);
    total += counts[static_cast<std::size_t>(r)];
  }
  const bool receives = everywhere || rank_ == 0;
  if (receives && total > std::numeric_limits<int>::max()) {
    throw InputError(
        fmt::format("boundcheck-mpi: the parts total {} bytes, above MPI's 2 GiB "
                    "limit for one exchange",
                    total));
  }
  std::vector<char> all(receives ? static_cast<std::size_t>(total) : 0);
  if (everywhere) {
    MPI_Allgatherv(mine.data(), count, MPI_CHAR, all.data(), counts.data(), offsets.data(),
                   MPI_CHAR, comm_);
  } else {
    MPI_Gatherv(mine.data(), count, MPI_CHAR, all.data(), counts.data(), offsets.data(), MPI_CHAR,
                0, comm_);
  }
  std::vector<std::vector<char>> out;
  if (!receives) return out;
  for (int r = 0; r < size_; ++r) {
    const auto* begin = all.data() + offsets[static_cast<std::size_t>(r)];
    out.emplace_back(begin, begin + counts[static_cast<std::size_t>(r)]);
  }
  return out;
}

std::vector<std::vector<char>> MpiExchange::AllGather(std::span<const char> mine) {
  return Collect(mine, true);
}

std::vector<std::vector<char>> MpiExchange::Gather(std::span<const char> mine) {
  return Collect(mine, false);
}

}  // namespace boundcheck::mpi
