#include "app/mpi/mpi_exchange.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include "lib/errors.h"

namespace boundcheck::mpi {

namespace {

// TEST HOOK: BOUNDCHECK_TEST_MPI_ROUND_BYTES=N moves every exchange in rounds of at most
// max(N, ranks) bytes, so that tests/app/mpi_test.sh runs the multi-round path on small runs.
// Unset in normal use: kRoundBytes. Read at each exchange, inside the command (a bad value is
// its bad input, exit 2).
std::int64_t RoundBytes() {
  const char* env = std::getenv("BOUNDCHECK_TEST_MPI_ROUND_BYTES");
  if (env == nullptr) return MpiExchange::kRoundBytes;
  char* end = nullptr;
  const long long n = std::strtoll(env, &end, 10);
  if (end == env || *end != '\0' || n < 1 || n > MpiExchange::kRoundBytes) {
    throw InputError(fmt::format("BOUNDCHECK_TEST_MPI_ROUND_BYTES is '{}', but must be an integer "
                                 "in [1, {}]",
                                 env, MpiExchange::kRoundBytes));
  }
  return n;
}

}  // namespace

MpiExchange::MpiExchange(MPI_Comm comm) : comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

// MPI's counts and displacements are int, so one (All)Gatherv moves less than 2 GiB in all.
// A part of any size is moved in rounds: in round k every rank sends bytes
// [k c, (k + 1) c) of its part (c = RoundBytes() / ranks), so that a round's total stays
// within RoundBytes() <= 2^30, and the receivers append each rank's piece to its part.
std::vector<std::vector<char>> MpiExchange::Collect(std::span<const char> mine, bool everywhere) {
  const std::size_t ranks = static_cast<std::size_t>(size_);
  long long my_size = static_cast<long long>(mine.size());
  std::vector<long long> sizes(ranks);
  MPI_Allgather(&my_size, 1, MPI_LONG_LONG, sizes.data(), 1, MPI_LONG_LONG, comm_);
  const bool receives = everywhere || rank_ == 0;
  std::vector<std::vector<char>> out;
  if (receives) {
    out.resize(ranks);
    for (std::size_t r = 0; r < ranks; ++r) out[r].resize(static_cast<std::size_t>(sizes[r]));
  }
  const long long chunk = std::max<long long>(1, RoundBytes() / size_);
  const long long longest = *std::max_element(sizes.begin(), sizes.end());
  const long long rounds = std::max<long long>(1, (longest + chunk - 1) / chunk);
  std::vector<int> counts(ranks), offsets(ranks);
  // The first round is the largest: every rank's min(part, chunk) bytes (not chunk x ranks,
  // which would be 1 GiB at every exchange).
  long long first_round = 0;
  for (const long long n : sizes) first_round += std::min(n, chunk);
  std::vector<char> buffer(receives ? static_cast<std::size_t>(first_round) : 0);
  for (long long k = 0; k < rounds; ++k) {
    const long long from = k * chunk;
    int total = 0;
    for (std::size_t r = 0; r < ranks; ++r) {
      counts[r] = static_cast<int>(std::clamp<long long>(sizes[r] - from, 0, chunk));
      offsets[r] = total;
      total += counts[r];
    }
    const int count = counts[static_cast<std::size_t>(rank_)];
    const char* send = mine.data() + std::min<long long>(from, my_size);
    if (everywhere) {
      MPI_Allgatherv(send, count, MPI_CHAR, buffer.data(), counts.data(), offsets.data(), MPI_CHAR,
                     comm_);
    } else {
      MPI_Gatherv(send, count, MPI_CHAR, buffer.data(), counts.data(), offsets.data(), MPI_CHAR, 0,
                  comm_);
    }
    if (!receives) continue;
    for (std::size_t r = 0; r < ranks; ++r) {
      if (counts[r] > 0) {
        std::memcpy(out[r].data() + from, buffer.data() + offsets[r], static_cast<std::size_t>(counts[r]));
      }
    }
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
