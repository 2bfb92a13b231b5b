// Section "Checks" of report.md (sections.h): the family-wise summary, the
// table of verdicts and each check's details.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "app/report/format.h"
#include "app/report/sections.h"
#include "app/report/verdict.h"

namespace boundcheck::report {

void RenderChecks(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  if (!d.checks) {
    out.Line("No checks were run: " + d.checks_skipped + ".");
    out.Line();
  } else {
    const checks::RunReport& r = *d.checks;
    out.Line(fmt::format(
        "{} checks: {}. Family-wise control: {} over the {} statistical checks at level "
        "α = {} ({} FAIL and {} PASS downgraded to INCONCLUSIVE; docs/checker.md).",
        r.results.size(), CountsText(CountVerdicts(r)), r.familywise.method,
        r.familywise.family_size, FormatNumber(r.familywise.alpha), r.familywise.downgraded_fail,
        r.familywise.downgraded_pass));
    out.Line();
    out.Line("| claim | label | kind | verdict | bound | observed | N | k | interval | slack |");
    out.Line("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    // Undefined entries (NaN: e.g. a NOT-APPLICABLE check has no bound) as "—".
    const auto num = [](double v) { return std::isnan(v) ? std::string("—") : FormatNumber(v); };
    for (const auto& c : r.results) {
      const std::string verdict = c.verdict == checks::Verdict::kFail
                                      ? "**FAIL**"
                                      : std::string(checks::ToString(c.verdict));
      out.Line(fmt::format(
          "| {} | {} | {} | {} | {}{} | {} | {} | {} | [{}, {}] | {} |", Cell(c.title), c.claim,
          checks::ToString(c.kind), verdict, num(c.bound),
          c.perturb_factor != 1.0 ? fmt::format(" (×{})", FormatNumber(c.perturb_factor)) : "",
          num(c.observed), c.trials, c.violations, num(c.interval_lo), num(c.interval_hi),
          num(c.slack)));
    }
    out.Line();
    out.Line(
        "N: trials (or evaluated points), k: violations; interval: Clopper–Pearson bounds on the "
        "violation probability (probability claims), confidence bounds on the mean (expectation "
        "claims) or [observed, observed] (deterministic claims); slack = bound / observed.");
    out.Line();
    bool any_notes = false;
    for (const auto& c : r.results) {
      std::vector<std::string> parts;
      std::istringstream notes(c.notes);
      for (std::string n; std::getline(notes, n);) {
        if (!n.empty()) parts.push_back(n);
      }
      if (!c.familywise.empty()) parts.push_back(c.familywise);
      if (!c.violation_trials.empty()) {
        std::vector<std::string> idx;
        for (std::size_t i = 0; i < std::min<std::size_t>(10, c.violation_trials.size()); ++i) {
          idx.push_back(fmt::format("{}", c.violation_trials[i]));
        }
        parts.push_back(fmt::format("{} violations; the first violating trials/points: {}",
                                    c.violations, Join(idx, ", ")));
      }
      if (c.violating_point) {
        parts.push_back(fmt::format("violating point {} ({})", FormatVector(*c.violating_point),
                                    c.violating_point_note));
      }
      if (parts.empty()) continue;
      if (!any_notes) {
        out.Line("Details:");
        out.Line();
        any_notes = true;
      }
      out.Line(fmt::format("- `{}`", c.claim));
      for (const std::string& part : parts) out.Line("  - " + part);
    }
    if (any_notes) out.Line();
  }
}

}  // namespace boundcheck::report
