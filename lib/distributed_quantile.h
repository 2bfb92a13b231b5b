#pragma once
// Exact order statistics and type-1 quantiles (lib/quantile.h) of samples
// split into parts held by different processes (boundcheck-mpi's ranks),
// without bringing every value to one place.
//
// Every part runs the same calls with its own share of each column; the parts
// talk only through a SelectionReduce (MPI: app/shard/simulate_run.h; one
// process: LocalReduce()). Per round, for every order statistic still open,
// each part sends a few thousand sampled values of its candidates (those in
// the current bracket [lo, hi]); from the pooled sample every part picks the
// same two pivots p_lo <= p_hi around the rank; each part counts its
// candidates below and equal to each pivot; the summed counts say whether the
// rank is p_lo, p_hi, or in one of the three intervals between and around
// them, which becomes the new bracket. Once a bracket holds at most
// kSelectionGatherLimit values in all, they are pooled and the rank is
// selected among them. Each round removes the pivots at least, so it ends;
// typically 3 rounds (5 collective calls, ~5 MB for 64 order statistics) for
// 10^6 values. Under MPI a collective call of oversubscribed ranks costs
// ~20 ms and ~30 ms per MB pooled on a loaded machine: the first round's
// sample of a column is sent once for all its order statistics. The order is lib/quantile.h's: NaN above
// +inf (all NaNs tie), -0 ties +0. The result is the k-th smallest value of
// the concatenated column; a value that ties others (the same number) comes
// back as that number, -0 as +0 and NaN as the quiet NaN.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace boundcheck::sim {

// What every part must provide; each call is collective: every part makes it,
// in the same order, with a vector of the same length for `sum`.
struct SelectionReduce {
  // The element-wise sum of every part's vector, on every part.
  std::function<std::vector<std::int64_t>(std::vector<std::int64_t>)> sum;
  // Every part's vector, concatenated in part order, on every part.
  std::function<std::vector<std::uint64_t>(std::vector<std::uint64_t>)> concat;
};

// One process holding the whole sample: both operations return their input.
SelectionReduce LocalReduce();

// A bracket holding at most this many values (over all parts) is pooled.
inline constexpr std::int64_t kSelectionGatherLimit = 16384;

// One order statistic to find: the `rank`-th smallest (0-based) of column `column`.
struct SelectionTarget {
  std::size_t column = 0;
  std::int64_t rank = 0;
};

// The order statistic of each target over the concatenation of every part's
// share of its column (`columns[c]`: this part's values of column c, possibly
// none). Every part passes the same number of columns and the same targets.
// `total`: every column's size over all parts when the caller knows it (it
// saves a collective call), else -1. Throws InputError when a target's rank is
// not below its column's total size.
std::vector<double> SelectOrderStatistics(const std::vector<std::span<const double>>& columns,
                                          const std::vector<SelectionTarget>& targets,
                                          const SelectionReduce& reduce, std::int64_t total = -1);

// Quantiles(column, ps, kInverseEcdf) of every column over all parts: out[c][i]
// for ps[i]; `total` as above. Throws InputError for an empty column (over all
// parts) or p outside [0, 1].
std::vector<std::vector<double>> DistributedQuantiles(
    const std::vector<std::span<const double>>& columns, std::span<const double> ps,
    const SelectionReduce& reduce, std::int64_t total = -1);

}  // namespace boundcheck::sim
