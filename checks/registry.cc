#include "checks/registry.h"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <set>
#include <string_view>

#include <fmt/format.h>

#include "bounds/quantities.h"
#include "checks/deterministic_checks.h"
#include "checks/expectation_checks.h"
#include "checks/bmsb_checks.h"
#include "checks/matrix_lemma_checks.h"
#include "checks/probability_checks.h"
#include "checks/trial_split.h"
#include "lib/errors.h"

namespace boundcheck::checks {
namespace {

std::vector<CheckSpec>& Storage() {
  static std::vector<CheckSpec> checks;
  return checks;
}

// TEST HOOK (docs/checker.md, "Exit codes"): BOUNDCHECK_TEST_NUMERICAL_FAILURE=LABEL[,LABEL...]
// makes RunChecks treat those checks as if they had thrown a NumericalError, so that the
// adversarial suite can reach the numerical-failure path of every command
// (tests/adversarial/test_running.py). Read here only; unset in normal use.
bool TestHookFails(std::string_view label) {
  const char* env = std::getenv("BOUNDCHECK_TEST_NUMERICAL_FAILURE");
  if (env == nullptr) return false;
  std::string_view rest(env);
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    if (rest.substr(0, comma) == label) return true;
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  return false;
}

}  // namespace

const std::vector<std::string>& TheoremAssumptions() {
  static const std::vector<std::string> ids = {
      "assump:disturbance", "assump:reachable/norm", "assump:reachable/rank",
      "assump:exciting-noise", "F5:nonsingular-A", "assump:large-sat-level", "assump:bmsb"};
  return ids;
}

const std::vector<std::string>& EstimationAssumptions() {
  static const std::vector<std::string> ids = {"assump:disturbance", "assump:reachable/norm",
                                               "assump:reachable/rank", "assump:exciting-noise",
                                               "assump:bmsb"};
  return ids;
}

std::vector<std::string> FailingRequiredAssumptions(const CheckContext& ctx,
                                                    std::string_view label) {
  const CheckSpec* spec = FindCheck(label);
  BOUNDCHECK_ASSERT(spec != nullptr, "FailingRequiredAssumptions: unregistered label");
  if (ctx.problem == nullptr || spec->required_assumptions.empty()) return {};
  return FailingAssumptions(*ctx.PlantQuantities(), spec->required_assumptions);
}

void RegisterBuiltinChecks() {
  // Set before the calls: each Register*Checks() calls RegisterCheck, which
  // calls back here and must return at once.
  static bool started = false;
  if (started) return;
  started = true;
  RegisterMatrixLemmaChecks();
  RegisterDeterministicChecks();
  RegisterExpectationChecks();
  RegisterProbabilityChecks();
  RegisterBmsbChecks();
}

void RegisterCheck(CheckSpec spec) {
  RegisterBuiltinChecks();
  BOUNDCHECK_ASSERT(!spec.label.empty(), "a check needs a label");
  BOUNDCHECK_ASSERT(static_cast<bool>(spec.run), "a check needs a run function");
  BOUNDCHECK_ASSERT(std::none_of(Storage().begin(), Storage().end(),
                                 [&](const CheckSpec& s) { return s.label == spec.label; }),
                    "check labels must be unique");
  Storage().push_back(std::move(spec));
}

const std::vector<CheckSpec>& AllChecks() {
  RegisterBuiltinChecks();
  return Storage();
}

const CheckSpec* FindCheck(std::string_view label) {
  for (const CheckSpec& s : AllChecks()) {
    if (s.label == label) return &s;
  }
  return nullptr;
}

std::map<std::string, double> ParsePerturbations(const std::vector<std::string>& texts,
                                                 const std::vector<std::string>& claims,
                                                 std::string_view command) {
  std::map<std::string, double> out;
  for (const std::string& text : texts) {
    const auto [label, factor] = ParsePerturbation(text);
    if (!FindCheck(label)) {
      throw InputError(
          fmt::format("{}: --perturb '{}': '{}' is not a registered check", command, text, label));
    }
    if (!claims.empty() && std::find(claims.begin(), claims.end(), label) == claims.end()) {
      throw InputError(fmt::format(
          "{}: --perturb '{}': '{}' is not among the claims run (--claims), but must be", command,
          text, label));
    }
    if (!out.emplace(label, factor).second) {
      throw InputError(fmt::format("{}: --perturb '{}': '{}' is perturbed twice, but must be "
                                   "perturbed once",
                                   command, text, label));
    }
  }
  return out;
}

bool IsPrintedFormCheck(std::string_view label) {
  const CheckSpec* spec = FindCheck(label);
  return spec != nullptr && spec->printed_form;
}

RunReport RunChecks(const CheckContext& ctx, const std::vector<std::string>& labels) {
  ValidateContext(ctx);
  for (const auto& [label, factor] : ctx.perturb) {
    if (FindCheck(label) == nullptr) {
      throw InputError(fmt::format("--perturb: claim '{}' is not a registered check", label));
    }
  }
  std::vector<const CheckSpec*> selected;
  if (labels.empty()) {
    for (const CheckSpec& s : AllChecks()) selected.push_back(&s);
  } else {
    std::set<std::string> wanted;
    for (const std::string& label : labels) {
      if (FindCheck(label) == nullptr) {
        throw InputError(fmt::format("RunChecks: claim '{}' is not a registered check", label));
      }
      wanted.insert(label);
    }
    for (const CheckSpec& s : AllChecks()) {
      if (wanted.count(s.label) != 0) selected.push_back(&s);
    }
  }
  // The plant's quantities are computed once for the whole run (on first use).
  CheckContext run_ctx = ctx;
  if (run_ctx.quantities == nullptr && !run_ctx.quantities_once) {
    run_ctx.quantities_once = MakeQuantitiesOnce();
  }
  RunReport report;
  for (const CheckSpec* spec : selected) {
    const auto run = [&] {
      CheckResult r;
      try {
        if (TestHookFails(spec->label)) {
          throw NumericalError("test hook BOUNDCHECK_TEST_NUMERICAL_FAILURE",
                               std::numeric_limits<double>::quiet_NaN());
        }
        r = spec->run(run_ctx);
        // The one applicability rule: a failing required assumption makes the result
        // NOT-APPLICABLE, whatever the check concluded.
        const std::vector<std::string> failing = FailingRequiredAssumptions(run_ctx, spec->label);
        if (!failing.empty() && (r.applicable || r.verdict != Verdict::kNotApplicable)) {
          r.applicable = false;
          r.verdict = Verdict::kNotApplicable;
          if (r.notes.find("NOT-APPLICABLE") == std::string::npos) {
            std::string why;
            for (const std::string& f : failing) why += (why.empty() ? "" : "; ") + f;
            r.notes += (r.notes.empty() ? "" : "\n") + ("NOT-APPLICABLE: " + why);
          }
        }
      } catch (const NumericalError& e) {
        r = CheckResult{};
        r.kind = spec->kind;
        r.verdict = Verdict::kInconclusive;
        r.numerical_failure = true;
        r.notes = fmt::format("numerical failure: {} (best value {})", e.what(), e.best_value());
      }
      if (r.claim.empty()) r.claim = spec->label;
      if (r.title.empty()) r.title = spec->title;
      r.kind = spec->kind;
      r.perturb_factor = ctx.PerturbFactor(spec->label);
      r.finding = spec->printed_form;
      return r;
    };
    const bool whole = ctx.split != nullptr && !spec->splits_trials;
    report.results.push_back(whole ? ctx.split->Whole(spec->label, run) : run());
  }
  report.familywise = ApplyFamilywiseControl(report.results, ctx.alpha);
  return report;
}

}  // namespace boundcheck::checks
