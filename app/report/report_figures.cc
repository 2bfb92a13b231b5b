#include "app/report/report_figures.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "app/report/gnuplot_figure.h"
#include "app/report/format.h"
#include "app/report/sections.h"
#include "bounds/quantities.h"
#include "lib/paper_numbers.h"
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

// Times on a log axis up to t_hi: t = 0 drawn at ZeroOnLogAxis(t_hi), where the
// axis has a tic "0" (LogTimeAxis).
std::vector<double> AtZeroOfLogAxis(std::vector<double> t, double t_hi) {
  for (double& v : t) {
    if (v == 0.0) v = ZeroOnLogAxis(t_hi);
  }
  return t;
}

// A panel on a log time axis from t = 0 (drawn at ZeroOnLogAxis(t_hi)) to t_hi.
void LogTimeAxis(Figure& f, double t_hi) {
  f.log_x = true;
  f.x_tics.push_back({ZeroOnLogAxis(t_hi), "0"});
  f.x_lo = ZeroOnLogAxis(t_hi);
  f.x_hi = std::max(t_hi, 1.0);
}

double Last(const std::vector<double>& v) { return v.empty() ? 1.0 : v.back(); }

// The bound of theorem:stability-bound-all-epsilon counts as vacuous (shaded in
// fig-subsampled-state) where it exceeds this multiple of its limit ln(2/δ) + ln N_3:
// there it is the K λ^τ term's, orders of magnitude above any state the loop reaches.
constexpr double kVacuousFactor = 1e3;

