#include "checks/check.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <exception>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "bounds/quantities.h"
#include "checks/registry.h"
#include "lib/constants.h"
#include "lib/enum_names.h"
#include "lib/errors.h"
#include "lib/json_output.h"
#include "lib/parallel.h"
#include "lib/require.h"
#include "lib/stats.h"

namespace boundcheck::checks {
namespace {

constexpr auto kKindNames = MakeEnumNames<ClaimKind>({{ClaimKind::kDeterministic, "deterministic"},
                                                      {ClaimKind::kProbability, "probability"},
                                                      {ClaimKind::kExpectation, "expectation"}});

constexpr auto kVerdictNames =
    MakeEnumNames<Verdict>({{Verdict::kPass, "PASS"},
                            {Verdict::kFail, "FAIL"},
                            {Verdict::kInconclusive, "INCONCLUSIVE"},
                            {Verdict::kNotApplicable, "NOT-APPLICABLE"}});

}  // namespace

const char* ToString(ClaimKind kind) { return kKindNames.Name(kind); }
const char* ToString(Verdict verdict) { return kVerdictNames.Name(verdict); }

ClaimKind ClaimKindFromString(std::string_view text) {
  if (const auto kind = kKindNames.Find(text)) return *kind;
  RejectArgument("ClaimKindFromString", "kind", fmt::format("'{}'", text), kKindNames.List());
}

Verdict VerdictFromString(std::string_view text) {
  if (const auto verdict = kVerdictNames.Find(text)) return *verdict;
  RejectArgument("VerdictFromString", "verdict", fmt::format("'{}'", text), kVerdictNames.List());
}

struct QuantitiesOnce {
  std::shared_ptr<const bounds::Quantities> value;
  std::exception_ptr error;
  bool done = false;
};

std::shared_ptr<QuantitiesOnce> MakeQuantitiesOnce() { return std::make_shared<QuantitiesOnce>(); }

std::shared_ptr<const bounds::Quantities> CheckContext::PlantQuantities() const {
  BOUNDCHECK_ASSERT(problem != nullptr, "PlantQuantities needs a plant");
  if (quantities != nullptr) {
    return std::shared_ptr<const bounds::Quantities>(std::shared_ptr<const bounds::Quantities>(),
                                                     quantities);  // not owned
  }
  const auto compute = [this] {
    return std::make_shared<const bounds::Quantities>(
        bounds::ComputeQuantities(*problem, {.certified_alternative = true, .design_queries = true}));
  };
  if (!quantities_once) return compute();
  QuantitiesOnce& once = *quantities_once;
  if (!once.done) {
    once.done = true;
    try {
      once.value = compute();
    } catch (...) {
      once.error = std::current_exception();
    }
  }
  if (once.error) std::rethrow_exception(once.error);
  return once.value;
}

std::optional<ClaimEpsilon> EpsilonOf(EpsilonRule rule, const bounds::Quantities& q,
                                      const Problem& problem) {
  using Source = ClaimEpsilon::Source;
  if (q.epsilon) return ClaimEpsilon{*q.epsilon, Source::kTheorem};
  if (rule == EpsilonRule::kTheorem) return std::nullopt;
  if (rule == EpsilonRule::kAnyPositive && problem.epsilon) {
    return ClaimEpsilon{*problem.epsilon, Source::kPlantFile};
  }
  if (q.m_q) return ClaimEpsilon{0.5 * *q.m_q, Source::kHalfMq};
  if (rule == EpsilonRule::kAnyPositive)
    return ClaimEpsilon{kDefaultClaimEpsilon, Source::kDefault};
  return std::nullopt;
}

double CheckContext::PerturbFactor(const std::string& label) const {
  const auto it = perturb.find(label);
  return it == perturb.end() ? 1.0 : it->second;
}

std::pair<std::string, double> ParsePerturbation(std::string_view text) {
  const auto fail = [&]() -> std::pair<std::string, double> {
    RejectArguments("--perturb",
                    fmt::format("'{}' must be LABEL=FACTOR with FACTOR a number > 0", text));
  };
  const std::size_t eq = text.rfind('=');
  if (eq == std::string_view::npos || eq == 0 || eq + 1 == text.size()) return fail();
  const std::string_view label = text.substr(0, eq);
  const std::string factor_text(text.substr(eq + 1));
  std::size_t used = 0;
  double factor = 0.0;
  try {
    factor = std::stod(factor_text, &used);
  } catch (const std::exception&) {
    return fail();
  }
  if (used != factor_text.size() || !(factor > 0.0) || !std::isfinite(factor)) return fail();
  return {std::string(label), factor};
}

void RequireSizeScale(const std::string& option, double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    throw InputError(fmt::format("{} is {}, but must be finite and > 0", option, scale));
  }
  if (scale > kMaxSizeScale) {
    throw InputError(fmt::format("{} is {}, but must be <= {} (the documented limit of the "
                                 "check budgets, kMaxSizeScale in checks/check.h)",
                                 option, scale, kMaxSizeScale));
  }
}

