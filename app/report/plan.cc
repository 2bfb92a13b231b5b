#include "app/report/plan.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "app/report/certify_run.h"
#include "app/report/format.h"
#include "lib/parallel.h"
#include "lib/strings.h"

namespace boundcheck::report {

namespace {

// The rate of one operating point: a multiple of delta, kept only while it is a
// probability (a claim with delta >= 1/2 has no rate 2 delta).
bool PlanRateIsProbability(double multiple, double delta) { return multiple * delta <= 1.0; }

// stats::PlanAt at each (design, rate) pair, over `threads` (the pairs are independent;
// the numbers do not depend on the split).
std::vector<stats::OperatingPoint> PlanPairs(
    const std::vector<std::pair<stats::AnytimeDesign, double>>& pairs, int threads) {
  std::vector<stats::OperatingPoint> out(pairs.size());
  ParallelFor(static_cast<std::int64_t>(pairs.size()), std::max(1, threads),
              [&](std::int64_t begin, std::int64_t end) {
                for (std::int64_t i = begin; i < end; ++i) {
                  const auto k = static_cast<std::size_t>(i);
                  out[k] = stats::PlanAt(pairs[k].first, pairs[k].second);
                }
              });
  return out;
}

// A probability as the JSON gives it: the programme's sums of nonnegative terms can pass 1
// by a rounding (1 + 2^-52); the schema's [0, 1] holds.
double PlanProbability(double p) { return std::clamp(p, 0.0, 1.0); }

bool SameDesign(const stats::AnytimeDesign& a, const stats::AnytimeDesign& b) {
  return a.delta == b.delta && a.alpha_stop == b.alpha_stop && a.batch_size == b.batch_size &&
         a.budget == b.budget && a.members == b.members;
}

// The panel title of claims sharing one design: their labels when short enough for one
// line of the 800-pixel figure beside the design (about 95 characters in all), else the
// first and how many more (the table beside the figure lists them).
constexpr std::size_t kPlanTitleLabelChars = 42;
std::string PlanPanelLabels(const std::vector<std::string>& labels) {
  const std::string all = Join(labels, ", ");
  if (all.size() <= kPlanTitleLabelChars || labels.size() == 1) return all;
  return fmt::format("{} (+{})", labels.front(), labels.size() - 1);
}

// The design in a panel's title (δ is on its x axis).
std::string PlanPanelDesign(const stats::AnytimeDesign& d) {
  return fmt::format("budget {}, batches of {}, α_stop = {}{}", d.budget, d.batch_size,
                     FormatNumber(d.alpha_stop),
                     d.members > 1 ? fmt::format(", G = {}", d.members) : std::string());
}

}  // namespace

stats::AnytimeDesign AnytimeDesignOf(const checks::ClaimDesign& d) {
  return stats::AnytimeDesign{
      .delta = d.delta, .alpha_stop = d.alpha_stop, .batch_size = d.batch_size, .budget = d.budget,
      .members = d.members};
}

bool SamePlannedDesign(const checks::ClaimDesign& a, const checks::ClaimDesign& b) {
  return SameDesign(AnytimeDesignOf(a), AnytimeDesignOf(b));
}

std::vector<ClaimPlan> PlanClaims(const std::vector<checks::ClaimDesign>& designs, int threads) {
  std::vector<std::pair<stats::AnytimeDesign, double>> pairs;
  for (const checks::ClaimDesign& d : designs) {
    for (const double m : kPlanRateMultiples) {
      if (PlanRateIsProbability(m, d.delta)) pairs.emplace_back(AnytimeDesignOf(d), m * d.delta);
    }
  }
  const std::vector<stats::OperatingPoint> points = PlanPairs(pairs, threads);
  std::vector<ClaimPlan> out;
  std::size_t next = 0;
  for (const checks::ClaimDesign& d : designs) {
    ClaimPlan plan{d, {}, {}};
    for (const double m : kPlanRateMultiples) {
      if (!PlanRateIsProbability(m, d.delta)) continue;
      plan.multiples.push_back(m);
      plan.points.push_back(points[next++]);
    }
    out.push_back(std::move(plan));
  }
  return out;
}

std::string RateMultipleText(double multiple) {
  if (multiple == 0.0) return "0";
  if (multiple == 1.0) return "δ";
  if (multiple == 0.1) return "δ/10";
  if (multiple == 0.5) return "δ/2";
  if (multiple == 2.0) return "2δ";
  return fmt::format("{} δ", FormatNumber(multiple));
}

std::string DesignText(const checks::ClaimDesign& d) {
  return fmt::format("δ = {}, budget {} trials in batches of {}, G = {} member{}, α_stop = α/m = "
                     "{}/{} = {}",
                     FormatNumber(d.delta), d.budget, d.batch_size, d.members,
                     d.members == 1 ? "" : "s", FormatNumber(d.alpha), d.family_size,
                     FormatNumber(d.alpha_stop));
}

std::string PlanTable(const std::string& heading, const std::vector<ClaimPlan>& plans) {
  std::string out = heading + "\n";
  out += fmt::format(
      "exact operating characteristic of the anytime design ({}, docs/checker.md) by dynamic "
      "programming over the batches: no simulation\n",
      stats::kAnytimeMethod);
  for (const ClaimPlan& plan : plans) {
    const checks::ClaimDesign& d = plan.design;
    out += fmt::format("\n{}\n  {}\n", d.claim, DesignText(d));
    out += fmt::format("  {:<18} {:>8} {:>8} {:>15} {:>10} {:>11}\n", "true rate p", "P(PASS)",
                       "P(FAIL)", "P(INCONCLUSIVE)", "E[trials]", "90% trials");
    for (std::size_t k = 0; k < plan.points.size(); ++k) {
      const stats::OperatingPoint& p = plan.points[k];
      const double multiple = plan.multiples[k];
      const std::string rate =
          multiple == 0.0 ? std::string("0")
                          : fmt::format("{} = {}", RateMultipleText(multiple), FormatNumber(p.rate));
      out += fmt::format("  {:<18} {:>8.4f} {:>8.4f} {:>15.4f} {:>10.1f} {:>11}\n", rate, p.p_pass,
                         p.p_fail, p.p_inconclusive, p.expected_trials, p.trials_q90);
    }
    if (!d.note.empty()) out += "  note: " + d.note + "\n";
  }
  return out;
}

nlohmann::json PlanJson(const std::vector<ClaimPlan>& plans) {
  nlohmann::json j;
  j["method"] = stats::kAnytimeMethod;
  j["stopping"] = checks::ToString(checks::Stopping::kAnytime);
  j["rate_multiples"] = nlohmann::json::array();
  for (const double m : kPlanRateMultiples) j["rate_multiples"].push_back(m);
  j["claims"] = nlohmann::json::array();
  for (const ClaimPlan& plan : plans) {
    const checks::ClaimDesign& d = plan.design;
    nlohmann::json c = {{"claim", d.claim},
                        {"delta", d.delta},
                        {"budget", d.budget},
                        {"batch_size", d.batch_size},
                        {"members", d.members},
                        {"alpha", d.alpha},
                        {"family_size", d.family_size},
                        {"alpha_stop", d.alpha_stop},
                        {"note", d.note},
                        {"fixed_design",
                         {{"trials", d.budget},
                          {"method", "exact binomial (Clopper-Pearson), one look"}}},
                        {"points", nlohmann::json::array()}};
    for (std::size_t k = 0; k < plan.points.size(); ++k) {
      const stats::OperatingPoint& p = plan.points[k];
      c["points"].push_back({{"rate", p.rate},
                             {"rate_over_delta", plan.multiples[k]},
                             {"p_pass", PlanProbability(p.p_pass)},
                             {"p_fail", PlanProbability(p.p_fail)},
                             {"p_inconclusive", PlanProbability(p.p_inconclusive)},
                             {"expected_trials", p.expected_trials},
                             {"trials_q90", p.trials_q90}});
    }
    j["claims"].push_back(std::move(c));
  }
  // The run's settings, from the first design (every design of a run shares them).
  if (!plans.empty()) {
    const checks::ClaimDesign& d = plans.front().design;
    j["alpha"] = d.alpha;
    j["family_size"] = d.family_size;
    j["alpha_stop"] = d.alpha_stop;
    j["batch_size"] = d.batch_size;
  }
  return j;
}

Figure OperatingCharacteristicFigure(const std::string& plant_name,
                                     const std::vector<checks::ClaimDesign>& designs, int threads) {
  // The distinct one-member designs, in the order of their first claim.
  std::vector<stats::AnytimeDesign> groups;
  std::vector<std::vector<std::string>> labels;
  for (const checks::ClaimDesign& d : designs) {
    const stats::AnytimeDesign a = AnytimeDesignOf(d);
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const stats::AnytimeDesign& g) { return SameDesign(g, a); });
    if (it == groups.end()) {
      groups.push_back(a);
      labels.emplace_back();
      it = groups.end() - 1;
    }
    labels[static_cast<std::size_t>(it - groups.begin())].push_back(d.claim);
  }
  // The grid of each group: kPlanFigurePoints rates in [0, 3 delta], kept below 1.
  std::vector<std::pair<stats::AnytimeDesign, double>> pairs;
  std::vector<std::size_t> first(groups.size() + 1, 0);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    first[g] = pairs.size();
    for (int i = 0; i < kPlanFigurePoints; ++i) {
      const double m = kPlanFigureMaxMultiple * i / (kPlanFigurePoints - 1);
      if (PlanRateIsProbability(m, groups[g].delta)) pairs.emplace_back(groups[g], m * groups[g].delta);
    }
  }
  first[groups.size()] = pairs.size();
  const std::vector<stats::OperatingPoint> points = PlanPairs(pairs, threads);

  Figure figure;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const stats::AnytimeDesign& a = groups[g];
    Figure panel;
    panel.title = fmt::format("{}{} ({})", g == 0 ? plant_name + ": " : "",
                              PlanPanelLabels(labels[g]), PlanPanelDesign(a));
    panel.xlabel = fmt::format("true violation rate p (δ = {})", FormatNumber(a.delta));
    panel.ylabel = "probability; trials / budget";
    panel.x_lo = 0.0;
    panel.x_hi = std::min(1.0, kPlanFigureMaxMultiple * a.delta);
    Series pass{g == 0 ? "P(PASS)" : "", {}, {}, "lines", 1, 3};
    Series fail{g == 0 ? "P(FAIL)" : "", {}, {}, "lines", 1, 2};
    Series inconclusive{g == 0 ? "P(INCONCLUSIVE): the budget reached" : "", {}, {}, "lines", 2, 8};
    Series trials{g == 0 ? "E[trials] / budget" : "", {}, {}, "lines", 4, 1};
    for (std::size_t k = first[g]; k < first[g + 1]; ++k) {
      const stats::OperatingPoint& p = points[k];
      for (Series* s : {&pass, &fail, &inconclusive, &trials}) s->x.push_back(p.rate);
      pass.y.push_back(p.p_pass);
      fail.y.push_back(p.p_fail);
      inconclusive.y.push_back(p.p_inconclusive);
      trials.y.push_back(p.expected_trials / static_cast<double>(a.budget));
    }
    panel.series = {pass, fail, inconclusive, trials,
                    Series{g == 0 ? "p = δ (the claim's boundary)" : "", {a.delta, a.delta}, {0.0, 1.0},
                           "lines", 3, 7}};
    if (g == 0) {
      figure = std::move(panel);
    } else {
      figure.panels.push_back(std::move(panel));
    }
  }
  if (groups.empty()) figure.title = plant_name + ": no probability claim";
  return figure;
}

