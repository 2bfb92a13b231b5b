#include "app/report/ledger_json.h"

#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "lib/json_output.h"

namespace boundcheck::report {

// File-local helpers in a named namespace: app/ compiles in unity batches (docs/build-notes.md).
namespace ledger_json {
namespace {

using boundcheck::ledger::ChainState;
using boundcheck::ledger::ExactCount;
using boundcheck::ledger::LedgerRow;
using boundcheck::ledger::Substitute;

// An exact count: the integer, or null beyond 2^64 - 1 (the caller's approx says it).
nlohmann::json CountJson(const ExactCount& c) {
  return c.fits_uint64 ? nlohmann::json(c.value) : nlohmann::json();
}

// The five quantities an effect reports (design §4.3), in key order.
nlohmann::json DLog10Json(const ChainState& d) {
  return {{"T0", d.T0.approx},
          {"tau0_prime", d.tau0_prime_approx},
          {"log_K", d.log_K},
          {"bound_at_tau", d.bound_at_tau},
          {"tau_informative", d.tau_informative}};
}

nlohmann::json EffectJson(const std::optional<ledger::Effect>& e) {
  if (!e) return nullptr;
  return {{"T0", CountJson(e->state.T0)},
          {"tau0_prime_approx", e->state.tau0_prime_approx},
          {"log_K", e->state.log_K},
          {"bound_at_tau", e->state.bound_at_tau},
          {"tau_informative", e->state.tau_informative},
          {"d_log10", DLog10Json(e->d_log10)}};
}

nlohmann::json SubstituteJson(const Substitute& s) {
  nlohmann::json validation;  // null unless validated on fresh trials
  if (s.validation) {
    const ledger::Validation& v = *s.validation;
    validation = {{"trials", v.trials},
                  {"violations", v.violations},
                  {"interval", {v.lower, v.upper}},
                  {"verdict", v.verdict}};
  }
  return {{"class", ToString(s.cls)},   {"value", s.value},         {"method", s.method},
          {"level", s.level},           {"valid_on", s.valid_on},   {"assumption", s.assumption},
          {"validated", s.validated},   {"validation", validation}};
}

nlohmann::json LinkJson(const LedgerRow& r) {
  nlohmann::json substitutes = nlohmann::json::array();
  for (const Substitute& s : r.substitutes) substitutes.push_back(SubstituteJson(s));
  nlohmann::json observed;
  if (r.observed) {
    observed = {{"value", *r.observed}, {"method", r.observed_method}, {"trials", r.observed_trials}};
  }
  return {{"id", ToString(r.info.id)},
          {"labels", r.info.labels},
          {"branch", ToString(r.info.branch)},
          {"bounds", r.info.bounds},
          {"produces", r.info.produces},
          {"paper", {{"constant", r.constant}, {"value", r.paper_value}}},
          {"observed", observed},
          {"substitutes", substitutes},
          {"link_slack", r.link_slack},
          {"elasticity", {{"tau0_prime", r.elasticity_tau0}, {"log_K", r.elasticity_logK}}},
          {"effect",
           {{"one_at_a_time", EffectJson(r.one_at_a_time)},
            {"cumulative", EffectJson(r.cumulative)}}}};
}

nlohmann::json ShapleyJson(const ledger::Shapley& s) {
  nlohmann::json groups = nlohmann::json::object();
  for (const auto& [branch, links] : s.groups) {
    nlohmann::json ids = nlohmann::json::array();
    for (ledger::LinkId id : links) ids.push_back(ToString(id));
    groups[branch] = ids;
  }
  nlohmann::json d = nlohmann::json::object();
  for (const auto& [quantity, by_group] : s.d_log10) {
    nlohmann::json row = nlohmann::json::object();
    for (const auto& [group, value] : by_group) row[group] = value;
    const auto total = s.total.find(quantity);
    if (total != s.total.end()) row["total"] = total->second;
    d[quantity] = row;
  }
  return {{"groups", groups}, {"d_log10", d}};
}

// The proof's dependency graph as the links give it: a node per link and per constant
// it produces, an edge from each link to each of its constants, and the proof order
// (each link to the next).
nlohmann::json GraphJson() {
  nlohmann::json nodes = nlohmann::json::array(), edges = nlohmann::json::array();
  std::set<std::string> constants;
  const std::vector<ledger::LinkInfo>& links = ledger::Links();
  for (std::size_t i = 0; i < links.size(); ++i) {
    const ledger::LinkInfo& l = links[i];
    nodes.push_back({{"id", ToString(l.id)},
                     {"label", l.labels.empty() ? l.bounds : l.labels.front() + ": " + l.bounds}});
    for (const std::string& c : l.produces) {
      if (constants.insert(c).second) nodes.push_back({{"id", "const:" + c}, {"label", c}});
      edges.push_back({ToString(l.id), "const:" + c});
    }
    if (i + 1 < links.size()) edges.push_back({ToString(l.id), ToString(links[i + 1].id)});
  }
  return {{"nodes", nodes}, {"edges", edges}};
}

}  // namespace
}  // namespace ledger_json

nlohmann::json ChainStateJson(const ledger::ChainState& s) {
  return {{"T0", ledger_json::CountJson(s.T0)},
          {"T0_half_delta", ledger_json::CountJson(s.T0_half_delta)},
          {"epsilon", s.epsilon},
          {"epsilon_max", s.epsilon_max},
          {"lambda", s.lambda},
          {"beta", s.beta},
          {"log_N3", s.log_N3},
          {"tau0_prime", ledger_json::CountJson(s.tau0_prime)},
          {"tau0_prime_approx", s.tau0_prime_approx},
          {"log_K", s.log_K},
          {"bound_at_tau", s.bound_at_tau},
          {"bound_sup", s.bound_sup},
          {"bound_limit", s.bound_limit},
          {"tau_informative", s.tau_informative}};
}

nlohmann::json LedgerBody(const ledger::LedgerResult& r) {
  nlohmann::json j;
  j["baseline"] = ChainStateJson(r.baseline);
  j["baseline"]["observed_quantile_at_tau"] =
      r.observed_quantile_at_tau ? nlohmann::json(*r.observed_quantile_at_tau) : nlohmann::json();
  const ledger::StaticFactors& f = r.factors;
  j["factors"] = {{"log10_tau0_prime", f.log10_tau0_prime},
                  {"terms",
                   {{"c_err2", f.terms.c_err2},
                    {"sigma2", f.terms.sigma2},
                    {"p_inv2", f.terms.p_inv2},
                    {"lambda_min_inv", f.terms.lambda_min_inv},
                    {"eps_inv2", f.terms.eps_inv2},
                    {"L", f.terms.L},
                    {"kappa_inv", f.terms.kappa_inv}}},
                  {"L_parts",
                   {{"union_T", f.L_parts.union_T},
                    {"moment_growth", f.L_parts.moment_growth},
                    {"log_det_Gamma_inv", f.L_parts.log_det_Gamma_inv},
                    {"covering", f.L_parts.covering},
                    {"delta", f.L_parts.delta}}}};
  nlohmann::json links = nlohmann::json::array();
  std::vector<std::string> notes = r.notes;
  for (const ledger::LedgerRow& row : r.rows) {
    links.push_back(ledger_json::LinkJson(row));
    if (!row.note.empty()) notes.push_back(fmt::format("{}: {}", ToString(row.info.id), row.note));
  }
  j["links"] = links;
  j["shapley"] = ledger_json::ShapleyJson(r.shapley);
  if (r.shapley_links) j["shapley"]["by_link"] = ledger_json::ShapleyJson(*r.shapley_links);
  j["chains"] = nlohmann::json::object();
  for (const auto& [name, chain] : r.chains) {
    nlohmann::json ids = nlohmann::json::array();
    for (ledger::LinkId id : chain.links) ids.push_back(ToString(id));
    nlohmann::json final_state = ChainStateJson(chain.final_state);
    j["chains"][name] = {{"links", ids}, {"final", final_state}};
  }
  j["graph"] = ledger_json::GraphJson();
  const ledger::Confidence& c = r.confidence;
  j["confidence"] = {{"alpha_total", c.alpha_total},
                     {"statement", c.statement},
                     {"extrapolation",
                      {{"needed", c.extrapolation_needed},
                       {"factor", c.extrapolation_factor},
                       {"assumption", c.extrapolation_assumption},
                       {"diagnostic", c.extrapolation_diagnostic}}}};
  j["notes"] = notes;
  return j;
}

nlohmann::json LedgerSettingsJson(const ledger::LedgerResult& r) {
  const ledger::LedgerSettings& s = r.settings;
  nlohmann::json split = nlohmann::json::object();
  for (const auto& [id, alpha] : r.confidence.alpha_split) split[ToString(id)] = alpha;
  return {{"tau_star", r.tau_star},
          {"eps_policy", ToString(s.eps_policy)},
          {"eps_fraction", r.eps_fraction},
          {"alpha", s.alpha},
          {"alpha_split", split},
          {"trials", s.measure.trials},
          {"horizon", s.measure.horizon},
          {"max_horizon", s.measure.max_horizon},
          {"calibration_start", s.measure.calibration_start},
          {"seed", s.measure.seed},
          {"chains", s.chains},
          {"orders", s.orders}};
}

nlohmann::json LedgerJson(const Problem& problem, const ledger::LedgerResult& r) {
  nlohmann::json j = LedgerBody(r);
  j["plant"] = problem.name;
  j["source"] = problem.source_path;
  j["overrides"] = problem.overrides;
  j["settings"] = LedgerSettingsJson(r);
  return VersionedJson("ledger", std::move(j));
}

}  // namespace boundcheck::report