std::int64_t ScaledCount(double base, double factor, std::int64_t floor) {
  return std::max<std::int64_t>(floor, std::llround(base * factor));
}

void RequireAlpha(const std::string& option, double alpha) {
  if (!(alpha > 0.0 && alpha < 0.5)) {
    throw InputError(fmt::format("{} is {}, but must be in (0, 0.5)", option, alpha));
  }
}

void ValidateContext(const CheckContext& ctx) {
  RequireAlpha("CheckContext: alpha", ctx.alpha);
  RequireSizeScale("CheckContext: size_scale", ctx.size_scale);
  RequireThreadCount("CheckContext: threads", ctx.threads, /*allow_zero=*/false);
  for (const auto& [label, factor] : ctx.perturb) {
    RequireFinitePositive("CheckContext", fmt::format("perturbation factor of '{}'", label),
                          factor);
  }
}

CheckResult ResultFor(const CheckContext& ctx, const std::string& label, const std::string& title,
                      ClaimKind kind) {
  CheckResult r;
  r.claim = label;
  r.title = title;
  r.kind = kind;
  r.perturb_factor = ctx.PerturbFactor(label);
  return r;
}

CheckResult NotApplicableResult(std::string claim, std::string title, ClaimKind kind,
                                std::string notes) {
  CheckResult r;
  r.claim = std::move(claim);
  r.title = std::move(title);
  r.kind = kind;
  r.applicable = false;
  r.verdict = Verdict::kNotApplicable;
  r.notes = std::move(notes);
  return r;
}

double Slack(double bound, double observed) {
  if (std::isnan(bound) || std::isnan(observed)) return kNaN;
  if (observed > 0.0) return bound / observed;
  return bound > 0.0 ? kInf : kNaN;
}

bool Violates(double statistic, double bound, ViolationRule rule) {
  return rule == ViolationRule::kAtOrAbove ? statistic >= bound : statistic > bound;
}

void EvaluateProbabilityClaim(CheckResult& result, std::span<const double> statistic,
                              double bound, double delta, double alpha, ViolationRule rule) {
  const std::string who = fmt::format("EvaluateProbabilityClaim ({})", result.claim);
  RequireAtLeast(who, "the number of trials", static_cast<std::int64_t>(statistic.size()), 1);
  result.kind = ClaimKind::kProbability;
  result.bound = bound;
  result.delta = delta;
  result.alpha = alpha;
  result.trials = static_cast<std::int64_t>(statistic.size());
  result.violations = 0;
  result.violation_trials.clear();
  for (std::size_t i = 0; i < statistic.size(); ++i) {
    const double s = statistic[i];
    if (std::isnan(s))
      RejectArgument(who, fmt::format("statistic of trial {}", i), "NaN", "a number");
    const bool violated = Violates(s, bound, rule);
    if (violated) {
      ++result.violations;
      if (result.violation_trials.size() < kMaxRecordedViolations) {
        result.violation_trials.push_back(static_cast<std::int64_t>(i));
      }
    }
  }
  const stats::ProbabilityTest t =
      stats::TestProbabilityClaim(result.trials, result.violations, delta, alpha);
  result.interval_lo = t.lower;
  result.interval_hi = t.upper;
  result.p_pass = t.p_pass;
  result.p_fail = t.p_fail;
  result.observed = stats::EmpiricalQuantileLower(
      std::vector<double>(statistic.begin(), statistic.end()), 1.0 - delta);
  result.slack = Slack(bound, result.observed);
  SetStatisticalVerdict(result, alpha);
}

