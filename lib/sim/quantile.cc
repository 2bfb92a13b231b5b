#include "lib/sim/quantile.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "lib/errors.h"

namespace boundcheck::sim {

namespace {
bool NanLast(double a, double b) { return !std::isnan(a) && (std::isnan(b) || a < b); }

void CheckP(double p) {
  if (!(p >= 0.0 && p <= 1.0)) {
    throw InputError("Quantile: p is " + std::to_string(p) + ", but must be in [0, 1]");
  }
}

// 0-based index k-1 of the type-1 quantile.
std::size_t InverseEcdfIndex(std::size_t n, double p) {
  const double k = std::ceil(static_cast<double>(n) * p);
  const std::size_t ki = k < 1.0 ? 1 : static_cast<std::size_t>(k);
  return std::min(ki, n) - 1;
}
}  // namespace

const char* ToString(QuantileDefinition d) {
  switch (d) {
    case QuantileDefinition::kInverseEcdf: return "inverse-ecdf (type 1)";
    case QuantileDefinition::kLinear: return "linear (type 7)";
  }
  return "?";
}

std::vector<double> Quantiles(std::span<const double> values, std::span<const double> ps,
                              QuantileDefinition definition) {
  if (values.empty()) throw InputError("Quantile: the sample is empty");
  for (double p : ps) CheckP(p);
  std::vector<double> x(values.begin(), values.end());
  const std::size_t n = x.size();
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
  auto first = x.begin();
  for (std::size_t k : ranks) {
    const auto kth = x.begin() + static_cast<std::ptrdiff_t>(k);
    std::nth_element(first, kth, x.end(), NanLast);
    first = kth + 1;
  }
  std::vector<double> out;
  out.reserve(ps.size());
  for (double p : ps) {
    if (definition == QuantileDefinition::kInverseEcdf) {
      out.push_back(x[InverseEcdfIndex(n, p)]);
    } else {
      const double h = static_cast<double>(n - 1) * p;
      const std::size_t lo = static_cast<std::size_t>(std::floor(h));
      const std::size_t hi = std::min(lo + 1, n - 1);
      const double frac = h - static_cast<double>(lo);
      out.push_back(frac == 0.0 ? x[lo] : x[lo] + frac * (x[hi] - x[lo]));
    }
  }
  return out;
}

double Quantile(std::span<const double> values, double p, QuantileDefinition definition) {
  if (values.empty()) throw InputError("Quantile: the sample is empty");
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
