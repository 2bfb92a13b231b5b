#include "lib/quantile.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "lib/enum_names.h"
#include "lib/errors.h"
#include "lib/require.h"

namespace boundcheck::sim {

namespace {
bool NanLast(double a, double b) { return !std::isnan(a) && (std::isnan(b) || a < b); }

void CheckP(double p) { RequireInInterval("Quantile", "p", p, {0.0, 1.0}); }

void RequireNonemptySample(std::span<const double> values) {
  RequireAtLeast("Quantile", "the sample size", static_cast<std::int64_t>(values.size()), 1);
}

// Large samples: the order statistics x_(k) for the ranks k (0-based, ascending)
// without copying or permuting the sample. A sorted deterministic subsample gives
// for each rank a bracket [lo, hi] that should hold it; one pass counts the values
// below lo and collects those in [lo, hi]; where the rank falls among the collected
// ones, selection on them gives exactly x_(k) (the values below lo are the first
// `below` order statistics). Returns false (nothing decided) when a bracket misses
// its rank or NaN is involved; the caller then selects on a copy of the sample.
// Cheaper than selection on a copy (one read pass per rank, no mispredicted
// branches, selection on ~9% of the values) for the 200 000-value grid points of
// a simulate run.
constexpr std::size_t kBracketMinSize = std::size_t{1} << 14;
constexpr std::size_t kBracketSample = 2048;

bool SelectByBracket(std::span<const double> values, const std::vector<std::size_t>& ranks,
                     std::vector<double>& out) {
  const std::size_t n = values.size();
  if (n < kBracketMinSize || ranks.empty()) return false;
  std::vector<double> sample;
  sample.reserve(kBracketSample);
  for (std::size_t i = 0; i < kBracketSample; ++i) {
    const double v = values[i * n / kBracketSample];
    if (std::isnan(v)) return false;
    sample.push_back(v);
  }
  std::sort(sample.begin(), sample.end());
  // A rank's position in the subsample has standard deviation <= sqrt(s) / 2; the
  // bracket is +-4 of those (a miss only costs the fallback).
  const double margin = 2.0 * std::sqrt(static_cast<double>(kBracketSample)) + 1.0;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // One pass per rank with its counters in registers and a branch-free append
  // (about half the values lie below a median's bracket, in no predictable order).
  const std::unique_ptr<double[]> inside(new double[n]);
  out.resize(ranks.size());
  for (std::size_t j = 0; j < ranks.size(); ++j) {
    const double pos = (static_cast<double>(ranks[j]) + 0.5) / static_cast<double>(n) *
                       static_cast<double>(kBracketSample);
    const double a = pos - margin, b = pos + margin;
    const double lo = a < 0.0 ? -kInf : sample[static_cast<std::size_t>(a)];
    const double hi =
        b >= static_cast<double>(kBracketSample - 1) ? kInf : sample[static_cast<std::size_t>(b) + 1];
    std::size_t below = 0, count = 0, nan = 0;
    double* const buf = inside.get();
    for (const double v : values) {
      below += static_cast<std::size_t>(v < lo);
      nan += static_cast<std::size_t>(std::isnan(v));
      buf[count] = v;
      count += static_cast<std::size_t>((v >= lo) & (v <= hi));
    }
    if (nan != 0 || ranks[j] < below || ranks[j] >= below + count) return false;
    double* const kth = buf + (ranks[j] - below);
    std::nth_element(buf, kth, buf + count);
    out[j] = *kth;
  }
  return true;
}

// 0-based index k-1 of the type-1 quantile.
std::size_t InverseEcdfIndex(std::size_t n, double p) { return InverseEcdfRank(n, p) - 1; }
}  // namespace

std::size_t InverseEcdfRank(std::size_t n, double p) {
  const double np = static_cast<double>(n) * p;
  const double nearest = std::round(np);
  const double k = std::abs(np - nearest) <= kQuantileIndexSlack ? nearest : std::ceil(np);
  const std::size_t ki = k < 1.0 ? 1 : static_cast<std::size_t>(k);
  return std::min(ki, n);
}

constexpr auto kDefinitionNames =
    MakeEnumNames<QuantileDefinition>({{QuantileDefinition::kInverseEcdf, "inverse-ecdf (type 1)"},
                                       {QuantileDefinition::kLinear, "linear (type 7)"}});

const char* ToString(QuantileDefinition d) { return kDefinitionNames.Name(d); }

std::vector<double> Quantiles(std::span<const double> values, std::span<const double> ps,
                              QuantileDefinition definition) {
  RequireNonemptySample(values);
  for (double p : ps) CheckP(p);
  const std::size_t n = values.size();
  // Only the order statistics asked for are placed (selection, O(n) each, instead
  // of a full sort): x[k] for every needed rank k equals the sorted sample's.
  std::vector<std::size_t> ranks;
  for (double p : ps) {
    if (definition == QuantileDefinition::kInverseEcdf) {
      ranks.push_back(InverseEcdfIndex(n, p));
    } else {
      const std::size_t lo = static_cast<std::size_t>(std::floor(static_cast<double>(n - 1) * p));
      ranks.push_back(lo);
      ranks.push_back(std::min(lo + 1, n - 1));
    }
  }
  std::sort(ranks.begin(), ranks.end());
  ranks.erase(std::unique(ranks.begin(), ranks.end()), ranks.end());
  std::vector<double> stat;  // stat[j] = x_(ranks[j] + 1)
  if (!SelectByBracket(values, ranks, stat)) {
    stat.clear();
    std::vector<double> x(values.begin(), values.end());
    auto first = x.begin();
    for (std::size_t k : ranks) {
      const auto kth = x.begin() + static_cast<std::ptrdiff_t>(k);
      std::nth_element(first, kth, x.end(), NanLast);
      first = kth + 1;
      stat.push_back(*kth);
    }
  }
  const auto at = [&](std::size_t k) {
    return stat[static_cast<std::size_t>(std::lower_bound(ranks.begin(), ranks.end(), k) - ranks.begin())];
  };
  std::vector<double> out;
  out.reserve(ps.size());
  for (double p : ps) {
    if (definition == QuantileDefinition::kInverseEcdf) {
      out.push_back(at(InverseEcdfIndex(n, p)));
    } else {
      const double h = static_cast<double>(n - 1) * p;
      const std::size_t lo = static_cast<std::size_t>(std::floor(h));
      const std::size_t hi = std::min(lo + 1, n - 1);
      const double frac = h - static_cast<double>(lo);
      out.push_back(frac == 0.0 ? at(lo) : at(lo) + frac * (at(hi) - at(lo)));
    }
  }
  return out;
}

double Quantile(std::span<const double> values, double p, QuantileDefinition definition) {
  RequireNonemptySample(values);
  CheckP(p);
  if (definition == QuantileDefinition::kInverseEcdf) {
    std::vector<double> x(values.begin(), values.end());
    const std::size_t k = InverseEcdfIndex(x.size(), p);
    std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(k), x.end(), NanLast);
    return x[k];
  }
  const double ps[1] = {p};
  return Quantiles(values, ps, definition)[0];
}

}  // namespace boundcheck::sim
