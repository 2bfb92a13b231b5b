#pragma once
// The slack ledger of theorem:stability-bound-all-epsilon: the composition
// (../shared/design/slack-ledger.md §3): the baseline chain, one row per link (paper
// value, substitutes, link slack, elasticities), the one-at-a-time and cumulative
// (proof order) effects, the Shapley attribution by branch, the safe / calibrated /
// oracle chains and the confidence accounting. The chain itself is evaluated by
// bounds/counterfactual.h; the calibrated and measured substitutes come from
// checks/ledger_measurements.h. JSON, report and figures: app/report/ledger_json.h,
// markdown_ledger.cc, ledger_figures.cc.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bounds/counterfactual.h"
#include "bounds/quantities.h"
#include "checks/ledger_measurements.h"
#include "lib/problem.h"

namespace boundcheck::ledger {

// --link ID=paper|auto|off|VALUE (design §4.1): kPaper the identity, kAuto (default) the
// measured or certified substitute, kOff the link left out of the chains, kValue a
// user-given number (class U: kept out of the S/C chains, flagged in the notes).
enum class LinkMode { kPaper, kAuto, kOff, kValue };
struct LinkChoice {
  LinkMode mode = LinkMode::kAuto;
  double value = 0.0;  // kValue
};

struct LedgerSettings {
  double tau_star = 0.0;  // <= 0: the plant's horizon / kappa
  std::vector<std::string> chains{"safe", "calibrated"};      // of safe, calibrated, oracle
  std::vector<std::string> orders{"one", "proof", "shapley"};  // which effects to compute
  bool shapley_links = false;  // Shapley over links (2^L evaluations) beside the branches
  std::map<LinkId, LinkChoice> links;  // absent: kAuto
  EpsPolicy eps_policy = EpsPolicy::kFraction;
  MeasurementSettings measure;
  double alpha = 0.05;  // split evenly over the C links
  // A certify run's results.json: no simulation; C links are unavailable.
  std::optional<std::string> from_results;
  // Set by the caller from --from-results (the observed (1 - delta)-quantile of |Xbar|
  // at tau_star), when known.
  std::optional<double> observed_quantile_at_tau;
  // Run the measurements of checks/ledger_measurements.h (false: only S substitutes
  // and user values; the C/X rows say "not measured").
  bool measure_links = true;
  // Substitutes supplied by the caller (a replay, a test), added to their links' rows and
  // admitted to every chain their class allows; a C/X one whose validation says "FAIL" is
  // refused and sets validation_failed, like a measured one.
  std::vector<Substitute> given;
};

// The change a substitute makes: the state and d_log10 = log10(state/baseline) of T0,
// tau0_prime (from tau0_prime_approx), log_K, bound_at_tau and tau_informative (the
// other fields of d_log10 are 0).
struct Effect {
  ChainState state;
  ChainState d_log10;
};

struct LedgerRow {
  LinkInfo info;
  std::string constant;       // the constant the link produces (ConstantName)
  double paper_value = 0.0;   // PaperValue
  std::optional<double> observed;  // the empirical counterpart, when measured
  std::string observed_method;
  std::int64_t observed_trials = 0;
  std::vector<Substitute> substitutes;  // every substitute found (all classes)
  // The substitute used in the chains (index into substitutes), per chain name.
  std::map<std::string, int> used;
  LinkChoice choice;
  double link_slack = 1.0;  // paper value / substitute value (>= 1 when the substitute helps)
  double elasticity_tau0 = 0.0, elasticity_logK = 0.0;  // d log tau0' / d log(constant), ...
  std::optional<Effect> one_at_a_time, cumulative;  // nullopt: no substitute for this link
  std::string note;  // why there is no substitute / why a C link is unavailable
};

// Shapley values by branch (and optionally by link): d_log10[quantity][group], quantity in
// T0, tau0_prime, log_K, bound_at_tau, tau_informative; groups sum to the total.
struct Shapley {
  std::map<std::string, std::vector<LinkId>> groups;
  std::map<std::string, std::map<std::string, double>> d_log10;
  std::map<std::string, double> total;  // per quantity: the full change
};

struct Chain {
  std::vector<LinkId> links;       // the links substituted, in proof order
  std::vector<SubstituteClass> classes;
  ChainState final_state;          // JSON key "final"
  // The running states of the cumulative application (one per link of `links`).
  std::vector<ChainState> steps;
};

struct Confidence {
  double alpha_total = 0.0;
  std::map<LinkId, double> alpha_split;
  std::string statement;
  bool extrapolation_needed = false;
  double extrapolation_factor = 1.0;  // kappa tau_0' / H
  std::string extrapolation_assumption, extrapolation_diagnostic;
};

struct LedgerResult {
  LedgerSettings settings;
  double tau_star = 0.0;      // the one used
  double eps_fraction = 0.0;  // the plant's eps / epsilon_max
  ChainState baseline;
  StaticFactors factors;
  std::vector<LedgerRow> rows;  // every link, proof order
  Shapley shapley;
  std::optional<Shapley> shapley_links;
  std::map<std::string, Chain> chains;
  Confidence confidence;
  std::vector<std::string> notes;
  std::optional<double> observed_quantile_at_tau;
  bool validation_failed = false;  // a C substitute failed its fresh-trial validation (exit 1)
};

// The chain state of `base` with `substitutes` applied in the given order (their apply()
// calls compose: the end state does not depend on the order).
ChainState EvaluateSubstitutes(const Problem& problem, const bounds::Quantities& q,
                               const ChainOverrides& base,
                               const std::vector<const Substitute*>& substitutes, double tau_star);

// Requires the theorem's quantities of q (InputError otherwise: exit 2).
LedgerResult ComputeLedger(const Problem& problem, const bounds::Quantities& q,
                           const LedgerSettings& settings);

}  // namespace boundcheck::ledger