void EvaluateExpectationClaim(CheckResult& result, std::span<const double> y, double bound,
                              double alpha, const ExpectationOptions& options) {
  RequireGreater(fmt::format("EvaluateExpectationClaim ({})", result.claim), "bound", bound, 0.0);
  result.kind = ClaimKind::kExpectation;
  result.bound = bound;
  result.alpha = alpha;
  result.trials = static_cast<std::int64_t>(y.size());
  result.violations = 0;  // an expectation claim has no per-trial violations
  result.violation_trials.clear();
  const std::vector<double> levels = !options.truncation_levels.empty()
                                         ? options.truncation_levels
                                         : (std::isfinite(bound) ? stats::TruncationLevelsForBound(bound)
                                                                 : std::vector<double>{});
  const bool finite_sample = std::all_of(y.begin(), y.end(), [](double v) { return std::isfinite(v); });
  result.observed = finite_sample ? stats::SampleMeanAndVariance(y).mean : kInf;
  result.slack = Slack(bound, result.observed);
  if (!levels.empty()) {
    result.interval_lo = stats::TruncatedMeanLowerBound(y, levels, alpha).value;
    result.p_fail = stats::MeanExceedsBoundPValue(y, levels, bound);
  } else {  // bound = +inf cannot be refuted
    result.interval_lo = 0.0;
    result.p_fail = 1.0;
  }
  if (options.variance_bound.has_value() && finite_sample) {
    result.interval_hi = stats::CantelliMeanUpperBound(y, *options.variance_bound, alpha);
    result.p_pass = stats::MeanBelowBoundPValue(y, *options.variance_bound, bound);
  } else {
    // Without a tail assumption (or with an overflowed sample, which a valid
    // variance bound makes a probability-zero event) nothing bounds E[Y] above.
    result.interval_hi = kInf;
    result.p_pass = 1.0;
  }
  SetStatisticalVerdict(result, alpha);
}

void SetStatisticalVerdict(CheckResult& result, double alpha) {
  result.verdict = VerdictOf(result.applicable, result.p_fail, result.p_pass, alpha);
}

void EvaluateTauFamily(CheckResult& result, const std::vector<TauClaim>& family, double delta,
                       double alpha, ViolationRule rule) {
  if (family.empty()) {
    RejectArguments(fmt::format("EvaluateTauFamily ({})", result.claim),
                    "the tau grid is empty, but must have >= 1 point");
  }
  const double G = static_cast<double>(family.size());
  std::vector<CheckResult> per_tau(family.size());
  double min_p_fail = 1.0, max_p_pass = 0.0;
  std::size_t star = family.size() - 1;
  double best_slack = kInf;
  std::vector<std::string> lines;
  for (std::size_t g = 0; g < family.size(); ++g) {
    CheckResult& r = per_tau[g];
    r.claim = result.claim;
    r.applicable = result.applicable;
    EvaluateProbabilityClaim(r, family[g].statistic, family[g].bound, delta, alpha / G, rule);
    min_p_fail = std::min(min_p_fail, r.p_fail);
    max_p_pass = std::max(max_p_pass, r.p_pass);
    if (!std::isnan(r.slack) && r.slack < best_slack) {
      best_slack = r.slack;
      star = g;
    }
    lines.push_back(fmt::format(
        "  tau = {}: bound {:.6g}, (1-delta)-quantile {:.6g}, k/N = {}/{}, "
        "slack {:.4g}, p_fail {:.3g}, p_pass {:.3g}",
        family[g].tau, r.bound, r.observed, r.violations, r.trials, r.slack, r.p_fail, r.p_pass));
  }
  const CheckResult& s = per_tau[star];
  result.kind = ClaimKind::kProbability;
  result.bound = s.bound;
  result.observed = s.observed;
  result.trials = s.trials;
  result.violations = s.violations;
  result.violation_trials = s.violation_trials;
  result.interval_lo = s.interval_lo;
  result.interval_hi = s.interval_hi;
  result.slack = s.slack;
  result.delta = delta;
  result.alpha = alpha;
  result.p_fail = std::min(1.0, G * min_p_fail);
  result.p_pass = max_p_pass;
  SetStatisticalVerdict(result, alpha);
  std::string text = fmt::format("reported tau = {}; per tau:", family[star].tau);
  for (const std::string& l : lines) text += "\n" + l;
  result.notes += (result.notes.empty() ? "" : "\n") + text;
}

