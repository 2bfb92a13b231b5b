#pragma once
// The claims registry: every check the `boundcheck check` command can run,
// keyed by the paper's LaTeX label of the claim it tests.
//
// Checks are registered explicitly (not by static initialisers, which a
// static library drops when nothing references their object file):
// RegisterBuiltinChecks() below calls each checks module's Register*Checks()
// function, and runs once, before the first use of the registry. A new module
// adds its call there (registry.cc).

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "checks/check.h"

namespace boundcheck::checks {

struct CheckSpec {
  std::string label;  // the paper's label, e.g. "lemma:sat-func-bound"; unique
  std::string title;  // one line for reports
  ClaimKind kind = ClaimKind::kDeterministic;
  // Runs the check. It honours ctx.PerturbFactor(label), sets the verdict at
  // level ctx.alpha (before family-wise control) and, for statistical kinds,
  // p_fail and p_pass. It may leave claim, title and kind empty / default:
  // RunChecks fills them from the spec. A violated bound is a result, not an
  // exception; InputError means the context or problem cannot be used.
  std::function<CheckResult(const CheckContext&)> run;
  // The assumptions the claim needs (bounds::AssumptionStatus::id, e.g.
  // "assump:bmsb"): when one fails for the plant the result is NOT-APPLICABLE. The check
  // still runs and reports what happened; it places the note (FailingRequiredAssumptions)
  // and RunChecks enforces the verdict. Empty: the claim needs no plant assumption.
  std::vector<std::string> required_assumptions = {};
  // True for a check of a form as printed in the paper, before the errata
  // (e.g. lemma:bound-time-stable/printed, ERRATA E5): its FAIL is a finding
  // about the paper, not about the plant, so it never decides a plant's
  // verdict or an exit code (docs/checker.md, docs/report.md).
  bool printed_form = false;
  // True when every Monte Carlo range of `run` goes through SimulateTrials /
  // SampleTrials (checks/trial_split.h), so that a split run cuts its trials;
  // false: a split run has one part compute the whole check.
  bool splits_trials = false;
};

// The required assumptions of theorem:stability-bound-all-epsilon, in the order of
// bounds::Quantities::assumptions (the theorem's hypotheses and ERRATA F5).
const std::vector<std::string>& TheoremAssumptions();
// The assumptions of prop:estim-bound-all-time (and of lemma:bound-time-stable).
const std::vector<std::string>& EstimationAssumptions();

// The failing required assumptions of the registered check `label` for ctx's plant,
// each as "id (detail)" (FailingAssumptions); empty without a plant.
std::vector<std::string> FailingRequiredAssumptions(const CheckContext& ctx,
                                                    std::string_view label);

// Adds a check. A duplicate or empty label, or an empty `run`, is a
// programming error (BOUNDCHECK_ASSERT aborts).
void RegisterCheck(CheckSpec spec);

// Every registered check, in registration order (built-in checks first).
const std::vector<CheckSpec>& AllChecks();

// The check with this label, or nullptr.
const CheckSpec* FindCheck(std::string_view label);

// The --perturb arguments ("LABEL=FACTOR", ParsePerturbation) of one run as the
// context's map, with one rule for check, certify and the Python module: every
// label registered, none given twice (the second value would silently replace the
// first), and each among `claims` when claims are named (a perturbation of a claim
// that does not run changes nothing). Throws InputError starting with `command`.
std::map<std::string, double> ParsePerturbations(const std::vector<std::string>& texts,
                                                 const std::vector<std::string>& claims,
                                                 std::string_view command);

// Whether `label` is a registered check of a printed form (CheckSpec::printed_form).
bool IsPrintedFormCheck(std::string_view label);

// Calls every checks module's Register*Checks(); idempotent. Called by
// RegisterCheck, AllChecks and FindCheck, so callers need not.
void RegisterBuiltinChecks();

// The result of one run: every check's result, after family-wise control.
struct RunReport {
  std::vector<CheckResult> results;
  FamilywiseSummary familywise;
};

// Runs the checks with the given labels (empty: all), in registry order, then
// applies ApplyFamilywiseControl(results, ctx.alpha). Throws InputError
// (before running anything) when ValidateContext fails, a label is not
// registered ("RunChecks: claim 'lemma:nope' is not a registered check"), or
// a --perturb label is not registered. A NumericalError inside a check
// becomes an INCONCLUSIVE result with numerical_failure set, whose notes say
// what failed and the best value (the run then exits 3: ExitCodeOf in check.h);
// InputError propagates.
RunReport RunChecks(const CheckContext& ctx, const std::vector<std::string>& labels = {});

}  // namespace boundcheck::checks
