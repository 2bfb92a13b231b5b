#pragma once
// Small numerical helpers that are not the paper's: no LaTeX label behind them.

#include <algorithm>
#include <cmath>
#include <limits>

namespace boundcheck {

// ln(e^x + e^y) without overflow (either may be -inf, not both +inf).
inline double LogSumExp(double x, double y) {
  const double hi = std::max(x, y), lo = std::min(x, y);
  if (hi == -std::numeric_limits<double>::infinity()) return hi;
  return hi + std::log1p(std::exp(lo - hi));
}

}  // namespace boundcheck