FamilywiseSummary ApplyFamilywiseControl(std::vector<CheckResult>& results, double alpha) {
  RequireOpenProbability("ApplyFamilywiseControl", "alpha", alpha);
  FamilywiseSummary summary;
  summary.alpha = alpha;
  std::vector<std::size_t> members;
  std::vector<double> p_fail, p_pass;
  const auto p_or_one = [](double p) { return std::isnan(p) ? 1.0 : std::clamp(p, 0.0, 1.0); };
  for (std::size_t i = 0; i < results.size(); ++i) {
    const CheckResult& r = results[i];
    if (r.kind == ClaimKind::kDeterministic || !r.applicable ||
        r.verdict == Verdict::kNotApplicable) {
      continue;
    }
    members.push_back(i);
    p_fail.push_back(p_or_one(r.p_fail));
    p_pass.push_back(p_or_one(r.p_pass));
  }
  summary.family_size = static_cast<int>(members.size());
  const std::vector<double> fail_adj = stats::HolmAdjustedPValues(p_fail);
  const std::vector<double> pass_adj = stats::HolmAdjustedPValues(p_pass);
  for (std::size_t j = 0; j < members.size(); ++j) {
    CheckResult& r = results[members[j]];
    r.p_fail_holm = fail_adj[j];
    r.p_pass_holm = pass_adj[j];
    // The per-check verdict: re-applying (e.g. after merging runs) starts
    // from it again, so the control is idempotent.
    const Verdict before = r.verdict_unadjusted.value_or(r.verdict);
    r.verdict = before;
    r.verdict_unadjusted.reset();
    // Holm rejects iff the per-check rule holds for the adjusted p-value (verdict.h).
    if (before == Verdict::kFail && !FailDecided(fail_adj[j], alpha)) {
      r.verdict = Verdict::kInconclusive;
      ++summary.downgraded_fail;
    } else if (before == Verdict::kPass && !PassDecided(pass_adj[j], alpha)) {
      r.verdict = Verdict::kInconclusive;
      ++summary.downgraded_pass;
    }
    if (r.verdict != before) {
      r.verdict_unadjusted = before;
      const double adjusted = before == Verdict::kFail ? fail_adj[j] : pass_adj[j];
      r.familywise = fmt::format(
          "{} at level {} alone, but not after Holm over {} statistical checks "
          "(Holm-adjusted p_{} = {:.4g} {} {}): INCONCLUSIVE",
          ToString(before), alpha, members.size(), before == Verdict::kFail ? "fail" : "pass",
          adjusted, adjusted > alpha ? ">" : ">=", alpha);
    } else {
      r.familywise = fmt::format(
          "Holm over {} statistical checks at family-wise level {}: verdict kept "
          "(adjusted p_fail = {:.4g}, p_pass = {:.4g})",
          members.size(), alpha, fail_adj[j], pass_adj[j]);
    }
  }
  return summary;
}

