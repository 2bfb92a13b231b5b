#include "lib/sim/finite_check.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace boundcheck::sim {

void RequireFinite(const Result& r) {
  const std::int64_t count = r.count();
  struct First {
    std::int64_t t = std::numeric_limits<std::int64_t>::max();
    std::int64_t trial = -1;
    std::string quantity;
    double value = 0.0;
  } first;
  const auto note = [&](const char* quantity, std::int64_t t, std::int64_t i, double v) {
    const std::int64_t trial = r.trials_from + i;
    if (t < first.t || (t == first.t && trial < first.trial)) first = {t, trial, quantity, v};
  };
  // Grid-major layout (simulator.h): the first grid point with a non-finite
  // value of some trial is the earliest time for that trial.
  const auto scan = [&](const std::vector<double>& values, const std::vector<std::int64_t>& grid,
                        std::int64_t step, std::size_t from_g, const char* quantity) {
    if (values.empty()) return;
    // First one linear pass over the grid-major array (the common all-finite case
    // costs a read of it); the trial-major search below only if it finds something.
    bool all_finite = true;
    for (std::size_t k = from_g * static_cast<std::size_t>(count); k < values.size(); ++k) {
      all_finite &= std::isfinite(values[k]);
    }
    if (all_finite) return;
    for (std::int64_t i = 0; i < count; ++i) {
      for (std::size_t g = from_g; g < grid.size(); ++g) {
        const double v = values[g * static_cast<std::size_t>(count) + static_cast<std::size_t>(i)];
        if (!std::isfinite(v)) {
          note(quantity, grid[g] * step, i, v);
          break;
        }
      }
    }
  };
  scan(r.state_norm, r.t_grid, 1, 0, "|X_t|");
  scan(r.subsampled_norm, r.tau_grid, r.kappa, 0, "|Xbar_tau| = |X_{kappa tau}|");
  // NaN at t = 0 by definition (no estimate yet): from the second grid point on.
  scan(r.estimation_error, r.t_grid, 1, 1, "the estimation error ||thetahat_t - theta_*||");
  for (std::int64_t i = 0; i < count; ++i) {
    const double v = r.max_control_norm[static_cast<std::size_t>(i)];
    if (!std::isfinite(v)) note("max_t |U_t|", r.horizon, i, v);
  }
  if (first.trial < 0) return;
  throw NonFiniteError(fmt::format("{} of trial {} is {} at t = {} (seed {}, horizon {}, mode {}); "
                                   "no statistic of this run can be trusted",
                                   first.quantity, first.trial, first.value, first.t, r.seed,
                                   r.horizon, ToString(r.mode)),
                       first.quantity, first.trial, first.t, first.value);
}

}  // namespace boundcheck::sim
