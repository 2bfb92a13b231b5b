#include "app/report/check_run.h"

#include <algorithm>

#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/parallel.h"

namespace boundcheck::report {

std::string OptionWhere(std::string_view command, const OptionText& option, OptionNames names) {
  return fmt::format("{}: {}", command, names == OptionNames::kPython ? option.keyword : option.flag);
}

void WriteCheckOptions(const CheckOptions& o, nlohmann::json& j) {
  j["claims"] = o.claims;
  j["alpha"] = o.alpha;
  j["perturb"] = o.perturb;
  j["scale"] = o.scale;
  j["stopping"] = o.stopping;
  j["batch_size"] = o.batch_size;
}

void ReadCheckOptions(const nlohmann::json& j, CheckOptions& o) {
  o.claims = j.value("claims", o.claims);
  o.alpha = j.value("alpha", o.alpha);
  o.perturb = j.value("perturb", o.perturb);
  o.scale = j.value("scale", o.scale);
  o.stopping = j.value("stopping", o.stopping);
  o.batch_size = j.value("batch_size", o.batch_size);
}

std::vector<std::string> ClaimList(const std::vector<std::string>& claims, const std::string& where) {
  if (claims.empty()) {
    throw InputError(where + " is an empty list, but must name at least one claim");
  }
  std::vector<std::string> out;
  for (const std::string& c : claims) {
    if (std::find(out.begin(), out.end(), c) == out.end()) out.push_back(c);
  }
  return out;
}

checks::CheckContext CheckContextOf(const CheckOptions& o, std::string_view command,
                                    OptionNames names) {
  for (const std::string& label : o.claims) {
    checks::RequireRegisteredCheck(OptionWhere(command, kClaimsOption, names), label);
  }
  checks::CheckContext ctx;
  ctx.perturb = checks::ParsePerturbations(o.perturb, o.claims, command);
  RequireThreadCount(OptionWhere(command, kThreadsOption, names), o.threads);
  checks::RequireSizeScale(OptionWhere(command, kScaleOption, names), o.scale);
  checks::RequireAlpha(OptionWhere(command, kAlphaOption, names), o.alpha);
  ctx.alpha = o.alpha;
  ctx.size_scale = o.scale;
  ctx.threads = ResolveThreads(o.threads);
  try {
    ctx.stopping = checks::StoppingFromString(o.stopping);
  } catch (const InputError&) {
    throw InputError(fmt::format("{} is '{}', but must be anytime or fixed",
                                 OptionWhere(command, kStoppingOption, names), o.stopping));
  }
  if (o.batch_size < 1 || o.batch_size > kMaxBatchSize) {
    throw InputError(fmt::format("{} is {}, but must be in [1, {}]",
                                 OptionWhere(command, kBatchSizeOption, names), o.batch_size,
                                 kMaxBatchSize));
  }
  ctx.batch_size = o.batch_size;
  checks::ValidateContext(ctx);  // the perturbation factors
  return ctx;
}

checks::RunReport RunChecksInTurn(checks::CheckContext ctx, const std::vector<std::string>& claims,
                                  const CheckTurnHooks& hooks) {
  std::vector<const checks::CheckSpec*> selected;
  for (const checks::CheckSpec& s : checks::AllChecks()) {
    if (claims.empty() || std::find(claims.begin(), claims.end(), s.label) != claims.end()) {
      selected.push_back(&s);
    }
  }
  if (ctx.quantities == nullptr && !ctx.quantities_once) {
    ctx.quantities_once = checks::MakeQuantitiesOnce();
  }
  // One family for the whole run, though the checks run one at a time.
  if (ctx.family_size <= 0) ctx.family_size = checks::StatisticalFamilySize(claims);
  checks::RunReport report;
  for (std::size_t i = 0; i < selected.size(); ++i) {
    if (hooks.before) hooks.before(i, selected.size(), selected[i]->label);
    checks::RunReport one = checks::RunChecks(ctx, {selected[i]->label});
    if (hooks.after) hooks.after(one.results.at(0));
    report.results.push_back(std::move(one.results.at(0)));
  }
  report.familywise = checks::ApplyFamilywiseControl(report.results, ctx.alpha);
  return report;
}

}  // namespace boundcheck::report
