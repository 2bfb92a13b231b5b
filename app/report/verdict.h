#pragma once
// The verdict of a certify run and its exit code (lib/errors.h), shared by
// every renderer and the command.
//
// The verdict is about the plant: it is decided by the claims as corrected by
// the applied errata, at the plant's own delta and epsilon. Checks of the
// paper's printed forms (checks::CheckSpec::printed_form, e.g.
// lemma:bound-time-stable/printed, ERRATA E5) are *paper findings*: the report
// shows them apart and they never change the verdict or the exit code.
//
// Exit code (ExitCodeOf, the one rule of checks::ExitCodeOf in checks/check.h):
// 1 if a check of a corrected claim FAILed; otherwise 3 if any check ended in a
// numerical failure (CheckResult::numerical_failure: the run is incomplete, never
// CERTIFIED); otherwise 4 if the theorem does not apply
// (bounds::Quantities::TheoremApplies() is false: an assumption of
// theorem:simplified-bound-v3 fails); otherwise 0. A refuted claim outranks the
// rest because a FAIL is a finding about a corrected claim (or a negative control
// that worked), whatever the plant. InputError (2) and NumericalError (3) outside
// the checks are thrown before anything is written.

#include <string>
#include <vector>

#include "app/report/certify_run.h"

namespace boundcheck::report {

int ExitCodeOf(const CertifyData& data);
// One line: "CERTIFIED: ...", "CHECK FAILED: ..." or "NOT CERTIFIED: ..." (the
// theorem does not apply, or a numerical failure in a check: which one, and why).
std::string VerdictLine(const CertifyData& data);

const bounds::AssumptionStatus* FindAssumption(const bounds::Quantities& q, const std::string& id);
// "ID fails (margin M); ..." over the assumptions of the theorem that fail for this plant
// (bounds::FailingEvaluated(q, bounds::kTheoremResult), in the table's order).
std::string FailingAssumptionsSentence(const bounds::Quantities& q);

// Whether a result is a paper finding (a check of a printed form).
bool IsPaperFinding(const checks::CheckResult& r);

struct CheckCounts {
  int pass = 0, fail = 0, inconclusive = 0, not_applicable = 0;
  int total() const { return pass + fail + inconclusive + not_applicable; }
};
// Verdicts of the checks of the corrected claims (paper findings left out),
// and of the paper findings alone.
CheckCounts CountVerdicts(const checks::RunReport& r);
CheckCounts CountFindings(const checks::RunReport& r);
// "P PASS, F FAIL, I INCONCLUSIVE, N NOT-APPLICABLE".
std::string CountsText(const CheckCounts& c);

}  // namespace boundcheck::report
