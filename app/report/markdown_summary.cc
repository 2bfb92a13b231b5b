// Section "Summary" of report.md (sections.h): the verdict in one sentence,
// what it guarantees for this plant in words, the numbers that matter, the
// honest comparison with the simulation, and the assumption closest to failing.
#include <fmt/format.h>

#include <cmath>

#include "app/report/format.h"
#include "app/report/markdown_ledger.h"
#include "app/report/plan.h"
#include "app/report/sections.h"
#include "app/report/verdict.h"
#include "lib/errors.h"

namespace boundcheck::report {

namespace {

// "Informative": the bound within this distance of its limit (as in the
// stability-bound section, curves.h TauWithinOfLimit).
constexpr double kInformativeGap = 1.0;

struct Closest {
  const bounds::AssumptionStatus* assumption = nullptr;
  double relative = 0.0;  // margin / the threshold it is measured against
  std::string threshold;  // what the margin is relative to, in words
};

// The assumption of the theorem closest to failing, by its margin relative to the
// quantity it is measured against (margins of different assumptions have different
// units): the row's scale (bounds/assumptions.h). Assumptions without a margin or a
// scale (assump:exciting-noise holds by construction) are not compared.
Closest ClosestToFailing(const bounds::Quantities& q) {
  Closest best;
  for (const auto& a : q.assumptions) {
    const bounds::Assumption* row = bounds::FindAssumptionRow(a.id);
    if (row == nullptr || !bounds::Needs(*row, bounds::kTheoremResult) || !a.margin ||
        row->scale == nullptr) {
      continue;
    }
    const double scale = row->scale(q);
    if (!(scale > 0.0)) continue;
    const double r = *a.margin / scale;
    if (best.assumption == nullptr || r < best.relative) {
      best = {&a, r, std::string(row->scale_text)};
    }
  }
  return best;
}

}  // namespace

void RenderSummary(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  const Problem& p = d.problem;
  const bounds::Quantities& q = d.quantities;
  const SimulationSummary* s = d.simulation ? &*d.simulation : nullptr;
  const int code = ExitCodeOf(d);
  const std::string conf = FormatNumber(1.0 - p.delta);

  // 1. The verdict in one sentence.
  if (code == kExitOk) {
    out.Line(fmt::format(
        "**Certified.** Every assumption of the paper's theorem holds for this plant at its own "
        "δ = {} and ε = {}, and no check of the claims as corrected by the errata failed.",
        FormatNumber(p.delta), Opt(q.epsilon)));
  } else if (code == kExitCheckFailed) {
    out.Line(
        "**Check failed.** At least one claim of the paper, as corrected by the errata, was "
        "refuted on this plant (or a negative control given with --perturb worked): see the "
        "table of " +
        SectionLink(kChecksSection) + ".");
  } else if (code == kExitNumerical) {
    out.Line(
        "**Not certified: a numerical failure.** A check ended in a numerical failure, so its "
        "verdict is unknown and the run is incomplete: see the table of " +
        SectionLink(kChecksSection) + ".");
  } else {
    out.Line(fmt::format(
        "**Not certified: the theorem does not apply to this plant** ({}). The paper guarantees "
        "nothing for it; what Algorithm 1 did is in the simulation below.",
        FailingAssumptionsSentence(q)));
  }
  out.Line();

  // 2. What it guarantees, in words.
  if (q.TheoremApplies()) {
    out.Line(fmt::format(
        "What this guarantees: run Algorithm 1 on this plant from x_0 = {}. Then at every fixed "
        "block time τ (step t = κτ = {}τ), with probability at least {}, the state satisfies "
        "|X_κτ| < ln(2/δ) + ln(K λ^τ + N_3) (theorem:stability-bound-all-epsilon; for each τ "
        "separately, not for all τ at once: ERRATA F14): the state is bounded in probability, "
        "forever, whatever the learning does. And with probability at least {}, from step "
        "T_0 = {} on the estimate of (A, B) stays within e(T, δ, x_0) of the truth "
        "(prop:estim-bound-all-time).",
        FormatVector(p.x0), p.kappa, conf, conf, Opt(q.T0)));
    out.Line();
  }

  // 3. The numbers that matter, with the comparison.
  out.Line("| number | value |");
  out.Line("| --- | --- |");
  out.Line(fmt::format("| T_0(δ, x_0): steps before the estimation bound holds (def:T_0) | {} |",
                       Opt(q.T0)));
  out.Line(
      fmt::format("| τ_0'(ε, δ/2, x_0): block times before the bound falls (def:tau_0') | {} |",
                  Cell(Tau0Text(q))));
  std::optional<double> bound_h, q_h, factor;
  double tau_h = 0.0;
  if (s && !s->tau.empty() && !d.options.uncontrolled) {
    tau_h = s->tau.back();
    q_h = s->subsampled_q.back();
    bound_h = bounds::TheoremBoundAt(q, p.delta, tau_h);
    if (bound_h && *q_h > 0) factor = *bound_h / *q_h;
  }
  out.Line(fmt::format("| the bound on \\|X̄_τ\\| at the simulated horizon τ = {} | {} |",
                       FormatNumber(tau_h), Opt(bound_h)));
  out.Line(fmt::format("| its limit as τ → ∞, ln(2/δ) + ln N_3 | {} |", Opt(q.bound_limit)));
  out.Line(fmt::format("| simulated {}-quantile of \\|X̄_τ\\| at τ = {} ({} trials) | {} |", conf,
                       FormatNumber(tau_h), p.simulation.trials, Opt(q_h)));
  out.Line(fmt::format("| bound / simulated at τ = {} | {} |", FormatNumber(tau_h), Opt(factor)));
  const std::optional<double> tau_inf = TauWithinOfLimit(q, kInformativeGap);
  out.Line(fmt::format("| the bound is informative (within 1 of its limit) from | {} |",
                       tau_inf && q.TheoremApplies() ? "τ ≥ " + FormatNumber(*tau_inf) : "—"));
  const Closest closest = ClosestToFailing(q);
  if (closest.assumption) {
    out.Line(fmt::format("| the assumption closest to failing | {} ({}): margin {} = {:.3g} % {} |",
                         Cell(closest.assumption->id), Cell(closest.assumption->title),
                         FormatNumber(*closest.assumption->margin), 100.0 * closest.relative,
                         closest.threshold));
  }
  out.Line();

  // 4. The honest comparison, in words.
  if (bound_h && factor && q.bound_limit && q_h) {
    std::string when = tau_inf
                           ? fmt::format(
                                 "It becomes informative only from τ ≈ {} ({} steps), "
                                 "where it is close to its limit {}, still {} times the "
                                 "simulated quantile",
                                 FormatNumber(*tau_inf), FormatNumber(*tau_inf * p.kappa),
                                 FormatNumber(*q.bound_limit), FormatNumber(*q.bound_limit / *q_h))
                           : std::string("Its limit is ") + FormatNumber(*q.bound_limit);
    out.Line(fmt::format(
        "What it means here: over everything simulated (τ ≤ {}) the bound is true but far from "
        "tight: at τ = {} it is {}, while {} % of the simulated trials had |X̄_τ| below {}, a "
        "factor {} apart. {}. The certificate is a qualitative guarantee (bounded, with the "
        "stated probability) rather than a usable number on the simulated horizon.",
        FormatNumber(tau_h), FormatNumber(tau_h), FormatNumber(*bound_h),
        FormatNumber(100.0 * (1.0 - p.delta)), FormatNumber(*q_h), FormatNumber(*factor), when));
    out.Line();
  } else if (q_h) {
    out.Line(fmt::format(
        "What the simulation showed: at τ = {}, {} % of the {} trials had |X̄_τ| below {} "
        "(no bound of the paper to compare with).",
        FormatNumber(tau_h), FormatNumber(100.0 * (1.0 - p.delta)), p.simulation.trials,
        FormatNumber(*q_h)));
    out.Line();
  }
  if (d.checks) {
    // What the anytime design took (app/report/plan.h); nothing under --stopping fixed.
    const TrialTotals t = ProbabilityTrialTotals(d.checks->results);
    if (t.anytime) {
      out.Line(fmt::format(
          "The probability verdicts took {} of {} budgeted trials (anytime design, stopping at "
          "the first decisive batch{}); what the design promised before the run: {}.",
          t.used, t.budget, t.batch_size > 0 ? fmt::format(" of {}", t.batch_size) : "",
          SectionLink(kOperatingCharacteristicSection)));
      // No blank line: the next paragraph continues this one (report.md stays within 300
      // lines, tests/app/render_check.py).
    }
  }
  if (d.ledger) {
    // certify --ledger: which step of the proof costs most (markdown_ledger.h).
    const std::string ledger = LedgerSummarySentence(*d.ledger);
    if (!ledger.empty()) out.Line(MarkdownText(ledger) + " Details: " + SectionLink(kLedgerSection) + ".");
    // No blank line: the paragraph goes on (report.md stays within its line budget).
  }
  if (d.checks) {
    const CheckCounts f = CountFindings(*d.checks);
    if (f.total() > 0) {
      out.Line(fmt::format(
          "Paper findings (checks of the paper's printed constants, which do not decide this "
          "verdict): {} of {} FAIL; see {}.",
          f.fail, f.total(), SectionLink(kFindingsSection)));
      // No blank line: the paper's reference below continues this paragraph
      // (report.md stays within 300 lines).
    }
  }
}

}  // namespace boundcheck::report
