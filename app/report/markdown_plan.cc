// Section "Operating characteristic" of report.md (sections.h; docs/report.md): the
// planner's exact operating characteristic of each probability claim's anytime design
// (app/report/plan.h), its figure and a short table against the trials the run used.
// Present only when the run used the anytime design (SectionHasAnytimeDesign).
#include <fmt/format.h>

#include "app/report/format.h"
#include "app/report/plan.h"
#include "app/report/sections.h"
#include "lib/strings.h"

namespace boundcheck::report {

bool SectionHasAnytimeDesign(const CertifyData& d) { return !UsedDesigns(d).empty(); }

void RenderOperatingCharacteristic(const SectionInput& in, MarkdownOut& out) {
  const std::vector<UsedDesign> used = UsedDesigns(in.data);
  out.Line(
      "Each probability claim ran under the anytime design (docs/checker.md): batches of trials "
      "in index order, a stop at the first batch where its verdict is decided at α_stop = α/m, "
      "else at its budget (INCONCLUSIVE). Before any simulation the planner (`boundcheck plan`) "
      "computes exactly, by dynamic programming over the batches, how likely each verdict is and "
      "how many trials it takes at a true violation rate p: the figure draws it over [0, 3δ] for "
      "each design of this run, the table at p = 0, δ/10 and 2δ. A claim with G > 1 members (a "
      "per-τ family) is planned as its deciding τ with every other τ at rate 0.");
  out.Line();
  RenderFigure(in, kPlanFigureName, out);
  // One row per planned design (as the figure's panels): the claims that share it, each with
  // the trials it used here and why it stopped.
  out.Line(
      "| claims: trials used here (why) | δ | budget | G | α_stop | E[trials] at p = 0 | "
      "P(PASS) at δ/10 | P(FAIL) at 2δ | E[trials] at 2δ |");
  out.Line("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
  std::vector<bool> done(used.size(), false);
  for (std::size_t i = 0; i < used.size(); ++i) {
    if (done[i]) continue;
    std::vector<std::string> claims;
    for (std::size_t j = i; j < used.size(); ++j) {
      if (done[j] || !SamePlannedDesign(used[i].design, used[j].design)) continue;
      done[j] = true;
      claims.push_back(fmt::format("{}: {} ({})", MarkdownText(used[j].design.claim),
                                   used[j].trials_used, MarkdownText(used[j].reason)));
    }
    const ClaimPlan p = PlanClaims({used[i].design}).front();
    const checks::ClaimDesign& d = p.design;
    // The point at multiple x δ (none for 2δ > 1).
    const auto at = [&p](double multiple) -> const stats::OperatingPoint* {
      for (std::size_t k = 0; k < p.multiples.size(); ++k) {
        if (p.multiples[k] == multiple) return &p.points[k];
      }
      return nullptr;
    };
    const auto num = [](const stats::OperatingPoint* q, double stats::OperatingPoint::*field) {
      return q ? FormatNumber(q->*field) : std::string("—");
    };
    out.Line(fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |", Cell(Join(claims, "; ")),
                         FormatNumber(d.delta), d.budget, d.members, FormatNumber(d.alpha_stop),
                         num(at(0.0), &stats::OperatingPoint::expected_trials),
                         num(at(0.1), &stats::OperatingPoint::p_pass),
                         num(at(2.0), &stats::OperatingPoint::p_fail),
                         num(at(2.0), &stats::OperatingPoint::expected_trials)));
  }
  out.Line();
}

}  // namespace boundcheck::report
