#include "checks/verdict.h"

namespace boundcheck::checks {

bool PassDecided(double p_pass, double alpha) { return p_pass <= alpha; }

bool FailDecided(double p_fail, double alpha) { return p_fail < alpha; }

Verdict VerdictOf(bool applicable, double p_fail, double p_pass, double alpha) {
  if (!applicable) return Verdict::kNotApplicable;
  if (PassDecided(p_pass, alpha)) return Verdict::kPass;
  if (FailDecided(p_fail, alpha)) return Verdict::kFail;
  return Verdict::kInconclusive;
}

Verdict DeterministicVerdictOf(std::int64_t violations, std::int64_t undecided, bool applicable) {
  if (!applicable) return Verdict::kNotApplicable;
  if (violations > 0) return Verdict::kFail;
  return undecided > 0 ? Verdict::kInconclusive : Verdict::kPass;
}

}  // namespace boundcheck::checks