int ExitCodeOf(std::span<const CheckResult> results, bool theorem_applies) {
  const bool refuted = std::any_of(results.begin(), results.end(), [](const CheckResult& r) {
    return !r.finding && !IsPrintedFormCheck(r.claim) && r.verdict == Verdict::kFail;
  });
  if (refuted) return kExitCheckFailed;
  if (!NumericalFailures(results).empty()) return kExitNumerical;
  if (!theorem_applies) return kExitNotApplicable;
  return kExitOk;
}

std::vector<std::string> NumericalFailures(std::span<const CheckResult> results) {
  std::vector<std::string> claims;
  for (const CheckResult& r : results) {
    if (r.numerical_failure) claims.push_back(r.claim);
  }
  return claims;
}


double NumberFromJson(const nlohmann::json& value) {
  if (value.is_number()) return value.get<double>();
  if (value.is_null()) return kNaN;
  if (value.is_string()) {  // the strings of earlier versions, and the names of "non_finite"
    const std::string s = value.get<std::string>();
    if (s == "nan") return kNaN;
    if (s == "inf" || s == "+inf") return kInf;
    if (s == "-inf") return -kInf;
  }
  RejectArgument("NumberFromJson", "value", value.dump(),
                 "a number, null, \"inf\", \"-inf\" or \"nan\"");
}

nlohmann::json ToJson(const CheckResult& r) {
  nlohmann::json j;
  // Non-finite numbers are null; "non_finite" names what each one was.
  nlohmann::json non_finite = nlohmann::json::object();
  const auto Number = [&non_finite](double value, const std::string& key) {
    if (!std::isfinite(value)) non_finite[key] = NonFiniteName(value);
    return FiniteOrNull(value);
  };
  j["claim"] = r.claim;
  j["verdict"] = ToString(r.verdict);
  j["bound"] = Number(r.bound, "bound");
  j["observed"] = Number(r.observed, "observed");
  j["trials"] = r.trials;
  j["violations"] = r.violations;
  j["interval"] = nlohmann::json::array(
      {Number(r.interval_lo, "interval[0]"), Number(r.interval_hi, "interval[1]")});
  j["slack"] = Number(r.slack, "slack");
  j["violation_trials"] = r.violation_trials;
  // Extras.
  j["title"] = r.title;
  j["kind"] = ToString(r.kind);
  j["applicable"] = r.applicable;
  j["finding"] = r.finding;
  j["notes"] = r.notes;
  j["perturb_factor"] = Number(r.perturb_factor, "perturb_factor");
  j["alpha"] = Number(r.alpha, "alpha");
  j["delta"] = Number(r.delta, "delta");
  j["p_fail"] = Number(r.p_fail, "p_fail");
  j["p_pass"] = Number(r.p_pass, "p_pass");
  j["p_fail_holm"] = Number(r.p_fail_holm, "p_fail_holm");
  j["p_pass_holm"] = Number(r.p_pass_holm, "p_pass_holm");
  j["verdict_unadjusted"] =
      r.verdict_unadjusted ? nlohmann::json(ToString(*r.verdict_unadjusted)) : nlohmann::json();
  j["familywise"] = r.familywise;
  if (r.violating_point) {
    nlohmann::json point = nlohmann::json::array();
    for (Eigen::Index i = 0; i < r.violating_point->size(); ++i) {
      point.push_back(Number((*r.violating_point)(i), fmt::format("violating_point[{}]", i)));
    }
    j["violating_point"] = point;
  } else {
    j["violating_point"] = nullptr;
  }
  j["violating_point_note"] = r.violating_point_note;
  j["non_finite"] = non_finite;
  if (r.numerical_failure) j["numerical_failure"] = true;  // absent: false (older outputs)
  if (!r.sequential.is_null()) j["sequential"] = r.sequential;  // absent: fixed design
  return j;
}

