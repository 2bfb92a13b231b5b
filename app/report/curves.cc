#include "app/report/curves.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "bounds/estim_bound_all_time.h"

namespace boundcheck::report {

namespace {

// Points per decade of the bound curves' log grids: smooth enough on a
// 800-pixel figure spanning ~20 decades.
constexpr int kBoundGridPointsPerDecade = 10;
// The Theorem 2 bound is drawn out to this multiple of tau_0' (it reaches its
// limit near (ln K - ln N3) / -ln lambda, a small multiple of tau_0').
constexpr double kBoundCurveTauFactor = 1e3;
// e(T) is drawn out to this multiple of T_0 (or the horizon, if larger).
constexpr double kEstimationCurveT0Factor = 100.0;

}  // namespace

std::vector<double> LogGrid(double lo, double hi, int per_decade) {
  std::vector<double> out{lo};
  const int k0 = static_cast<int>(std::ceil(std::log10(lo) * per_decade));
  const int k1 = static_cast<int>(std::floor(std::log10(hi) * per_decade));
  for (int k = k0; k <= k1; ++k) {
    const double v = std::pow(10.0, static_cast<double>(k) / per_decade);
    if (v > lo && v < hi) out.push_back(v);
  }
  out.push_back(hi);
  return out;
}

Curve TheoremBoundCurve(const bounds::Quantities& q, double delta) {
  Curve c;
  if (!bounds::TheoremBoundAt(q, delta, 0.0) || !q.tau0_prime_approx || !q.lambda || !q.log_K ||
      !q.log_N3) {
    return c;
  }
  const double tau_max = std::max(10.0, kBoundCurveTauFactor * *q.tau0_prime_approx);
  std::vector<double> taus = LogGrid(1.0, tau_max, kBoundGridPointsPerDecade);
  // Where K lambda^tau = N3: the bound falls from ~ln K to its limit there,
  // within a relative width far below one decade; resolve it.
  const double tau_c = (*q.log_K - *q.log_N3) / -std::log(*q.lambda);
  if (std::isfinite(tau_c) && tau_c > 1.0 && tau_c < tau_max) {
    for (int j = 1; j <= 32; ++j) {
      const double r = std::pow(10.0, -0.5 * j);
      taus.push_back(tau_c * (1.0 - r));
      taus.push_back(tau_c * (1.0 + r));
    }
    taus.push_back(tau_c);
  }
  std::sort(taus.begin(), taus.end());
  taus.erase(std::unique(taus.begin(), taus.end()), taus.end());
  // tau = 0 is drawn at x = 1 (log axis); tau = 1 itself is then left out.
  c.x.push_back(1.0);
  c.y.push_back(*bounds::TheoremBoundAt(q, delta, 0.0));
  for (double tau : taus) {
    if (tau <= 1.0) continue;
    const std::optional<double> b = bounds::TheoremBoundAt(q, delta, tau);
    if (b) {
      c.x.push_back(tau);
      c.y.push_back(*b);
    }
  }
  return c;
}

Curve EstimationBoundCurve(const Problem& p, const bounds::Quantities& q, std::int64_t horizon,
                           std::string* missing) {
  Curve c;
  if (!q.bmsb_k || !q.bmsb_p || !q.Gamma_sb) {
    *missing = "no BMSB constants (assump:bmsb): e(T, δ, x0) of def:e is undefined";
    return c;
  }
  if (!q.subgaussian_proxy) {
    *missing =
        "W has no sub-Gaussian variance proxy (assump:disturbance): e(T, δ, x0) is undefined";
    return c;
  }
  const bounds::EstimationInputs in = *bounds::EstimationInputsOf(p, q);
  double t_max = static_cast<double>(std::max<std::int64_t>(horizon, 10));
  if (q.T0) t_max = std::max(t_max, kEstimationCurveT0Factor * static_cast<double>(*q.T0));
  std::vector<double> ts = LogGrid(1.0, t_max, kBoundGridPointsPerDecade);
  if (q.T0) ts.push_back(static_cast<double>(*q.T0));
  ts.push_back(static_cast<double>(horizon));
  std::sort(ts.begin(), ts.end());
  ts.erase(std::unique(ts.begin(), ts.end()), ts.end());
  for (double T : ts) {
    c.x.push_back(T);
    c.y.push_back(bounds::E(T, p.delta, in));
  }
  return c;
}

std::optional<double> TauWithinOfLimit(const bounds::Quantities& q, double gap) {
  if (!q.log_K || !q.log_N3 || !q.lambda) return std::nullopt;
  return (*q.log_K - *q.log_N3 - std::log(std::exp(gap) - 1.0)) / -std::log(*q.lambda);
}

Approach ClosestApproach(const std::vector<double>& x, const std::vector<double>& observed,
                         const std::function<std::optional<double>(double)>& bound) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Approach best{kNaN, kNaN};
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::optional<double> b = bound(x[i]);
    if (!b || !(*b > 0) || !std::isfinite(observed[i])) continue;
    const double r = observed[i] / *b;
    if (std::isnan(best.ratio) || r > best.ratio) {
      best.ratio = r;
      best.at = x[i];
    }
  }
  return best;
}

}  // namespace boundcheck::report
