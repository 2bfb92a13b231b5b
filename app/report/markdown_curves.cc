// Section "Bound curves" of report.md (sections.h): the paper's bounds
// against the simulation, one subsection per figure.
#include <fmt/format.h>

#include <cmath>

#include "app/report/format.h"
#include "app/report/sections.h"
#include "app/report/verdict.h"
#include "bounds/estim_bound_all_time.h"

namespace boundcheck::report {

namespace {

// "Within 1 of its limit": the distance (in units of |Xbar_tau|) at which the
// report says the Theorem 2 bound has reached its limit.
constexpr double kNearLimitGap = 1.0;

}  // namespace

void RenderBoundCurves(const SectionInput& in, MarkdownOut& out) {
  const Problem& p = in.data.problem;
  out.Line(
      fmt::format("Quantiles are across the {} simulated trials (exact order statistics: the "
                  "inverse empirical CDF, lib/quantile.h); (1 − δ) = {}.",
                  p.simulation.trials, FormatNumber(1.0 - p.delta)));
  out.Line();
}

void RenderStabilityBound(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  const Problem& p = d.problem;
  const bounds::Quantities& q = d.quantities;
  const SimulationSummary* s = d.simulation ? &*d.simulation : nullptr;
  out.Line(
      "theorem:stability-bound-all-epsilon: for each fixed τ ≥ 0, with probability at least "
      "1 − δ, |X̄_τ| < ln(2/δ) + ln(K(ε, δ/2, x_0) λ(ε)^τ + N_3) "
      "(eqn:cor-stability-bound-all-epsilon-main-bound; per τ, not uniformly in τ: ERRATA F14). "
      "Log axes: τ = 0 is drawn at τ = 1. The bound is drawn out to ~10³ τ_0', beyond the point "
      "where it reaches its limit.");
  out.Line();
  RenderFigure(in, "fig-subsampled-state", out);
  if (!d.theorem_bound.x.empty()) {
    out.Line(fmt::format("- bound at τ = 0: {}; limit: {}; τ_0' = {}", Opt(q.bound_sup),
                         Opt(q.bound_limit), Tau0Text(q)));
    if (const std::optional<double> tau_near = TauWithinOfLimit(q, kNearLimitGap)) {
      out.Line(fmt::format(
          "- the bound is within 1 of its limit for τ ≥ {} (= {} τ_0')", FormatNumber(*tau_near),
          q.tau0_prime_approx ? FormatNumber(*tau_near / *q.tau0_prime_approx) : "—"));
    }
    if (s && !d.options.uncontrolled) {
      const Approach a = ClosestApproach(s->tau, s->subsampled_q, [&](double tau) {
        return bounds::TheoremBoundAt(q, p.delta, tau);
      });
      out.Line(
          fmt::format("- simulated τ ≤ {}: the largest ratio of the (1 − δ)-quantile of |X̄_τ| to "
                      "the bound is {} (at τ = {}); the bound held there with a factor {} to spare",
                      p.simulation.horizon / p.kappa, FormatNumber(a.ratio), FormatNumber(a.at),
                      FormatNumber(1.0 / a.ratio)));
    }
  } else {
    out.Line(fmt::format(
        "The bound is undefined for this plant{}; the figure shows the simulation only.",
        q.TheoremApplies() ? "" : " (" + FailingAssumptionsSentence(q) + ")"));
    out.Line();
  }
  if (s && !d.options.uncontrolled) {
    const std::size_t last = s->tau.size() - 1;
    out.Line(fmt::format("- |X̄_τ| at τ = {}: median {}, 90th percentile {}, (1 − δ)-quantile {}",
                         FormatNumber(s->tau[last]), FormatNumber(s->subsampled_median[last]),
                         FormatNumber(s->subsampled_p90[last]),
                         FormatNumber(s->subsampled_q[last])));
  }
  out.Line();
}

void RenderEstimationBound(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  const Problem& p = d.problem;
  const bounds::Quantities& q = d.quantities;
  const SimulationSummary* s = d.simulation ? &*d.simulation : nullptr;
  out.Line(
      "prop:estim-bound-all-time: with probability at least 1 − δ, ‖θ̂_T − θ_*‖ ≤ e(T, δ, x_0) "
      "(def:e) for all T ≥ T_0(δ, x_0) (def:T_0). e is drawn for every T ≥ 1; the claim covers "
      "T ≥ T_0 only.");
  out.Line();
  RenderFigure(in, "fig-estimation-error", out);
  if (!d.estimation_bound.x.empty()) {
    out.Line(fmt::format("- T_0(δ, x_0) = {}; e(T_0, δ, x_0) = {}", Opt(q.T0), Opt(q.e_at_T0)));
  } else {
    out.Line("- e(T, δ, x_0) is undefined: " + d.estimation_bound_missing);
  }
  if (s && !s->estimation_t.empty() && !d.options.uncontrolled) {
    const std::size_t last = s->estimation_t.size() - 1;
    const double T_last = s->estimation_t[last];
    std::string e_text;
    for (std::size_t i = 0; i < d.estimation_bound.x.size(); ++i) {
      if (d.estimation_bound.x[i] == T_last) {
        e_text = fmt::format(", e(T, δ, x_0) = {}", FormatNumber(d.estimation_bound.y[i]));
      }
    }
    out.Line(fmt::format("- at T = {}: (1 − δ)-quantile of ‖θ̂_T − θ_*‖ = {}{}",
                         FormatNumber(T_last), FormatNumber(s->estimation_q[last]), e_text));
    if (q.T0 && static_cast<double>(*q.T0) > static_cast<double>(p.simulation.horizon)) {
      out.Line(
          fmt::format("- the simulated horizon T = {} ends before T_0 = {}: the proposition claims "
                      "nothing inside it (e is drawn for comparison)",
                      p.simulation.horizon, *q.T0));
    }
  }
  out.Line();
}

void RenderStateNorm(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  const Problem& p = d.problem;
  const SimulationSummary* s = d.simulation ? &*d.simulation : nullptr;
  out.Line(
      fmt::format("The median and 90th percentile of |X_t| over {} trials, {} — the statistics of "
                  "the paper's fig:median-90-plots. The figure samples block starts only "
                  "(t mod κ = 0, κ = {}): within a κ-step control block |X_t| depends on the "
                  "phase, and mixing phases draws a zigzag. The second figure is |U_t| at block "
                  "starts (largest over the trials and 90th percentile) against u_max.",
                  p.simulation.trials, ModeName(d), p.kappa));
  out.Line();
  RenderFigure(in, "fig-state-norm", out);
  if (s) {
    out.Line("| t | median \\|X_t\\| | 90th percentile |");
    out.Line("| --- | --- | --- |");
    for (std::size_t g = 0; g < s->t.size(); ++g) {
      const double t = s->t[g];
      const double l = t > 0 ? std::log10(t) : 0.0;
      // A grid time is a power of ten up to the rounding of log10.
      constexpr double kLog10Rounding = 1e-12;
      const bool decade = t == 0 || std::abs(l - std::round(l)) < kLog10Rounding;
      if (decade || g + 1 == s->t.size()) {
        out.Line(fmt::format("| {} | {} | {} |", FormatNumber(t), FormatNumber(s->state_median[g]),
                             FormatNumber(s->state_p90[g])));
      }
    }
    out.Line();
    out.Line(fmt::format("The largest |U_t| over all trials and times was {} (u_max = {}).",
                         FormatNumber(s->max_control_norm), FormatNumber(p.u_max)));
    out.Line();
    RenderFigure(in, "fig-control-norm", out);
  }
}

}  // namespace boundcheck::report
