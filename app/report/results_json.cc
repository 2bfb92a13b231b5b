#include "app/report/results_json.h"

#include "app/report/format.h"
#include "app/report/ledger_json.h"
#include "app/report/verdict.h"
#include "bounds/quantities_io.h"
#include "lib/json_output.h"
#include "lib/quantile.h"

namespace boundcheck::report {

nlohmann::json ResultsJson(const CertifyData& d, const std::vector<FigureOutcome>& figures) {
  const Problem& p = d.problem;
  nlohmann::json j;
  // "format", "version" (and "notes", "boundcheck_version"): VersionedJson below.
  j["plant"] = {{"name", p.name},
                {"n", p.n()},
                {"m", p.m()},
                {"kappa", p.kappa},
                {"kappa_given", p.kappa_given},
                {"A", MatrixToJson(p.A)},
                {"B", MatrixToJson(p.B)},
                {"x0", JsonArray(std::vector<double>(p.x0.data(), p.x0.data() + p.x0.size()))},
                {"disturbance_law", ToString(p.w_law)},
                {"Sigma_W", MatrixToJson(p.Sigma_W)},
                {"u_max", p.u_max},
                {"C", p.C},
                {"D", p.D()},
                {"excitation_law", ToString(p.v_law)},
                {"A0", MatrixToJson(p.A0)},
                {"B0", MatrixToJson(p.B0)},
                {"delta", p.delta}};
  j["settings"] = {{"mode", sim::ToString(d.options.uncontrolled ? sim::Mode::kUncontrolled
                                                                          : sim::Mode::kAlgorithm1)},
                   {"trials", p.simulation.trials},
                   {"horizon", p.simulation.horizon},
                   {"seed", p.simulation.seed},
                   {"scale", d.options.scale},
                   {"alpha", d.options.alpha},
                   {"claims", d.options.claims},
                   {"perturb", d.options.perturb},
                   {"no_checks", d.options.no_checks},
                   {"command", CanonicalCommand(d)},
                   {"overrides", p.overrides}};
  std::vector<std::string> failing;
  for (const auto* a : bounds::FailingEvaluated(d.quantities, bounds::kTheoremResult)) {
    failing.push_back(a->id);
  }
  nlohmann::json findings = nlohmann::json::array();
  if (d.checks) {
    for (const auto& c : d.checks->results) {
      if (IsPaperFinding(c)) {
        findings.push_back({{"claim", c.claim}, {"verdict", checks::ToString(c.verdict)}});
      }
    }
  }
  j["status"] = {{"exit_code", ExitCodeOf(d)},
                 {"verdict", VerdictLine(d)},
                 {"theorem_applies", d.quantities.TheoremApplies()},
                 {"failing_assumptions", failing},
                 {"paper_findings", findings}};
  j["bounds"] = bounds::ToJson(d.quantities, p);
  if (d.simulation) {
    const SimulationSummary& s = *d.simulation;
    j["simulation"] = {
        {"mode", sim::ToString(s.result.mode)},
        {"trials", s.result.trials},
        {"horizon", s.result.horizon},
        {"seed", s.result.seed},
        {"kernel", s.result.kernel},
        {"fallback_solves", s.result.fallback_solves},
        {"learning_block_starts", s.result.learning_block_starts()},
        {"disturbance_law", s.result.disturbance_law},
        {"quantile_definition", sim::ToString(sim::QuantileDefinition::kInverseEcdf)},
        {"max_control_norm", s.max_control_norm},
        {"control_norm",
         {{"t", JsonArray(s.control_t)},
          {"max", JsonArray(s.control_max)},
          {"p90", JsonArray(s.control_p90)}}},
        {"state_norm",
         {{"t", JsonArray(s.t)},
          {"median", JsonArray(s.state_median)},
          {"p90", JsonArray(s.state_p90)}}},
        {"subsampled_norm",
         {{"tau", JsonArray(s.tau)},
          {"median", JsonArray(s.subsampled_median)},
          {"p90", JsonArray(s.subsampled_p90)},
          {"quantile_1_minus_delta", JsonArray(s.subsampled_q)}}},
        {"estimation_error",
         {{"t", JsonArray(s.estimation_t)},
          {"quantile_1_minus_delta", JsonArray(s.estimation_q)}}}};
  } else {
    j["simulation"] = nullptr;
  }
  j["theorem_bound_curve"] =
      d.theorem_bound.x.empty()
          ? nlohmann::json()
          : nlohmann::json{{"tau", JsonArray(d.theorem_bound.x)},
                           {"bound", JsonArray(d.theorem_bound.y)},
                           {"note", "the first point is tau = 0, drawn at tau = 1"}};
  j["estimation_bound_curve"] = d.estimation_bound.x.empty()
                                    ? nlohmann::json{{"missing", d.estimation_bound_missing}}
                                    : nlohmann::json{{"T", JsonArray(d.estimation_bound.x)},
                                                     {"e", JsonArray(d.estimation_bound.y)}};
  if (d.checks) {
    // Each entry's `finding`: a check of a printed form (verdict.h), never the plant's verdict.
    j["checks"] = checks::ReportToJson(d.checks->results, d.checks->familywise);
    // The anytime design's totals (checks/sequential.h); absent under --stopping fixed,
    // whose results.json is the one-look design's as before.
    if (d.options.stopping != checks::ToString(checks::Stopping::kFixed)) {
      j["stopping"] = checks::StoppingJson(d.checks->results, d.options.batch_size);
    }
  } else {
    j["checks"] = {{"skipped", d.checks_skipped}};
  }
  // certify --ledger: the ledger without its plant and settings (app/report/ledger_json.h).
  if (d.ledger) j["ledger"] = LedgerBody(*d.ledger);
  j["figures"] = nlohmann::json::array();
  for (const FigureOutcome& f : figures) {
    j["figures"].push_back({{"name", f.name},
                            {"file", f.name + ".svg"},
                            {"title", f.title},
                            {"ok", f.ok},
                            {"skipped", f.skipped},
                            {"error", f.error}});
  }
  if (d.options.deterministic) {
    j["run"] = nullptr;
  } else {
    j["run"] = {{"command_line", d.options.command_line},
                {"git_commit", d.run.git_commit},
                {"machine", d.run.machine},
                {"nproc", d.run.nproc},
                {"threads", d.run.threads},
                {"seconds",
                 {{"bounds", d.run.seconds_bounds},
                  {"simulation", d.run.seconds_simulation},
                  {"checks", d.run.seconds_checks},
                  {"total", d.run.seconds_total}}}};
  }
  return VersionedJson("results", RoundNumbers(j));
}

}  // namespace boundcheck::report
