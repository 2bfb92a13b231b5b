#pragma once
// The paper's bound curves as the report draws them: a bound evaluated on a
// grid, and the few derived points the report states about them (where the
// Theorem 2 bound reaches its limit, the closest approach of a simulated
// curve to a bound). The formulas are those of bounds/ (cited below); this
// file only chooses the grids.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bounds/quantities.h"
#include "lib/problem.h"

namespace boundcheck::report {

// A curve of the paper's bounds, evaluated on a grid.
struct Curve {
  std::vector<double> x, y;
};

// Log grid 10^(k/per_decade) on [lo, hi], plus lo and hi.
std::vector<double> LogGrid(double lo, double hi, int per_decade);

// The Theorem 2 bound ln(2/delta) + ln(K(eps, delta/2, x0) lambda^tau + N3)
// (eqn:cor-stability-bound-all-epsilon-main-bound, bounds::TheoremBoundAt) on a
// log grid of tau from 0 to ~1e3 tau_0' (x: tau, with tau = 0 at x = 1), with
// the fall near K lambda^tau = N3 resolved; empty when undefined.
Curve TheoremBoundCurve(const bounds::Quantities& q, double delta);

// e(T, delta, x0) (def:e, bounds::E) on a log grid of T from 1 to
// max(horizon, 100 T_0), with T_0 and the horizon on the grid; empty (and
// `*missing` says why) when undefined.
Curve EstimationBoundCurve(const Problem& p, const bounds::Quantities& q, std::int64_t horizon,
                           std::string* missing);

// The smallest tau from which the Theorem 2 bound is within `gap` of its limit
// ln(2/delta) + ln N3: K lambda^tau <= (e^gap - 1) N3, i.e.
// tau = (ln K - ln N3 - ln(e^gap - 1)) / -ln lambda (real, not rounded up);
// nullopt when ln K, ln N3 or lambda is undefined.
std::optional<double> TauWithinOfLimit(const bounds::Quantities& q, double gap);

// The largest ratio observed[i] / bound(x[i]) over the points where the bound
// is defined and positive, and where it is attained (NaN when there is none).
struct Approach {
  double ratio;
  double at;
};
Approach ClosestApproach(const std::vector<double>& x, const std::vector<double>& observed,
                         const std::function<std::optional<double>(double)>& bound);

}  // namespace boundcheck::report