// At most this many components of X_t and of U_t are drawn in fig-trajectories.
constexpr int kTrajectoryComponents = 4;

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

  // (1) theorem bound vs |Xbar_tau|: both on one doubly logarithmic y axis
  // (log10(log10(1 + y)), gnuplot_figure.h), so that a bound of ~10^17 and
  // quantiles of ~0.3 are both curves; τ on a log axis from τ = 0.
  const std::string theorem = CiteLabel("theorem:stability-bound-all-epsilon");
  {
    Figure f{.title = fmt::format("{}: bound on |X̄_τ| ({}) vs simulation", d.problem.name,
                                  theorem),
             .xlabel = "τ (sub-sampled time t = κτ; log scale)",
             .ylabel = "|X̄_τ| (axis: log log(1 + |X̄_τ|))",
             .log_log_y = true};
    const Curve& b = d.theorem_bound;
    std::vector<double> bx, by;
    if (!b.x.empty()) {
      // The curve has τ = 0 at x = 1 (curves.h); here τ = 0 is at ZeroOnLogAxis
      // and τ = 1 is a point of its own.
      const double zero = ZeroOnLogAxis(b.x.back());
      bx.push_back(zero);
      by.push_back(b.y.front());
      if (const std::optional<double> at1 = bounds::TheoremBoundAt(d.quantities, delta, 1.0)) {
        bx.push_back(1.0);
        by.push_back(*at1);
      }
      bx.insert(bx.end(), b.x.begin() + 1, b.x.end());
      by.insert(by.end(), b.y.begin() + 1, b.y.end());
      LogTimeAxis(f, bx.back());
      f.series.push_back({"bound (holds w.p. ≥ 1-δ at each τ)", bx, by, "lines", 1, 7});
      if (d.quantities.bound_limit) {
        const double limit = *d.quantities.bound_limit;
        f.series.push_back(
            {"limit ln(2/δ) + ln N_3", {bx.front(), bx.back()}, {limit, limit}, "lines", 3, 8});
        // The vacuous part: τ from 0 to the last grid point where the bound is
        // above kVacuousFactor times its limit (it falls with τ).
        double vacuous_to = 0.0;
        for (std::size_t i = 0; i < bx.size(); ++i) {
          if (by[i] > kVacuousFactor * limit) vacuous_to = bx[i];
        }
        if (vacuous_to > bx.front()) {
          f.bands.push_back({bx.front(), vacuous_to,
                             fmt::format("shaded: the bound exceeds {} × its limit (vacuous)",
                                         FormatNumber(kVacuousFactor))});
        }
      }
      if (d.quantities.tau0_prime_approx) {
        const double t0 = *d.quantities.tau0_prime_approx;
        f.series.push_back({"τ_0'(ε, δ/2, x_0)",
                            {t0, t0},
                            {*std::min_element(by.begin(), by.end()), by.front()},
                            "lines",
                            5,
                            5});
      }
    } else if (s && !s->tau.empty()) {
      LogTimeAxis(f, s->tau.back());
    }
    std::string skip;
    if (d.options.uncontrolled) {
      skip = "an uncontrolled run (U_t = 0): the bound is about Algorithm 1";
    } else if (s) {
      const std::vector<double> tau = AtZeroOfLogAxis(s->tau, f.log_x ? f.x_hi : Last(s->tau));
      f.series.push_back({"median", tau, s->subsampled_median, "lines", 1, 1});
      f.series.push_back({"90th percentile", tau, s->subsampled_p90, "lines", 2, 2});
      f.series.push_back({qlabel + "-quantile (1-δ)", tau, s->subsampled_q, "lines", 4, 3});
      // The panel over the simulated range, linear |X̄_τ|: the simulation in
      // detail, with the bound's value there named and its limit drawn.
      Figure zoom;
      const double tau_h = s->tau.empty() ? 1.0 : s->tau.back();
      const std::optional<double> bound_h = bounds::TheoremBoundAt(d.quantities, delta, tau_h);
      zoom.title = fmt::format(
          "the simulated range τ ≤ {} (linear |X̄_τ|){}", FormatNumber(tau_h),
          bound_h ? fmt::format(": the bound is {} at τ = {}, off this scale", FormatNumber(*bound_h),
                                FormatNumber(tau_h))
                  : std::string());
      zoom.xlabel = "τ (log scale)";
      zoom.ylabel = "|X̄_τ|";
      LogTimeAxis(zoom, tau_h);
      const std::vector<double> ztau = AtZeroOfLogAxis(s->tau, tau_h);
      zoom.series.push_back({"", ztau, s->subsampled_median, "lines", 1, 1});
      zoom.series.push_back({"", ztau, s->subsampled_p90, "lines", 2, 2});
      zoom.series.push_back({"", ztau, s->subsampled_q, "lines", 4, 3});
      if (d.quantities.bound_limit) {
        zoom.series.push_back({"",
                               {zoom.x_lo, tau_h},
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
             .xlabel = fmt::format("t (log scale; block starts only: t mod κ = 0, κ = {})",
                                   d.problem.kappa),
             .ylabel = "|X_t|"};
    if (s) {
      const BlockStarts b = AtBlockStarts(s->t, {&s->state_median, &s->state_p90}, d.problem.kappa);
      const std::vector<double> t = AtZeroOfLogAxis(b.t, Last(b.t));
      if (!t.empty()) LogTimeAxis(f, t.back());
      f.series.push_back({"median", t, b.y[0], "lines", 1, 1});
      f.series.push_back({"90th percentile", t, b.y[1], "lines", 2, 2});
    }
    draw("fig-state-norm", f, s ? "" : "no simulation");
  }
  // (4) |U_t| against u_max.
  {
    Figure f{.title = fmt::format("{}: |U_t| at block starts over {} trials, against u_max = {}",
                                  d.problem.name, d.problem.simulation.trials,
                                  FormatNumber(d.problem.u_max)),
             .xlabel = fmt::format("t (log scale; block starts only: t mod κ = 0, κ = {})",
                                   d.problem.kappa),
             .ylabel = "|U_t|"};
    std::string skip;
    if (d.options.uncontrolled) {
      skip = "an uncontrolled run (U_t = 0)";
    } else if (s) {
      const std::vector<double> t = AtZeroOfLogAxis(s->control_t, Last(s->control_t));
      if (!t.empty()) LogTimeAxis(f, t.back());
      f.series.push_back({"largest over the trials", t, s->control_max, "lines", 1, 2});
      f.series.push_back({"90th percentile", t, s->control_p90, "lines", 2, 1});
      if (!t.empty()) {
        f.series.push_back({"u_max",
                            {t.front(), t.back()},
                            {d.problem.u_max, d.problem.u_max},
                            "lines",
                            3,
                            7});
      }
    }
    draw("fig-control-norm", f, s ? skip : "no simulation");
  }
  // (5) sample trajectories: X_t, U_t against ±u_max, the fraction of blocks saturated.
  {
    const std::vector<SampleTrajectory>& tr = d.trajectories;
    std::string trials;
    for (const SampleTrajectory& one : tr) trials += (trials.empty() ? "" : ", ") + std::to_string(one.trial);
    const int n = static_cast<int>(d.problem.n()), m = static_cast<int>(d.problem.m());
    const auto components = [](int count) {
      return count <= kTrajectoryComponents
                 ? std::string()
                 : fmt::format(" (components 1-{} of {})", kTrajectoryComponents, count);
    };
    Figure f{.title = fmt::format("{}: X_t of trials {} ({}){}", d.problem.name, trials,
                                  ModeName(d), components(n)),
             .xlabel = "t (log scale)",
             .ylabel = "X_t (components)"};
    Figure u{.title = fmt::format("U_t of the same trials against ±u_max = ±{}{}",
                                  FormatNumber(d.problem.u_max), components(m)),
             .xlabel = "t (log scale)",
             .ylabel = "U_t (components)"};
    Figure sat{.title = fmt::format(
                   "the fraction of blocks 0..τ in which the CE input was saturated "
                   "(|ū_τ| = D = u_max - C = {})",
                   FormatNumber(d.problem.D())),
               .xlabel = "τ (block t = κτ; log scale)",
               .ylabel = "fraction saturated",
               .y_lo = 0.0,
               .y_hi = 1.05};
    const int dashes[kTrajectoryComponents] = {1, 2, 4, 5};
    for (std::size_t k = 0; k < tr.size(); ++k) {
      const SampleTrajectory& one = tr[k];
      const std::vector<double> t = AtZeroOfLogAxis(one.t, Last(one.t));
      const std::vector<double> tau = AtZeroOfLogAxis(one.tau, Last(one.tau));
      const int color = static_cast<int>(k % 6) + 1;
      for (int i = 0; i < std::min(n, kTrajectoryComponents) && i < static_cast<int>(one.x.size()); ++i) {
        f.series.push_back({fmt::format("trial {}: X_t,{}", one.trial, i + 1), t,
                            one.x[static_cast<std::size_t>(i)], "lines", dashes[i], color});
      }
      for (int j = 0; j < std::min(m, kTrajectoryComponents) && j < static_cast<int>(one.u.size()); ++j) {
        u.series.push_back({fmt::format("trial {}: U_t,{}", one.trial, j + 1), t,
                            one.u[static_cast<std::size_t>(j)], "lines", dashes[j], color});
      }
      sat.series.push_back({fmt::format("trial {} ({} of {} blocks)", one.trial,
                                        one.saturated_blocks, one.blocks),
                            tau, one.saturated_fraction, "lines", 1, color});
      if (k == 0) {
        LogTimeAxis(f, t.back());
        LogTimeAxis(u, t.back());
        LogTimeAxis(sat, Last(one.tau));
      }
    }
    if (!tr.empty()) {
      const double t_hi = u.x_hi;
      u.series.push_back({"±u_max", {u.x_lo, t_hi}, {d.problem.u_max, d.problem.u_max},
                          "lines", 3, 7});
      u.series.push_back({"", {u.x_lo, t_hi}, {-d.problem.u_max, -d.problem.u_max},
                          "lines", 3, 7});
      // ±u_max inside the frame, not on it.
      constexpr double kUMaxRoom = 1.15;
      u.y_lo = -kUMaxRoom * d.problem.u_max;
      u.y_hi = kUMaxRoom * d.problem.u_max;
      f.panels.push_back(std::move(u));
      f.panels.push_back(std::move(sat));
    }
    std::string skip;
    if (d.options.uncontrolled) {
      skip = "an uncontrolled run (U_t = 0)";
    } else if (tr.empty()) {
      skip = "no trial was replayed";
    }
    draw("fig-trajectories", f, skip);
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
