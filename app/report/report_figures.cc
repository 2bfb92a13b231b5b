#include "app/report/report_figures.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "app/report/gnuplot_figure.h"
#include "app/report/format.h"
#include "bounds/quantities.h"
#include "lib/errors.h"

namespace boundcheck::report {

namespace fs = std::filesystem;

namespace {

// The points of curves on a t grid at block starts t mod kappa = 0 (|X_t|
// mixes the phases of the kappa-step control block otherwise, and zigzags).
struct BlockStarts {
  std::vector<double> t;
  std::vector<std::vector<double>> y;
};
BlockStarts AtBlockStarts(const std::vector<double>& t,
                          const std::vector<const std::vector<double>*>& ys, int kappa) {
  BlockStarts out;
  out.y.resize(ys.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (static_cast<std::int64_t>(t[i]) % kappa != 0) continue;
    out.t.push_back(t[i]);
    for (std::size_t k = 0; k < ys.size(); ++k) out.y[k].push_back((*ys[k])[i]);
  }
  return out;
}

}  // namespace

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
      o.failed = r.failed;
      o.error = r.error;
    }
    out.push_back(o);
  };
  const double delta = d.problem.delta;
  const std::string qlabel = fmt::format("{:g}", 1.0 - delta);
  const SimulationSummary* s = d.simulation ? &*d.simulation : nullptr;

  // (1) theorem bound vs |Xbar_tau|.
  {
    Figure f{.title = fmt::format(
                 "{}: bound on |X̄_τ| (theorem:stability-bound-all-epsilon) vs simulation",
                 d.problem.name),
             .xlabel = "τ (sub-sampled time; τ = 0 drawn at τ = 1)",
             .ylabel = "|X̄_τ|",
             .log_x = true,
             .log_y = true};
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
      // The panel over the simulated range, linear axes: the simulation is
      // readable there, with the bound's value and limit named (the bound
      // itself is ~ln K there, far above this scale).
      Figure zoom;
      const double tau_h = s->tau.empty() ? 0.0 : s->tau.back();
      const std::optional<double> bound_h = bounds::TheoremBoundAt(d.quantities, delta, tau_h);
      zoom.title = fmt::format(
          "the simulated range τ ≤ {} (linear axes){}", FormatNumber(tau_h),
          bound_h ? fmt::format(": the bound is {} here, off this scale", FormatNumber(*bound_h))
                  : std::string());
      zoom.xlabel = "τ";
      zoom.ylabel = "|X̄_τ|";
      zoom.x_lo = 0.0;
      zoom.x_hi = tau_h;
      zoom.series.push_back({"", s->tau, s->subsampled_median, "lines", 1, 1});
      zoom.series.push_back({"", s->tau, s->subsampled_p90, "lines", 2, 2});
      zoom.series.push_back({"", s->tau, s->subsampled_q, "lines", 4, 3});
      if (d.quantities.bound_limit) {
        zoom.series.push_back({"",
                               {0.0, tau_h},
                               {*d.quantities.bound_limit, *d.quantities.bound_limit},
                               "lines",
                               3,
                               8});
      }
      f.panels.push_back(std::move(zoom));
    }
    draw("fig-subsampled-state", f, skip);
  }
  // (2) e(T) vs the estimation error.
  {
    Figure f{.title = fmt::format("{}: estimation error bound e(T, δ, x_0) (def:e) vs simulation",
                                  d.problem.name),
             .xlabel = "T",
             .ylabel = "‖θ̂_T − θ_*‖",
             .log_x = true,
             .log_y = true};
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
    Figure f{.title = fmt::format("{}: |X_t| at block starts t = κτ over {} trials ({})",
                                  d.problem.name, d.problem.simulation.trials,
                                  d.options.uncontrolled ? "uncontrolled, U_t = 0" : "Algorithm 1"),
             .xlabel = fmt::format("t (block starts only: t mod κ = 0, κ = {})", d.problem.kappa),
             .ylabel = "|X_t|"};
    if (s) {
      const BlockStarts b = AtBlockStarts(s->t, {&s->state_median, &s->state_p90}, d.problem.kappa);
      f.series.push_back({"median", b.t, b.y[0], "lines", 1, 1});
      f.series.push_back({"90th percentile", b.t, b.y[1], "lines", 2, 2});
    }
    draw("fig-state-norm", f, s ? "" : "no simulation");
  }
  // (4) |U_t| against u_max.
  {
    Figure f{.title = fmt::format("{}: |U_t| at block starts over {} trials, against u_max = {}",
                                  d.problem.name, d.problem.simulation.trials,
                                  FormatNumber(d.problem.u_max)),
             .xlabel = fmt::format("t (block starts only: t mod κ = 0, κ = {})", d.problem.kappa),
             .ylabel = "|U_t|"};
    std::string skip;
    if (d.options.uncontrolled) {
      skip = "an uncontrolled run (U_t = 0)";
    } else if (s) {
      f.series.push_back({"largest over the trials", s->control_t, s->control_max, "lines", 1, 2});
      f.series.push_back({"90th percentile", s->control_t, s->control_p90, "lines", 2, 1});
      if (!s->control_t.empty()) {
        f.series.push_back({"u_max",
                            {s->control_t.front(), s->control_t.back()},
                            {d.problem.u_max, d.problem.u_max},
                            "lines",
                            3,
                            7});
      }
    }
    draw("fig-control-norm", f, s ? skip : "no simulation");
  }
  return out;
}

void RequireFiguresMade(const std::vector<FigureOutcome>& figures, const fs::path& target) {
  for (const FigureOutcome& f : figures) {
    if (f.failed) {
      throw InputError(fmt::format("certify: figure {} could not be made ({}); no report was "
                                   "written to '{}'",
                                   f.name, f.error, target.string()));
    }
  }
}

}  // namespace boundcheck::report
