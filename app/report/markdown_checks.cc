// Sections "Checks" and "Paper findings" of report.md (sections.h), and
// checks.md: the table of verdicts stays in report.md; each check's details
// (notes, family-wise decision, violating trials and points) are in checks.md.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "app/report/format.h"
#include "app/report/markdown.h"
#include "app/report/sections.h"
#include "app/report/verdict.h"
#include "lib/strings.h"

namespace boundcheck::report {

namespace {

// The texts of a check result (claim, title, notes, family-wise decision, the note
// on a violating point) come from the registry, or from a shard file another node
// wrote (merge): they are text from outside, rendered through MarkdownText,
// CodeSpan and Cell (escape.h).

// Undefined entries (NaN: e.g. a NOT-APPLICABLE check has no bound) as "—".
std::string Num(double v) { return std::isnan(v) ? std::string("—") : FormatNumber(v); }

// The table of verdicts of the results for which `keep` is true.
void RenderVerdictTable(const checks::RunReport& r, bool findings, MarkdownOut& out) {
  out.Line("| claim | label | kind | verdict | bound | observed | N | k | interval | slack |");
  out.Line("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
  for (const auto& c : r.results) {
    if (IsPaperFinding(c) != findings) continue;
    std::string verdict =
        c.verdict == checks::Verdict::kFail ? "**FAIL**" : std::string(checks::ToString(c.verdict));
    if (findings) verdict += " (FINDING)";
    out.Line(fmt::format(
        "| {} | {} | {} | {} | {}{} | {} | {} | {} | [{}, {}] | {} |", Cell(MarkdownText(c.title)),
        Cell(MarkdownText(c.claim)),
        checks::ToString(c.kind), verdict, Num(c.bound),
        c.perturb_factor != 1.0 ? fmt::format(" (×{})", FormatNumber(c.perturb_factor)) : "",
        Num(c.observed), c.trials, c.violations, Num(c.interval_lo), Num(c.interval_hi),
        Num(c.slack)));
  }
  out.Line();
}

// The detail lines of one check (empty when it has none).
std::vector<std::string> DetailsOf(const checks::CheckResult& c) {
  std::vector<std::string> parts;
  std::istringstream notes(c.notes);
  for (std::string n; std::getline(notes, n);) {
    if (!n.empty()) parts.push_back(MarkdownTextWithCode(n));  // notes write code spans
  }
  if (!c.familywise.empty()) parts.push_back(MarkdownTextWithCode(c.familywise));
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
                                MarkdownText(c.violating_point_note)));
  }
  return parts;
}

}  // namespace

void RenderChecks(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  if (!d.checks) {
    out.Line("No checks were run: " + d.checks_skipped + ".");
    out.Line();
    return;
  }
  const checks::RunReport& r = *d.checks;
  const CheckCounts counts = CountVerdicts(r);
  out.Line(fmt::format(
      "{} checks of the claims as corrected by the errata: {}. Family-wise control: {} over the "
      "{} statistical checks at level α = {} ({} FAIL and {} PASS downgraded to INCONCLUSIVE; "
      "docs/checker.md). Checks of the paper's printed forms are in {}. Each check's details "
      "(notes, per-τ results, seeds to replay a trial) are in [checks.md](checks.md).",
      counts.total(), CountsText(counts), MarkdownText(r.familywise.method), r.familywise.family_size,
      FormatNumber(r.familywise.alpha), r.familywise.downgraded_fail, r.familywise.downgraded_pass,
      SectionLink(kFindingsSection)));
  out.Line();
  RenderVerdictTable(r, /*findings=*/false, out);
  out.Line(
      "N: trials (or evaluated points), k: violations; interval: Clopper–Pearson bounds on the "
      "violation probability (probability claims), confidence bounds on the mean (expectation "
      "claims) or [observed, observed] (deterministic claims); slack = bound / observed.");
  out.Line();
}

void RenderPaperFindings(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  const bounds::Quantities& q = d.quantities;
  out.Line(
      "Checks of forms as printed in the paper, before the errata. Their verdicts are findings "
      "about the paper: they never decide this plant's verdict or the exit code.");
  out.Line();
  out.Line(
      "ERRATA E5 (with F2, F3): lemma:bound-time-stable's L_1 .. L_5 lack a factor 2 on f_4 "
      "and f_5. The constants on this plant, printed and corrected:");
  out.Line();
  out.Line("| quantity | corrected | printed |");
  out.Line("| --- | --- | --- |");
  out.Line(fmt::format("| L_1 | {} | {} |", Opt(q.L1), Opt(q.L1_printed)));
  out.Line(fmt::format("| L_2 | {} | {} |", Opt(q.L2), Opt(q.L2_printed)));
  out.Line(fmt::format("| N_1 | {} | {} |", Opt(q.N1), Opt(q.N1_printed)));
  out.Line(fmt::format("| ln N_2(x_0) | {} | {} |", Opt(q.log_N2), Opt(q.log_N2_printed)));
  const auto yes_no = [](const std::optional<bool>& b) {
    return b ? (*b ? "holds" : "FAILS") : "—";
  };
  out.Line(fmt::format(
      "| τ_0' ≤ L_2 + L_1 ln(2/δ) at this plant's δ (lemma:bound-time-stable) "
      "| {} | {} |",
      yes_no(q.lemma_bound_time_stable_holds), yes_no(q.lemma_bound_time_stable_printed_holds)));
  out.Line();
  if (!d.checks) {
    out.Line("No checks were run: " + d.checks_skipped + ".");
    out.Line();
    return;
  }
  const CheckCounts f = CountFindings(*d.checks);
  if (f.total() == 0) {
    out.Line("No check of a printed form ran (see --claims).");
    out.Line();
    return;
  }
  RenderVerdictTable(*d.checks, /*findings=*/true, out);
  for (const auto& c : d.checks->results) {
    if (!IsPaperFinding(c)) continue;
    if (c.verdict == checks::Verdict::kFail) {
      out.Line(fmt::format(
          "- {} FAILs on this plant: the erratum is confirmed here{}.", CodeSpan(c.claim),
          c.violating_point ? fmt::format(" at {} ({})", FormatVector(*c.violating_point),
                                          MarkdownText(c.violating_point_note))
                            : ""));
    } else {
      out.Line(fmt::format("- {}: {} on this plant's sweep (details in [checks.md](checks.md)).",
                           CodeSpan(c.claim), checks::ToString(c.verdict)));
    }
  }
  out.Line();
}

std::string RenderChecksMarkdown(const CertifyData& d) {
  MarkdownOut out;
  out.Line(fmt::format("# Check details: {}", MarkdownText(d.problem.name)));
  out.Line();
  out.Line(fmt::format(
      "The details of every check of [report.md](report.md) (the verdict table is in its {}; "
      "checks of printed forms, marked FINDING, in its {}).",
      SectionRef(kChecksSection), SectionRef(kFindingsSection)));
  out.Line();
  if (!d.checks) {
    out.Line("No checks were run: " + d.checks_skipped + ".");
    return GfmEscape(out.text());
  }
  for (const auto& c : d.checks->results) {
    out.Line(fmt::format("## {}{}", CodeSpan(c.claim), IsPaperFinding(c) ? " (FINDING)" : ""));
    out.Line();
    out.Line(fmt::format("{}: {}.", Cell(MarkdownText(c.title)), checks::ToString(c.verdict)));
    out.Line();
    const std::vector<std::string> parts = DetailsOf(c);
    for (const std::string& part : parts) out.Line("- " + part);
    if (!parts.empty()) out.Line();
  }
  return GfmEscape(out.text());
}

}  // namespace boundcheck::report
