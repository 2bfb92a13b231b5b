#pragma once
// The one verdict rule of the checks (every claim kind, and Holm's family-wise control).
//
// A statistical claim (kProbability, kExpectation) at level alpha, from its two one-sided
// p-values (checks/check.h: p_pass small is evidence the claim holds, p_fail small is
// evidence it is violated), in this order:
//   NOT-APPLICABLE  when an assumption of the claim fails (applicable false);
//   PASS            else when p_pass <= alpha;
//   FAIL            else when p_fail <  alpha;
//   INCONCLUSIVE    otherwise (a NaN p-value decides nothing).
// A tie (p exactly alpha) goes to the claim: it PASSes, and it is not FAILed. For the
// binomial test this is the confidence-bound statement of check.h (PASS iff the
// Clopper-Pearson upper bound <= delta, FAIL iff the lower bound > delta: delta itself
// satisfies "P(violation) <= delta"). Holm (ApplyFamilywiseControl) keeps a verdict iff
// the same comparison holds for its adjusted p-value: a PASS iff PassDecided(adjusted),
// a FAIL iff FailDecided(adjusted). The order PASS-before-FAIL matters only when both
// p-values are small, which the binomial tests cannot give (p_pass + p_fail >= 1).
//
// A deterministic claim (kDeterministic, adversarial search or sweep): FAIL iff a
// violating point was found, else INCONCLUSIVE when some point could not be decided,
// else PASS (NOT-APPLICABLE first, as above).

#include <cstdint>

namespace boundcheck::checks {

enum class Verdict {
  kPass,
  kFail,
  kInconclusive,
  kNotApplicable,  // an assumption of the claim fails for this problem: the check
                   // still ran and reports what happened, outside the theorem
};

// p_pass <= alpha: the evidence that the claim holds is significant at alpha.
bool PassDecided(double p_pass, double alpha);
// p_fail < alpha: the evidence that the claim is violated is significant at alpha.
bool FailDecided(double p_fail, double alpha);

// The verdict of a statistical claim (the rule above).
Verdict VerdictOf(bool applicable, double p_fail, double p_pass, double alpha);

// The verdict of a deterministic claim from its counts (the rule above).
Verdict DeterministicVerdictOf(std::int64_t violations, std::int64_t undecided = 0,
                               bool applicable = true);

}  // namespace boundcheck::checks