std::vector<UsedDesign> UsedDesigns(const std::vector<checks::CheckResult>& results) {
  std::vector<UsedDesign> out;
  for (const checks::CheckResult& r : results) {
    const nlohmann::json& s = r.sequential;
    if (!checks::IsAnytimeRecord(s)) continue;
    UsedDesign u;
    u.design.claim = r.claim;
    u.design.delta = s.value("delta", r.delta);
    u.design.budget = s.value("budget", std::int64_t{0});
    u.design.batch_size = s.value("batch_size", checks::kDefaultBatchSize);
    u.design.members = s.value("members", 1);
    u.design.alpha = s.value("alpha", r.alpha);
    u.design.family_size = s.value("family_size", 1);
    u.design.alpha_stop = s.value("alpha_stop", u.design.alpha);
    u.trials_used = s.value("trials_used", r.trials);
    u.reason = s.value("reason", std::string());
    if (!(u.design.delta > 0.0 && u.design.delta < 1.0) || u.design.budget < 1 ||
        u.design.batch_size < 1) {
      continue;  // nothing to plan (a record without a design)
    }
    out.push_back(std::move(u));
  }
  return out;
}

std::vector<UsedDesign> UsedDesigns(const CertifyData& d) {
  if (!d.checks) return {};
  return UsedDesigns(d.checks->results);
}

