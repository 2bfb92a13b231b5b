#pragma once
// A failed computation must never look like a success: a Monte Carlo whose
// state, control or estimate became non-finite (an overflow, 0/0 from an
// estimate that blew up) would otherwise be summarised as quantiles of NaN
// and reported. The check runs on the collected statistics, not in the
// kernels: NaN and infinity propagate through the closed loop (X_{t+1} =
// A X_t + B U_t + W_t, U from sat_D(-g X)), so a trial that went non-finite
// at any step shows it at the next grid time and at t = T, and scanning the
// Result costs O(trials x grid), nothing per step.

#include <cstdint>
#include <string>

#include "lib/errors.h"
#include "lib/sim/simulator.h"

namespace boundcheck::sim {

// The first non-finite statistic of a run: the trial in which it appeared
// earliest (lowest trial index among equals) and the grid time.
class NonFiniteError : public NumericalError {
 public:
  NonFiniteError(const std::string& message, std::string quantity, std::int64_t trial,
                 std::int64_t t, double value)
      : NumericalError(message, value), quantity_(std::move(quantity)), trial_(trial), t_(t) {}
  const std::string& quantity() const { return quantity_; }  // "|X_t|", "max_t |U_t|", ...
  std::int64_t trial() const { return trial_; }               // absolute trial index
  std::int64_t t() const { return t_; }                       // grid time (plant steps)

 private:
  std::string quantity_;
  std::int64_t trial_, t_;
};

// Throws NonFiniteError when any |X_t|, |Xbar_tau|, max |U_t| or (t >= 1)
// estimation error of `r` is NaN or infinite. Deterministic: depends on the
// Result only (not on threads or shards).
void RequireFinite(const Result& r);

}  // namespace boundcheck::sim
