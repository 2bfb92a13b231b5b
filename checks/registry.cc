#include "checks/registry.h"

#include <algorithm>
#include <set>

#include <fmt/format.h>

#include "checks/deterministic_checks.h"
#include "checks/expectation_checks.h"
#include "checks/bmsb_checks.h"
#include "checks/matrix_lemma_checks.h"
#include "checks/probability_checks.h"
#include "lib/errors.h"

namespace boundcheck::checks {
namespace {

std::vector<CheckSpec>& Storage() {
  static std::vector<CheckSpec> checks;
  return checks;
}

}  // namespace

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
  RunReport report;
  for (const CheckSpec* spec : selected) {
    CheckResult r;
    try {
      r = spec->run(ctx);
    } catch (const NumericalError& e) {
      r = CheckResult{};
      r.kind = spec->kind;
      r.verdict = Verdict::kInconclusive;
      r.notes = fmt::format("numerical failure: {} (best value {})", e.what(), e.best_value());
    }
    if (r.claim.empty()) r.claim = spec->label;
    if (r.title.empty()) r.title = spec->title;
    r.kind = spec->kind;
    r.perturb_factor = ctx.PerturbFactor(spec->label);
    report.results.push_back(std::move(r));
  }
  report.familywise = ApplyFamilywiseControl(report.results, ctx.alpha);
  return report;
}

}  // namespace boundcheck::checks