std::vector<FigureOutcome> DrawPlanFigure(const CertifyData& d, const std::filesystem::path& folder) {
  const std::vector<UsedDesign> used = UsedDesigns(d);
  if (used.empty()) return {};
  std::vector<checks::ClaimDesign> designs;
  for (const UsedDesign& u : used) designs.push_back(u.design);
  const Figure figure =
      OperatingCharacteristicFigure(d.problem.name, designs, ResolveThreads(d.options.threads));
  FigureOutcome o;
  o.name = kPlanFigureName;
  o.title = fmt::format("{}: operating characteristic of the probability checks (anytime design)",
                        d.problem.name);
  const FigureResult r = DrawSvg(figure, (folder / (o.name + ".svg")).string());
  o.ok = r.ok;
  o.failed = r.failed;
  o.error = r.error;
  return {o};
}

TrialTotals ProbabilityTrialTotals(const std::vector<checks::CheckResult>& results) {
  TrialTotals t;
  bool first = true;
  for (const checks::CheckResult& r : results) {
    const nlohmann::json& s = r.sequential;
    if (!checks::IsAnytimeRecord(s)) continue;
    t.anytime = true;
    t.used += s.value("trials_used", r.trials);
    t.budget += s.value("budget", std::int64_t{0});
    const std::int64_t b = s.value("batch_size", std::int64_t{0});
    if (first) {
      t.batch_size = b;
    } else if (t.batch_size != b) {
      t.batch_size = 0;
    }
    first = false;
  }
  return t;
}

}  // namespace boundcheck::report
