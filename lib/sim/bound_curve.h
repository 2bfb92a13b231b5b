#pragma once
// Bound curves checked by the simulator at EVERY step (not only on the grid).
//
// A curve b is a function of the integer time (t for kStateNorm and
// kEstimationError, tau for kSubsampledStateNorm). Trial i violates the curve
// at time s >= start when value_i(s) > b(s) or value_i(s) is NaN, with
//   kStateNorm:           value(t)   = |X_t|,                     t in [start, T]
//   kSubsampledStateNorm: value(tau) = |Xbar_tau| = |X_{kappa tau}|, tau in [start, floor(T/kappa)]
//   kEstimationError:     value(t)   = ||thetahat_t - theta_*||,  t in [max(start, 1), T]
// The simulator keeps, per trial, the FIRST violation time (-1: none); so the
// event "for all s >= start: value(s) <= b(s)" is exactly "first violation = -1"
// (within the horizon). For the events of several T_0, pass one curve per T_0.
//
// Cost. `evaluate` fills a chunk of consecutive times at once; the simulator
// calls it once per chunk (1024 steps) and per batch of up to 256 trials, keeps
// b^2 in a table shared by the trials of the batch, and compares squared norms
// each step (a broadcast load and a compare per lane). The estimation error is
// costly to evaluate exactly; each step it is first bounded from above by
// ||E_t||_F / lambda_low with E_t = sum_s W_{s-1} Z_s^T = (thetahat_t - theta_*) G_t
// (G_t invertible) and lambda_low <= lambda_min(G_t) taken from the last block
// start (lambda_min(G_t) is nondecreasing in t); only when that bound exceeds b(t)
// is the exact value computed. Both are exact decisions up to rounding.
//
// `evaluate` is called concurrently from several threads: it must be thread-safe.
// It must give b(s) >= 0 or +inf (b < 0 counts as violated by every value);
// NaN throws InputError.

#include <cstdint>
#include <functional>
#include <string>

namespace boundcheck::sim {

enum class BoundQuantity { kStateNorm, kSubsampledStateNorm, kEstimationError };

const char* ToString(BoundQuantity q);

struct BoundCurve {
  std::string name;
  BoundQuantity quantity = BoundQuantity::kStateNorm;
  std::int64_t start = 0;  // first time checked (t, or tau for kSubsampledStateNorm)
  // out[k] = b(first + k) for 0 <= k < count.
  std::function<void(std::int64_t first, std::int64_t count, double* out)> evaluate;

  // A curve from a pointwise function b(s).
  static BoundCurve FromFunction(std::string name, BoundQuantity quantity, std::int64_t start,
                                 std::function<double(std::int64_t)> b);
  static BoundCurve Constant(std::string name, BoundQuantity quantity, std::int64_t start,
                             double level);
};

}  // namespace boundcheck::sim