CheckResult CheckResultFromJson(const nlohmann::json& j) {
  try {
    // A null number was non-finite when "non_finite" names it (else NaN).
    const nlohmann::json non_finite = j.value("non_finite", nlohmann::json::object());
    const auto Read = [&non_finite](const nlohmann::json& value, const std::string& key) {
      if (value.is_null() && non_finite.contains(key)) return checks::NumberFromJson(non_finite[key]);
      return checks::NumberFromJson(value);
    };
    CheckResult r;
    r.claim = j.at("claim").get<std::string>();
    r.verdict = VerdictFromString(j.at("verdict").get<std::string>());
    r.bound = Read(j.at("bound"), "bound");
    r.observed = Read(j.at("observed"), "observed");
    r.trials = j.at("trials").get<std::int64_t>();
    r.violations = j.at("violations").get<std::int64_t>();
    r.interval_lo = Read(j.at("interval").at(0), "interval[0]");
    r.interval_hi = Read(j.at("interval").at(1), "interval[1]");
    r.slack = Read(j.at("slack"), "slack");
    r.violation_trials = j.at("violation_trials").get<std::vector<std::int64_t>>();
    r.title = j.value("title", "");
    if (j.contains("kind")) r.kind = ClaimKindFromString(j.at("kind").get<std::string>());
    r.applicable = j.value("applicable", true);
    r.notes = j.value("notes", "");
    const auto number = [&](const char* key, double fallback) {
      return j.contains(key) ? Read(j.at(key), key) : fallback;
    };
    r.perturb_factor = number("perturb_factor", 1.0);
    r.alpha = number("alpha", kNaN);
    r.delta = number("delta", kNaN);
    r.p_fail = number("p_fail", kNaN);
    r.p_pass = number("p_pass", kNaN);
    r.p_fail_holm = number("p_fail_holm", kNaN);
    r.p_pass_holm = number("p_pass_holm", kNaN);
    if (j.contains("verdict_unadjusted") && j.at("verdict_unadjusted").is_string()) {
      r.verdict_unadjusted = VerdictFromString(j.at("verdict_unadjusted").get<std::string>());
    }
    r.familywise = j.value("familywise", "");
    if (j.contains("violating_point") && j.at("violating_point").is_array()) {
      const nlohmann::json& p = j.at("violating_point");
      Eigen::VectorXd v(static_cast<Eigen::Index>(p.size()));
      for (std::size_t i = 0; i < p.size(); ++i)
        v(static_cast<Eigen::Index>(i)) = Read(p[i], fmt::format("violating_point[{}]", i));
      r.violating_point = v;
    }
    r.violating_point_note = j.value("violating_point_note", "");
    r.numerical_failure = j.value("numerical_failure", false);
    if (j.contains("sequential")) {
      if (!j.at("sequential").is_object())
        RejectArgument("CheckResultFromJson", "sequential", j.at("sequential").dump(), "an object");
      r.sequential = j.at("sequential");
    }
    return r;
  } catch (const nlohmann::json::exception& e) {
    RejectArguments("CheckResultFromJson", e.what());
  }
}

nlohmann::json ReportToJson(const std::vector<CheckResult>& results,
                            const FamilywiseSummary& familywise) {
  nlohmann::json j;
  j["familywise"] = {{"method", familywise.method},
                     {"alpha", FiniteOrNull(familywise.alpha)},
                     {"family_size", familywise.family_size},
                     {"downgraded_fail", familywise.downgraded_fail},
                     {"downgraded_pass", familywise.downgraded_pass}};
  j["checks"] = nlohmann::json::array();
  j["notes"] = nlohmann::json::array();  // why a number of a check is null
  for (const CheckResult& r : results) {
    nlohmann::json c = ToJson(r);
    for (const auto& [key, what] : c["non_finite"].items()) {
      j["notes"].push_back(fmt::format("checks[{}] ({}): {} is {} (not a JSON number): null",
                                       j["checks"].size(), r.claim, key, what.get<std::string>()));
    }
    j["checks"].push_back(std::move(c));
  }
  return j;
}

}  // namespace boundcheck::checks
