#pragma once
// Exact sample quantiles (no binning, no streaming approximation).
//
// Definition (kInverseEcdf, the default; Hyndman and Fan type 1): for a sample
// x_1..x_N sorted as x_(1) <= ... <= x_(N) and p in [0, 1],
//   Q(p) = x_(k), k = InverseEcdfRank(N, p) = max(1, ceil(N p)),
// with N p snapped to an integer within kQuantileIndexSlack of it (so that
// 0.07 x 100 = 7.000000000000001 gives k = 7, not 8). This is the project's one
// definition of the type-1 quantile: lib/stats.h's EmpiricalQuantileLower
// calls it.
// the smallest sample value x with F_N(x) >= p (F_N the empirical CDF). It is an
// order statistic, so exact binomial statements apply: P(Q(p) < q_p) = P(Bin(N, p') >= k)
// for the true quantile q_p. Median = Q(0.5) = x_(N/2) for even N (the lower median).
// kLinear (type 7, NumPy/R default): h = (N - 1) p, Q = x_(floor h + 1) + (h - floor h)
// (x_(floor h + 2) - x_(floor h + 1)).
// NaN (a diverged trajectory) ranks above +inf. Cost O(N): for N >= 2^14 one read
// pass that brackets each rank by a sorted subsample and selects among the values
// in the bracket (no copy of the sample), else (or when a bracket misses, or with
// NaN) nth_element on a copy; either way the exact order statistics.
// Throws InputError for an empty sample or p outside [0, 1].

#include <cstddef>
#include <span>
#include <vector>

namespace boundcheck::sim {

// N p within this of an integer counts as that integer (p given as a decimal).
inline constexpr double kQuantileIndexSlack = 1e-9;

// k = max(1, ceil(N p)) with the snapping above, at most N: the 1-based rank
// of the type-1 quantile. N >= 1, p in [0, 1].
std::size_t InverseEcdfRank(std::size_t n, double p);

enum class QuantileDefinition { kInverseEcdf, kLinear };

const char* ToString(QuantileDefinition d);

// Q(p) of `values` (a copy is partially sorted).
double Quantile(std::span<const double> values, double p,
                QuantileDefinition definition = QuantileDefinition::kInverseEcdf);

// Several quantiles of one sample (one copy, one sort).
std::vector<double> Quantiles(std::span<const double> values, std::span<const double> ps,
                              QuantileDefinition definition = QuantileDefinition::kInverseEcdf);

}  // namespace boundcheck::sim
