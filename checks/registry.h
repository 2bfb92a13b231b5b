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

// What a check declares; the framework (RunCheck) does the rest. Adding a claim is one
// RegisterCheck({label, title, kind, run}) in its module's Register*Checks() plus the run
// function (docs/architecture.md, "Add a claim"). RunCheck then, for every check:
//   * without a plant (ctx.problem null) and needs_plant: writes the "no plant" result
//     (NOT-APPLICABLE, nothing evaluated) and does not call run;
//   * calls run; a NumericalError becomes INCONCLUSIVE with numerical_failure set;
//   * makes the result NOT-APPLICABLE when an assumption the claim needs fails
//     (required_assumptions, from the assumption table bounds/assumptions.h) or the check
//     gave a claim-specific reason (CheckResult::not_applicable_because), and writes the
//     one note line "NOT-APPLICABLE: reason; reason; ..." first in the notes;
//   * fills claim, title, kind, perturb_factor and finding from the spec.
struct CheckSpec {
  std::string label;  // the paper's label, e.g. "lemma:sat-func-bound"; unique
  std::string title;  // one line for reports
  ClaimKind kind = ClaimKind::kDeterministic;
  // Runs the check. It honours ctx.PerturbFactor(label) and sets the verdict at level
  // ctx.alpha (checks/verdict.h; before family-wise control) and, for statistical kinds,
  // p_fail and p_pass. It may leave claim, title and kind empty / default. A violated
  // bound is a result, not an exception; InputError means the context or problem cannot
  // be used. ctx.problem is set when needs_plant.
  std::function<CheckResult(const CheckContext&)> run;
  // False for a claim that is checked without a plant too (the matrix lemmas: seeded
  // random instances only).
  bool needs_plant = true;
  // The paper result whose assumptions the claim needs (bounds::AssumptionsNeededBy);
  // empty: `label` itself. E.g. lemma:bound-time-stable/printed needs those of
  // lemma:bound-time-stable.
  std::string assumptions_of = {};
  // True for a check of a form as printed in the paper, before the errata
  // (e.g. lemma:bound-time-stable/printed, ERRATA E5): its FAIL is a finding
  // about the paper, not about the plant, so it never decides a plant's
  // verdict or an exit code (docs/checker.md, docs/report.md).
  bool printed_form = false;
  // True when every Monte Carlo range of `run` goes through SimulateTrials /
  // SampleTrials (checks/trial_split.h), so that a split run cuts its trials;
  // false: a split run has one part compute the whole check.
  bool splits_trials = false;
  // Filled by RegisterCheck: bounds::AssumptionsNeededBy(assumptions_of or label), the
  // ids (bounds::AssumptionStatus::id) in the table's order. Not set by hand.
  std::vector<std::string> required_assumptions = {};
};

// TEST HOOK (docs/checker.md, "Exit codes"): true iff BOUNDCHECK_TEST_NUMERICAL_FAILURE is a
// comma-separated list holding `label`. RunChecks then treats that check as if it had thrown
// a NumericalError, and the label "ledger" makes the slack ledger's calibrated envelope
// (CalibrateEnvelope, checks/ledger_measurements.h) throw one, so that the adversarial suite
// reaches the numerical-failure path of every command (tests/adversarial/test_running.py).
// Unset in normal use.
bool TestHookFails(std::string_view label);

// The failing required assumptions of the registered check `label` for ctx's plant, in the
// table's order (bounds::FailingAssumptions), each as "id (detail)", or "id (not
// evaluated)" when the quantities have no status for it; empty without a plant. The one
// rule behind every NOT-APPLICABLE verdict of an assumption.
std::vector<std::string> FailingRequiredAssumptions(const CheckContext& ctx,
                                                    std::string_view label);

// The notes of a result made NOT-APPLICABLE without a plant (CheckSpec::needs_plant).
inline constexpr std::string_view kNoPlantNote =
    "no plant given: this claim is about a plant; nothing was evaluated";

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

// Throws InputError "<where> '<label>' is not a registered check (registered: L1, L2, ...)"
// unless `label` is registered (FindCheck): the one registered-claim check of RunChecks,
// ParsePerturbations, the commands and the Python module.
void RequireRegisteredCheck(std::string_view where, std::string_view label);

// Calls every checks module's Register*Checks(); idempotent. Called by
// RegisterCheck, AllChecks and FindCheck, so callers need not.
void RegisterBuiltinChecks();

// m of the anytime design (CheckContext::family_size): the registered statistical checks
// (kProbability, kExpectation) among `labels` (empty: all), at least 1. Counting every
// requested one, applicable or not, keeps alpha / m on the safe side.
int StatisticalFamilySize(const std::vector<std::string>& labels);

// The result of one run: every check's result, after family-wise control.
struct RunReport {
  std::vector<CheckResult> results;
  FamilywiseSummary familywise;
};

// Runs the registered check `label` through the framework (see CheckSpec): the no-plant
// result, the applicability rule and its note, the numerical-failure result, the fields
// from the spec. No family-wise control (RunChecks applies it). Requires a registered
// label (BOUNDCHECK_ASSERT); does not validate ctx (RunChecks does).
CheckResult RunCheck(const CheckContext& ctx, std::string_view label);

// Runs the checks with the given labels (empty: all), in registry order, then
// applies ApplyFamilywiseControl(results, ctx.alpha). Throws InputError
// (before running anything) when ValidateContext fails, a label is not
// registered ("RunChecks: claim 'lemma:nope' is not a registered check (registered:
// ...)"), or a --perturb label is not registered. A NumericalError inside a check
// becomes an INCONCLUSIVE result with numerical_failure set, whose notes say
// what failed and the best value (the run then exits 3: ExitCodeOf in check.h);
// InputError propagates.
RunReport RunChecks(const CheckContext& ctx, const std::vector<std::string>& labels = {});

}  // namespace boundcheck::checks
