#pragma once
// The planner's presentation (issue 28, item 4; docs/report.md, "Operating
// characteristic"): the design of each probability claim (checks::ClaimDesign, from
// checks::ProbabilityDesigns before any simulation, or from a run's "sequential"
// records) and its exact operating characteristic (stats::PlanAt, lib/anytime.h: dynamic
// programming over the batches, no simulation), as `boundcheck plan` prints it (a table,
// or JSON "boundcheck.plan" version 1, docs/schema/plan.schema.json) and as a figure
// (app/report/gnuplot_figure.h) that `plan --figure` writes and `certify` puts in the
// report.
//
// A claim with G members (a per-tau family) is planned as its deciding tau, every other
// tau at rate 0 (stats::PlanAt plans one member); the output says so.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/report/gnuplot_figure.h"
#include "app/report/report_figures.h"
#include "checks/check.h"
#include "checks/sequential.h"
#include "lib/anytime.h"

namespace boundcheck::report {

struct CertifyData;

// The rates of the table, as multiples of delta: 0, delta/10, delta/2, delta, 2 delta.
inline constexpr double kPlanRateMultiples[] = {0.0, 0.1, 0.5, 1.0, 2.0};
// The figure's grid: kPlanFigurePoints rates evenly spaced in [0, kPlanFigureMaxMultiple delta]
// (a step of delta/20, so every rate of the table is on it).
inline constexpr double kPlanFigureMaxMultiple = 3.0;
inline constexpr int kPlanFigurePoints = 61;
// The file stem of the report's figure (certify).
inline constexpr const char* kPlanFigureName = "fig-operating-characteristic";

// The design stats::PlanAt plans for a claim (a family as its deciding member).
stats::AnytimeDesign AnytimeDesignOf(const checks::ClaimDesign& design);

// Whether two claims are planned as one design (the same AnytimeDesignOf: δ, α_stop,
// batch, budget, G): they share a panel of the figure and a row of the report's table.
bool SamePlannedDesign(const checks::ClaimDesign& a, const checks::ClaimDesign& b);

// One claim: its design and its operating points at multiples[k] x delta, the
// kPlanRateMultiples that give a probability (2 delta is left out for delta > 1/2).
struct ClaimPlan {
  checks::ClaimDesign design;
  std::vector<double> multiples;
  std::vector<stats::OperatingPoint> points;
};
// Plans every design (threads: for the PlanAt calls; never changes a number).
std::vector<ClaimPlan> PlanClaims(const std::vector<checks::ClaimDesign>& designs, int threads = 1);

// "0", "δ/10", "δ/2", "δ", "2δ" for the multiples above ("x δ" for another).
std::string RateMultipleText(double multiple);

// The claim's design in one line: "δ = 0.05, budget 1000, batches of 32, G = 12 members,
// α_stop = α/m = 0.05/20 = 0.0025".
std::string DesignText(const checks::ClaimDesign& design);

// The text `boundcheck plan` prints: a header (`heading`, then the method), and per claim
// its design and a table of the operating points.
std::string PlanTable(const std::string& heading, const std::vector<ClaimPlan>& plans);

// The JSON body of `plan --json` (without the envelope: lib/json_output.h's VersionedJson
// adds "format": "boundcheck.plan", "version": 1): "method", "stopping", "alpha",
// "family_size", "alpha_stop", "batch_size", "rate_multiples" and "claims", one object
// per claim with its design and "points" ({rate, rate_over_delta, p_pass, p_fail,
// p_inconclusive, expected_trials, trials_q90}).
nlohmann::json PlanJson(const std::vector<ClaimPlan>& plans);

// The operating-characteristic figure: one panel per distinct planned design (claims
// with the same delta, budget, batch, alpha_stop and G share one, titled with all of their
// labels), each against the true rate p on kPlanFigurePoints rates in [0, 3 delta]:
// P(PASS), P(FAIL), P(INCONCLUSIVE) and E[trials] / budget, with delta marked.
Figure OperatingCharacteristicFigure(const std::string& plant_name,
                                     const std::vector<checks::ClaimDesign>& designs, int threads = 1);

// The designs a certify run used, read back from its results' "sequential" records
// (checks::CheckResult::sequential), with the trials each used; empty under
// `--stopping fixed` (no record) or without checks.
struct UsedDesign {
  checks::ClaimDesign design;
  std::int64_t trials_used = 0;
  std::string reason;  // "pass", "fail", "budget", "not-applicable"
};
std::vector<UsedDesign> UsedDesigns(const std::vector<checks::CheckResult>& results);
std::vector<UsedDesign> UsedDesigns(const CertifyData& data);

// The report's figure (kPlanFigureName) into `folder`, as report_figures.h's: nothing (an
// empty vector) when the run has no anytime design (`--stopping fixed`, no checks), so that
// such a report is the one before issue 28.
std::vector<FigureOutcome> DrawPlanFigure(const CertifyData& data, const std::filesystem::path& folder);

// The totals of the probability verdicts: trials used and budgeted, over the results with
// a "sequential" record; `anytime` false when there is none.
struct TrialTotals {
  bool anytime = false;
  std::int64_t used = 0;
  std::int64_t budget = 0;
  std::int64_t batch_size = 0;  // the run's (0 when the records disagree)
};
TrialTotals ProbabilityTrialTotals(const std::vector<checks::CheckResult>& results);

}  // namespace boundcheck::report
