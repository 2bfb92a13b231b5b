#include "app/report/figures.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "app/report/figure.h"

namespace boundcheck::report {

namespace fs = std::filesystem;

std::vector<FigureOutcome> DrawReportFigures(const CertifyData& d, const fs::path& folder) {
  std::vector<FigureOutcome> out;
  const auto draw = [&](const std::string& name, const Figure& fig, const std::string& skip) {
    FigureOutcome o;
    o.name = name;
    o.title = fig.title;
    if (!skip.empty()) {
      o.skipped = true;
      o.error = skip;
    } else {
      const FigureResult r = DrawSvg(fig, (folder / (name + ".svg")).string());
      o.ok = r.ok;
      o.error = r.error;
    }
    out.push_back(o);
  };
  const double delta = d.problem.delta;
  const std::string qlabel = fmt::format("{:g}", 1.0 - delta);
  const SimulationSummary* s = d.simulation ? &*d.simulation : nullptr;

  // (1) theorem bound vs |Xbar_tau|.
  {
    Figure f;
    f.title = fmt::format("{}: bound on |X̄_τ| (theorem:stability-bound-all-epsilon) vs simulation",
                          d.problem.name);
    f.xlabel = "τ (sub-sampled time; τ = 0 drawn at τ = 1)";
    f.ylabel = "|X̄_τ|";
    f.log_x = f.log_y = true;
    if (!d.theorem_bound.x.empty()) {
      f.series.push_back({"bound (holds w.p. ≥ 1-δ at each τ)", d.theorem_bound.x,
                          d.theorem_bound.y, "lines", 1, 7});
      if (d.quantities.bound_limit) {
        f.series.push_back({"limit ln(2/δ) + ln N_3",
                            {d.theorem_bound.x.front(), d.theorem_bound.x.back()},
                            {*d.quantities.bound_limit, *d.quantities.bound_limit},
                            "lines",
                            3,
                            8});
      }
      if (d.quantities.tau0_prime_approx) {
        const double t0 = *d.quantities.tau0_prime_approx;
        f.series.push_back({"τ_0'(ε, δ/2, x_0)",
                            {t0, t0},
                            {*std::min_element(d.theorem_bound.y.begin(), d.theorem_bound.y.end()),
                             d.theorem_bound.y.front()},
                            "lines",
                            5,
                            5});
      }
    }
    std::string skip;
    if (d.options.uncontrolled) {
      skip = "an uncontrolled run (U_t = 0): the bound is about Algorithm 1";
    } else if (s) {
      f.series.push_back({"median", s->tau, s->subsampled_median, "lines", 1, 1});
      f.series.push_back({"90th percentile", s->tau, s->subsampled_p90, "lines", 2, 2});
      f.series.push_back({qlabel + "-quantile (1-δ)", s->tau, s->subsampled_q, "lines", 4, 3});
    }
    draw("fig-subsampled-state", f, skip);
  }
  // (2) e(T) vs the estimation error.
  {
    Figure f;
    f.title = fmt::format("{}: estimation error bound e(T, δ, x_0) (def:e) vs simulation",
                          d.problem.name);
    f.xlabel = "T";
    f.ylabel = "‖θ̂_T − θ_*‖";
    f.log_x = f.log_y = true;
    if (!d.estimation_bound.x.empty()) {
      f.series.push_back({"e(T, δ, x_0) (claimed for T ≥ T_0)", d.estimation_bound.x,
                          d.estimation_bound.y, "lines", 1, 7});
    }
    if (d.quantities.T0 && !d.estimation_bound.y.empty()) {
      const auto [lo, hi] =
          std::minmax_element(d.estimation_bound.y.begin(), d.estimation_bound.y.end());
      double ymin = *lo;
      if (s) {
        for (double v : s->estimation_q) {
          if (std::isfinite(v) && v > 0) ymin = std::min(ymin, v);
        }
      }
      const double T0 = static_cast<double>(*d.quantities.T0);
      f.series.push_back({"T_0(δ, x_0)", {T0, T0}, {ymin, *hi}, "lines", 3, 8});
    }
    std::string skip;
    if (d.options.uncontrolled) {
      skip = "an uncontrolled run (U_t = 0): the bound is about Algorithm 1";
    } else if (s) {
      f.series.push_back({qlabel + "-quantile (1-δ) of ‖θ̂_T − θ_*‖", s->estimation_t,
                          s->estimation_q, "lines", 1, 3});
    }
    draw("fig-estimation-error", f, skip);
  }
  // (3) |X_t|, as in sec:sim.
  {
    Figure f;
    f.title =
        fmt::format("{}: |X_t| over {} trials ({})", d.problem.name, d.problem.simulation.trials,
                    d.options.uncontrolled ? "uncontrolled, U_t = 0" : "Algorithm 1");
    f.xlabel = "t";
    f.ylabel = "|X_t|";
    if (s) {
      f.series.push_back({"median", s->t, s->state_median, "lines", 1, 1});
      f.series.push_back({"90th percentile", s->t, s->state_p90, "lines", 2, 2});
    }
    draw("fig-state-norm", f, s ? "" : "no simulation");
  }
  return out;
}

}  // namespace boundcheck::report
