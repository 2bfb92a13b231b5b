#include "app/report/verdict.h"

#include <fmt/format.h>

#include "app/report/format.h"
#include "app/report/sections.h"
#include "lib/errors.h"
#include "lib/strings.h"

namespace boundcheck::report {

const bounds::AssumptionStatus* FindAssumption(const bounds::Quantities& q, const std::string& id) {
  for (const auto& a : q.assumptions) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

std::string FailingAssumptionsSentence(const bounds::Quantities& q) {
  std::vector<std::string> parts;
  for (const auto* a : bounds::FailingEvaluated(q, bounds::kTheoremResult)) {
    parts.push_back(a->margin ? fmt::format("{} fails (margin {})", a->id, FormatNumber(*a->margin))
                              : fmt::format("{} fails", a->id));
  }
  return Join(parts, "; ");
}

bool IsPaperFinding(const checks::CheckResult& r) { return checks::IsPrintedFormCheck(r.claim); }

namespace {

CheckCounts Count(const checks::RunReport& r, bool findings) {
  CheckCounts c;
  for (const auto& x : r.results) {
    if (IsPaperFinding(x) != findings) continue;
    switch (x.verdict) {
      case checks::Verdict::kPass: ++c.pass; break;
      case checks::Verdict::kFail: ++c.fail; break;
      case checks::Verdict::kInconclusive: ++c.inconclusive; break;
      case checks::Verdict::kNotApplicable: ++c.not_applicable; break;
    }
  }
  return c;
}

}  // namespace

CheckCounts CountVerdicts(const checks::RunReport& r) { return Count(r, false); }
CheckCounts CountFindings(const checks::RunReport& r) { return Count(r, true); }

std::string CountsText(const CheckCounts& c) {
  return fmt::format("{} PASS, {} FAIL, {} INCONCLUSIVE, {} NOT-APPLICABLE", c.pass, c.fail,
                     c.inconclusive, c.not_applicable);
}

int ExitCodeOf(const CertifyData& d) {
  const bool applies = d.quantities.TheoremApplies();
  if (!d.checks) return applies ? kExitOk : kExitNotApplicable;
  return checks::ExitCodeOf(d.checks->results, applies);
}

std::string VerdictLine(const CertifyData& d) {
  const bool applies = d.quantities.TheoremApplies();
  std::string checks_text;
  if (d.checks) {
    checks_text =
        fmt::format("checks of the corrected claims: {}", CountsText(CountVerdicts(*d.checks)));
    const CheckCounts f = CountFindings(*d.checks);
    if (f.total() > 0) {
      checks_text += fmt::format(
          "; paper findings, which do not decide the verdict: {} of {} checks of printed forms "
          "FAIL",
          f.fail, f.total());
    }
  } else {
    checks_text = "no checks run: " + d.checks_skipped;
  }
  switch (ExitCodeOf(d)) {
    case kExitCheckFailed:
      return fmt::format("CHECK FAILED: at least one corrected claim was refuted ({}){}",
                         checks_text,
                         applies ? ""
                                 : "; the theorem does not apply to this plant either (" +
                                       FailingAssumptionsSentence(d.quantities) + ")");
    case kExitNumerical: {
      std::string claims;
      for (const std::string& c : checks::NumericalFailures(d.checks->results))
        claims += (claims.empty() ? "" : ", ") + c;
      return fmt::format(
          "NOT CERTIFIED: a numerical failure in the check{} of {} left {} verdict unknown, so "
          "the run is incomplete ({}){}",
          claims.find(", ") == std::string::npos ? "" : "s", claims,
          claims.find(", ") == std::string::npos ? "its" : "their", checks_text,
          applies ? ""
                  : "; the theorem does not apply to this plant either (" +
                        FailingAssumptionsSentence(d.quantities) + ")");
    }
    case kExitNotApplicable:
      return fmt::format("NOT CERTIFIED: the theorem does not apply to this plant: {} ({})",
                         FailingAssumptionsSentence(d.quantities), checks_text);
    default: {
      const bounds::Quantities& q = d.quantities;
      std::string caveat;
      if (q.bmsb_source == bounds::BmsbSource::kGiven && !(q.bmsb_at_given && q.bmsb_at_given->covers_given)) {
        caveat = fmt::format(
            "; assump:bmsb rests on constants given by hand that boundcheck does not prove ({})",
            SectionRef(kBmsbSection));
      }
      return fmt::format(
          "CERTIFIED: every assumption of theorem:simplified-bound-v3 holds and no "
          "check of a corrected claim failed ({}){}",
          checks_text, caveat);
    }
  }
}

}  // namespace boundcheck::report
