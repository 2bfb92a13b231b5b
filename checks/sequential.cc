#include "checks/sequential.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "checks/check.h"
#include "checks/probability_checks.h"
#include "checks/registry.h"
#include "lib/errors.h"
#include "lib/json_output.h"

namespace boundcheck::checks {

const char* ToString(Stopping stopping) {
  return stopping == Stopping::kFixed ? "fixed" : "anytime";
}

Stopping StoppingFromString(const std::string& text) {
  if (text == "anytime") return Stopping::kAnytime;
  if (text == "fixed") return Stopping::kFixed;
  throw InputError(fmt::format("--stopping is '{}', but must be anytime or fixed", text));
}

std::vector<ClaimDesign> ProbabilityDesigns(const CheckContext& ctx,
                                            const std::vector<std::string>& claims) {
  for (const std::string& label : claims) RequireRegisteredCheck("plan: claim", label);
  CheckContext run_ctx = ctx;
  if (run_ctx.family_size <= 0) run_ctx.family_size = StatisticalFamilySize(claims);
  std::vector<ClaimDesign> designs;
  for (const CheckSpec& spec : AllChecks()) {
    if (!claims.empty() && std::find(claims.begin(), claims.end(), spec.label) == claims.end()) {
      continue;
    }
    if (std::optional<ClaimDesign> d = ProbabilityClaimDesign(run_ctx, spec.label)) {
      designs.push_back(std::move(*d));
    }
  }
  return designs;
}

SequentialRun RunInBatches(const ClaimDesign& design, const BatchRunner& run_batch) {
  SequentialRun run;
  if (design.stopping == Stopping::kFixed) {
    std::vector<std::int64_t> violations(static_cast<std::size_t>(design.members), 0);
    run_batch(0, design.budget, violations);
    run.trials_used = design.budget;
    return run;
  }
  BOUNDCHECK_ASSERT(design.batch_size >= 1 && design.budget >= 1, "a design has trials");
  run.anytime.emplace(design.delta, design.members, design.alpha_stop);
  for (std::int64_t from = 0; from < design.budget; from += design.batch_size) {
    const std::int64_t to = std::min(design.budget, from + design.batch_size);
    std::vector<std::int64_t> violations(static_cast<std::size_t>(design.members), 0);
    const bool defined = run_batch(from, to, violations);
    run.anytime->AddBatch(to - from, violations);
    run.trials_used = to;
    if (!design.may_stop) continue;  // a shard: every batch, merge decides
    if (!defined) {
      run.reason = stats::StopReason::kNotApplicable;
      break;
    }
    run.reason = run.anytime->Decision();
    if (run.reason != stats::StopReason::kNone) break;
  }
  if (run.reason == stats::StopReason::kNone) run.reason = stats::StopReason::kBudget;
  return run;
}

std::int64_t BatchesOf(const ClaimDesign& design) {
  return design.stopping == Stopping::kFixed
             ? 1
             : (design.budget + design.batch_size - 1) / design.batch_size;
}

int BatchesAhead(const ClaimDesign& design, int threads, bool sharded, int trials_per_group) {
  if (design.stopping != Stopping::kAnytime || sharded || !design.may_stop) return 1;
  const std::int64_t per_group = std::max(1, trials_per_group);
  const std::int64_t groups = (design.batch_size + per_group - 1) / per_group;
  const std::int64_t ahead = std::max(1, threads) / groups;
  return static_cast<int>(std::clamp<std::int64_t>(ahead, 1, BatchesOf(design)));
}

nlohmann::json SequentialJson(const ClaimDesign& design, const SequentialRun& run,
                              const std::vector<std::int64_t>& members_tau) {
  if (!run.anytime) return nullptr;
  const stats::AnytimeClaim& a = *run.anytime;
  nlohmann::json j;
  j["method"] = stats::kAnytimeMethod;
  j["stopping"] = ToString(design.stopping);
  j["alpha"] = FiniteOrNull(design.alpha);
  j["family_size"] = design.family_size;
  j["alpha_stop"] = FiniteOrNull(design.alpha_stop);
  j["delta"] = FiniteOrNull(design.delta);
  j["members"] = design.members;
  j["batch_size"] = design.batch_size;
  j["budget"] = design.budget;
  j["batches"] = a.batches();
  j["trials_used"] = run.trials_used;
  j["reason"] = stats::ToString(run.reason);
  j["trials_per_batch"] = a.trials_per_batch();
  j["violations_per_batch"] = a.violations_per_batch();
  j["members_tau"] = members_tau;
  j["e_pass"] = FiniteOrNull(a.EPass());
  j["e_fail"] = FiniteOrNull(a.EFail());
  // E overflows a double (e_pass / e_fail null) long before its log does.
  j["log10_e_pass"] = FiniteOrNull(a.LogOfEPass() / std::numbers::ln10);
  j["log10_e_fail"] = FiniteOrNull(a.LogOfEFail() / std::numbers::ln10);
  j["p_pass"] = FiniteOrNull(a.PPass());
  j["p_fail"] = FiniteOrNull(a.PFail());
  j["fixed_design"] = {{"trials", design.budget},
                       {"method", "exact binomial (Clopper-Pearson), one look"}};
  return j;
}

bool IsAnytimeRecord(const nlohmann::json& sequential) {
  return sequential.is_object() &&
         sequential.value("stopping", std::string()) == ToString(Stopping::kAnytime);
}

nlohmann::json StoppingJson(const std::vector<CheckResult>& results, std::int64_t batch_size) {
  std::int64_t used = 0, budget = 0;
  int claims = 0;
  for (const CheckResult& r : results) {
    if (!r.sequential.is_object()) continue;
    used += r.sequential.value("trials_used", std::int64_t{0});
    budget += r.sequential.value("budget", std::int64_t{0});
    ++claims;
  }
  return {{"rule", ToString(Stopping::kAnytime)},
          {"batch_size", batch_size},
          {"trials_used", used},
          {"budget", budget},
          {"claims", claims}};
}

namespace {

// E for a notes line from its natural log: "398.5", or "10^350.2" past the double range.
std::string FormatE(double log_e) {
  const double log10_e = log_e / std::numbers::ln10;
  if (std::isfinite(log10_e) && std::abs(log10_e) >= 300.0) return fmt::format("10^{:.1f}", log10_e);
  return fmt::format("{:.4g}", std::exp(log_e));
}

}  // namespace

std::string SequentialNote(const ClaimDesign& design, const SequentialRun& run) {
  if (!run.anytime) {
    return fmt::format("stopping: fixed, one look at the budget of {} trials", design.budget);
  }
  const stats::AnytimeClaim& a = *run.anytime;
  const char* why = run.reason == stats::StopReason::kPass   ? "PASS decided"
                    : run.reason == stats::StopReason::kFail ? "FAIL decided"
                    : run.reason == stats::StopReason::kBudget
                        ? "the budget reached undecided"
                        : "the bound is undefined (not applicable)";
  return fmt::format(
      "stopping: anytime ({}, docs/checker.md), batches of {} trials, level "
      "alpha/m = {:.4g}/{} = {:.4g}{}: stopped after batch {} ({} of {} budgeted trials), {}; "
      "anytime p_pass = {:.4g} (e = {}), p_fail = {:.4g} (e = {}); the fixed design "
      "would have run {} trials",
      stats::kAnytimeMethod, design.batch_size, design.alpha, design.family_size, design.alpha_stop,
      design.members > 1 ? fmt::format(", {} members (taus)", design.members) : std::string(),
      a.batches() - 1, run.trials_used, design.budget, why, a.PPass(), FormatE(a.LogOfEPass()),
      a.PFail(), FormatE(a.LogOfEFail()), design.budget);
}

}  // namespace boundcheck::checks
