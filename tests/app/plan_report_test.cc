// The planner in the certify report (app/report/plan.h): the operating-characteristic
// section and figure and the summary's sentence on the trials used appear only when the
// run's probability claims carry an anytime "sequential" record, so that a report under
// `--stopping fixed` is the one before issue 28.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "app/report/certify_run.h"
#include "app/report/markdown.h"
#include "app/report/plan.h"
#include "lib/plant_file.h"
#include "tests/test_support.h"

namespace boundcheck::report {
namespace plan_report_test {
namespace {

using testing::Slurp;
using testing::TempDir;

// A probability result with the "sequential" record of docs/checker.md (the keys the
// report reads), as the anytime design writes it.
checks::CheckResult AnytimeResult(const std::string& claim, std::int64_t used, std::int64_t budget,
                                  const std::string& reason) {
  checks::CheckResult r;
  r.claim = claim;
  r.title = claim;
  r.kind = checks::ClaimKind::kProbability;
  r.verdict = checks::Verdict::kPass;
  r.delta = 0.05;
  r.alpha = 0.05;
  r.trials = used;
  r.sequential = {{"method", "e-process-mixture-v1"}, {"stopping", "anytime"}, {"alpha", 0.05},
                  {"family_size", 2},   {"alpha_stop", 0.025},   {"delta", 0.05},
                  {"members", 1},       {"batch_size", 50},      {"budget", budget},
                  {"trials_used", used}, {"reason", reason}};
  return r;
}

CertifyData ExampleWithoutChecks() {
  Problem p = LoadPlantFile(std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/example.toml");
  p.simulation.trials = 16;
  p.simulation.horizon = 100;
  CertifyOptions o;
  o.no_checks = true;
  return RunCertify(p, "", o);
}

TEST_CASE("TheReportPlansTheAnytimeDesignsAndCountsTheTrialsTheyTook", "[report][plan]") {
  CertifyData d = ExampleWithoutChecks();
  d.checks = checks::RunReport{};
  d.checks->results.push_back(AnytimeResult("prop:estim-bound-all-time", 150, 1000, "pass"));
  d.checks->results.push_back(AnytimeResult("eqn:combined-main-result-2", 100, 200, "pass"));
  d.checks->results.push_back(AnytimeResult("theorem:simplified-bound-v3", 1000, 1000, "budget"));
  const TrialTotals t = ProbabilityTrialTotals(d.checks->results);
  CHECK(t.anytime);
  CHECK(t.used == 1250);
  CHECK(t.budget == 2200);
  CHECK(t.batch_size == 50);
  REQUIRE(UsedDesigns(d).size() == 3);
  CHECK(UsedDesigns(d)[1].design.budget == 200);

  TempDir tmp;
  const std::vector<FigureOutcome> figures = DrawPlanFigure(d, tmp.path());
  REQUIRE(figures.size() == 1);
  CHECK(figures[0].name == kPlanFigureName);
  CHECK(figures[0].ok);
  const std::string svg = Slurp(tmp / (std::string(kPlanFigureName) + ".svg"));
  CHECK(svg.find("</svg>") != std::string::npos);
  // Two budgets: two panels, one per design.
  CHECK(svg.find("budget 1000") != std::string::npos);
  CHECK(svg.find("budget 200") != std::string::npos);

  const std::string md = RenderMarkdown(d, figures);
  CHECK(md.find("### 5.1 Operating characteristic of the probability checks") != std::string::npos);
  CHECK(md.find("The probability verdicts took 1250 of 2200 budgeted trials (anytime design, "
                "stopping at the first decisive batch of 50)") != std::string::npos);
  CHECK(md.find("![") != std::string::npos);
  CHECK(md.find(std::string(kPlanFigureName) + ".svg") != std::string::npos);
  // Claims of one design share its row (and its panel).
  CHECK(md.find("| Proposition 2 (prop:estim-bound-all-time): 150 (pass); Theorem 1 "
                "(theorem:simplified-bound-v3): 1000 (budget) | 0.05 | 1000 | 1 | 0.025 |") !=
        std::string::npos);
  CHECK(md.find("| eqn:combined-main-result-2: 100 (pass) | 0.05 | 200 | 1 | 0.025 |") !=
        std::string::npos);
  // The sections after it keep their numbers.
  CHECK(md.find("## 7. Paper findings") != std::string::npos);
}

TEST_CASE("AReportWithoutAnAnytimeDesignHasNoPlanSectionSentenceOrFigure", "[report][plan]") {
  CertifyData d = ExampleWithoutChecks();
  d.checks = checks::RunReport{};
  checks::CheckResult fixed = AnytimeResult("prop:estim-bound-all-time", 1000, 1000, "fixed");
  fixed.sequential = nullptr;  // --stopping fixed: no record
  d.checks->results.push_back(fixed);
  CHECK(!ProbabilityTrialTotals(d.checks->results).anytime);
  TempDir tmp;
  CHECK(DrawPlanFigure(d, tmp.path()).empty());
  CHECK(std::filesystem::is_empty(tmp.path()));
  const std::string md = RenderMarkdown(d, {});
  CHECK(md.find("Operating characteristic") == std::string::npos);
  CHECK(md.find("The probability verdicts took") == std::string::npos);
  CHECK(md.find("## 5. Checks") != std::string::npos);
  CHECK(md.find("## 7. Paper findings") != std::string::npos);
}

TEST_CASE("ThePlannedOperatingPointsAreAtTheTablesRates", "[report][plan]") {
  checks::ClaimDesign d{
      .claim = "x", .delta = 0.05, .budget = 400, .batch_size = 50, .alpha = 0.05, .alpha_stop = 0.05,
      .note = ""};
  const std::vector<ClaimPlan> plans = PlanClaims({d}, 2);
  REQUIRE(plans.size() == 1);
  REQUIRE(plans[0].points.size() == 5);
  for (std::size_t k = 0; k < 5; ++k) {
    CHECK(plans[0].points[k].rate == Approx(kPlanRateMultiples[k] * 0.05));
  }
  // The same numbers whatever the threads.
  const std::vector<ClaimPlan> one = PlanClaims({d}, 1);
  for (std::size_t k = 0; k < 5; ++k) {
    CHECK(one[0].points[k].p_pass == plans[0].points[k].p_pass);
    CHECK(one[0].points[k].expected_trials == plans[0].points[k].expected_trials);
  }
  // A claim with delta >= 1/2 has no rate 2 delta.
  d.delta = 0.6;
  CHECK(PlanClaims({d})[0].points.size() == 4);
  const nlohmann::json j = PlanJson(PlanClaims({d}));
  CHECK(j["claims"][0]["points"].size() == 4);
  CHECK(RateMultipleText(0.1) == "δ/10");
  CHECK(RateMultipleText(2.0) == "2δ");
}

}  // namespace
}  // namespace plan_report_test
}  // namespace boundcheck::report
