#include "checks/registry.h"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <set>
#include <string_view>

#include <fmt/format.h>

#include "bounds/assumptions.h"
#include "bounds/quantities.h"
#include "checks/bmsb_checks.h"
#include "checks/deterministic_checks.h"
#include "checks/expectation_checks.h"
#include "checks/matrix_lemma_checks.h"
#include "checks/probability_checks.h"
#include "checks/trial_split.h"
#include "lib/errors.h"
#include "lib/require.h"
#include "lib/strings.h"

namespace boundcheck::checks {
namespace {

std::vector<CheckSpec>& Storage() {
  static std::vector<CheckSpec> checks;
  return checks;
}

}  // namespace

// The environment variable is read here only (registry.h).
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

std::vector<std::string> FailingRequiredAssumptions(const CheckContext& ctx,
                                                    std::string_view label) {
  const CheckSpec* spec = FindCheck(label);
  BOUNDCHECK_ASSERT(spec != nullptr, "FailingRequiredAssumptions: unregistered label");
  if (ctx.problem == nullptr || spec->required_assumptions.empty()) return {};
  // The table's one rule (bounds::FailingAssumptions), each as "id (detail)", or
  // "id (not evaluated)" when the quantities have no status for it.
  const std::shared_ptr<const bounds::Quantities> q = ctx.PlantQuantities();  // outlives f
  std::vector<std::string> failing;
  for (const bounds::FailingAssumption& f : bounds::FailingAssumptions(
           *q, spec->assumptions_of.empty() ? spec->label : spec->assumptions_of)) {
    failing.push_back(f.status != nullptr ? fmt::format("{} ({})", f.row->id, f.status->detail)
                                          : fmt::format("{} (not evaluated)", f.row->id));
  }
  return failing;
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
  BOUNDCHECK_ASSERT(spec.required_assumptions.empty(),
                    "required_assumptions come from the assumption table (assumptions_of)");
  // The one declaration of what a claim needs: the assumption table (bounds/assumptions.h).
  spec.required_assumptions =
      bounds::AssumptionsNeededBy(spec.assumptions_of.empty() ? spec.label : spec.assumptions_of);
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

void RequireRegisteredCheck(std::string_view where, std::string_view label) {
  if (FindCheck(label) != nullptr) return;
  std::vector<std::string> labels;
  for (const CheckSpec& s : AllChecks()) labels.push_back(s.label);
  throw InputError(fmt::format("{} '{}' is not a registered check (registered: {})", where, label,
                               Join(labels, ", ")));
}

std::map<std::string, double> ParsePerturbations(const std::vector<std::string>& texts,
                                                 const std::vector<std::string>& claims,
                                                 std::string_view command) {
  std::map<std::string, double> out;
  for (const std::string& text : texts) {
    const auto [label, factor] = ParsePerturbation(text);
    RequireRegisteredCheck(fmt::format("{}: --perturb '{}':", command, text), label);
    if (!claims.empty() && std::find(claims.begin(), claims.end(), label) == claims.end()) {
      RejectArguments(
          fmt::format("{}: --perturb '{}'", command, text),
          fmt::format("'{}' is not among the claims run (--claims), but must be", label));
    }
    if (!out.emplace(label, factor).second) {
      RejectArguments(fmt::format("{}: --perturb '{}'", command, text),
                      fmt::format("'{}' is perturbed twice, but must be perturbed once", label));
    }
  }
  return out;
}

bool IsPrintedFormCheck(std::string_view label) {
  const CheckSpec* spec = FindCheck(label);
  return spec != nullptr && spec->printed_form;
}

namespace {

// The one frame of every check (CheckSpec): ctx has the run's quantities.
CheckResult RunSpec(const CheckContext& ctx, const CheckSpec& spec) {
  CheckResult r;
  if (spec.needs_plant && ctx.problem == nullptr) {
    r = NotApplicableResult(spec.label, spec.title, spec.kind, std::string(kNoPlantNote));
  } else {
    try {
      if (TestHookFails(spec.label)) {
        throw NumericalError("test hook BOUNDCHECK_TEST_NUMERICAL_FAILURE",
                             std::numeric_limits<double>::quiet_NaN());
      }
      r = spec.run(ctx);
      // The one applicability rule: a failing required assumption, or a reason of the
      // claim's own, makes the result NOT-APPLICABLE whatever the check concluded.
      std::vector<std::string> reasons = FailingRequiredAssumptions(ctx, spec.label);
      reasons.insert(reasons.end(), r.not_applicable_because.begin(),
                     r.not_applicable_because.end());
      if (!reasons.empty()) {
        r.applicable = false;
        r.notes =
            "NOT-APPLICABLE: " + Join(reasons, "; ") + (r.notes.empty() ? "" : "\n") + r.notes;
      }
      if (!r.applicable) r.verdict = Verdict::kNotApplicable;
    } catch (const NumericalError& e) {
      r = CheckResult{};
      r.verdict = Verdict::kInconclusive;
      r.numerical_failure = true;
      r.notes = fmt::format("numerical failure: {} (best value {})", e.what(), e.best_value());
    }
  }
  if (r.claim.empty()) r.claim = spec.label;
  if (r.title.empty()) r.title = spec.title;
  r.kind = spec.kind;
  r.perturb_factor = ctx.PerturbFactor(spec.label);
  r.finding = spec.printed_form;
  return r;
}

// ctx with the run's quantities computed once (on first use), unless it has them.
CheckContext WithQuantitiesOnce(const CheckContext& ctx) {
  CheckContext run_ctx = ctx;
  if (run_ctx.quantities == nullptr && !run_ctx.quantities_once) {
    run_ctx.quantities_once = MakeQuantitiesOnce();
  }
  return run_ctx;
}

}  // namespace

CheckResult RunCheck(const CheckContext& ctx, std::string_view label) {
  const CheckSpec* spec = FindCheck(label);
  BOUNDCHECK_ASSERT(spec != nullptr, "RunCheck: unregistered label");
  return RunSpec(WithQuantitiesOnce(ctx), *spec);
}

int StatisticalFamilySize(const std::vector<std::string>& labels) {
  int m = 0;
  for (const CheckSpec& s : AllChecks()) {
    if (s.kind == ClaimKind::kDeterministic) continue;
    if (labels.empty() || std::find(labels.begin(), labels.end(), s.label) != labels.end()) ++m;
  }
  return std::max(m, 1);
}

RunReport RunChecks(const CheckContext& ctx, const std::vector<std::string>& labels) {
  ValidateContext(ctx);
  for (const auto& [label, factor] : ctx.perturb) RequireRegisteredCheck("--perturb: claim", label);
  std::vector<const CheckSpec*> selected;
  if (labels.empty()) {
    for (const CheckSpec& s : AllChecks()) selected.push_back(&s);
  } else {
    std::set<std::string> wanted;
    for (const std::string& label : labels) {
      RequireRegisteredCheck("RunChecks: claim", label);
      wanted.insert(label);
    }
    for (const CheckSpec& s : AllChecks()) {
      if (wanted.count(s.label) != 0) selected.push_back(&s);
    }
  }
  // The plant's quantities are computed once for the whole run (on first use).
  CheckContext run_ctx = WithQuantitiesOnce(ctx);
  if (run_ctx.family_size <= 0) run_ctx.family_size = StatisticalFamilySize(labels);
  RunReport report;
  for (const CheckSpec* spec : selected) {
    const auto run = [&] { return RunSpec(run_ctx, *spec); };
    const bool whole = ctx.split != nullptr && !spec->splits_trials;
    report.results.push_back(whole ? ctx.split->Whole(spec->label, run) : run());
  }
  report.familywise = ApplyFamilywiseControl(report.results, ctx.alpha);
  return report;
}

}  // namespace boundcheck::checks
