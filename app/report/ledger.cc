#include "app/report/ledger.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <utility>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/require.h"

// The composition of the slack ledger (../shared/design/slack-ledger.md §3). Every state
// is bounds/counterfactual.h's EvaluateChain of a set of substitutes; this file decides
// which substitutes go into which chain, in which order, and what each row reports.

namespace boundcheck::ledger {
namespace {

// The links a chain substitutes, in proof order (design §3.1); markov is the terminal
// observation and bound-time is not part of Theorem 2.
bool InChains(LinkId id) { return id != LinkId::kMarkov && id != LinkId::kBoundTime; }

// The classes a chain admits (design §2.1, §3.1): safe = S, calibrated = S + C + X,
// oracle = everything but U (O preferred where there is one).
bool Admits(const std::string& chain, SubstituteClass c) {
  if (c == SubstituteClass::kUser) return false;
  if (chain == "safe") return c == SubstituteClass::kSound;
  if (chain == "calibrated") return c != SubstituteClass::kOracle;
  return true;  // oracle
}

// log10 of a quantity for the d_log10 fields: tau_informative may be 0 (informative at
// once), floored at 1 block.
double Log10Of(double x) { return std::log10(std::max(x, 1.0)); }

ChainState DLog10(const ChainState& s, const ChainState& b) {
  ChainState d;
  d.T0.approx = Log10Of(s.T0.approx) - Log10Of(b.T0.approx);
  d.T0_half_delta.approx = Log10Of(s.T0_half_delta.approx) - Log10Of(b.T0_half_delta.approx);
  d.tau0_prime_approx = Log10Of(s.tau0_prime_approx) - Log10Of(b.tau0_prime_approx);
  d.tau0_prime.approx = d.tau0_prime_approx;
  d.log_K = Log10Of(s.log_K) - Log10Of(b.log_K);
  d.bound_at_tau = Log10Of(s.bound_at_tau) - Log10Of(b.bound_at_tau);
  d.tau_informative = Log10Of(s.tau_informative) - Log10Of(b.tau_informative);
  return d;
}

Effect EffectOf(const ChainState& s, const ChainState& reference) {
  return Effect{s, DLog10(s, reference)};
}

// The quantities of the Shapley tables (JSON keys).
const std::vector<std::string>& ShapleyQuantities() {
  static const std::vector<std::string> q{"T0", "tau0_prime", "log_K", "bound_at_tau",
                                          "tau_informative"};
  return q;
}

double QuantityOf(const ChainState& s, const std::string& key) {
  if (key == "T0") return Log10Of(s.T0.approx);
  if (key == "tau0_prime") return Log10Of(s.tau0_prime_approx);
  if (key == "log_K") return Log10Of(s.log_K);
  if (key == "bound_at_tau") return Log10Of(s.bound_at_tau);
  return Log10Of(s.tau_informative);
}

// The link slack: how much sharper the substitute's constant is than the paper's (>= 1 when
// it helps), in the direction each constant acts.
double LinkSlack(LinkId id, double paper, const Substitute& s, const ChainState& baseline,
                 const bounds::Quantities& q) {
  auto ratio = [](double a, double b) {
    return (b != 0.0 && std::isfinite(a) && std::isfinite(b)) ? a / b
                                                               : std::numeric_limits<double>::quiet_NaN();
  };
  switch (id) {
    case LinkId::kBmsb: {
      // p alone does not say it (a re-selection trades p against Gamma_sb): the factor by
      // which p^2 lambda_min(Gamma_sb) grows, the one e^{-2} carries (def:e).
      ChainOverrides o;
      if (!s.apply) return std::numeric_limits<double>::quiet_NaN();
      s.apply(o);
      if (!o.bmsb || !q.Gamma_sb || !q.bmsb_p) return std::numeric_limits<double>::quiet_NaN();
      auto lambda_min = [](const Eigen::MatrixXd& G) {
        return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(G, Eigen::EigenvaluesOnly)
            .eigenvalues()(0);
      };
      const double p0 = *q.bmsb_p;
      return ratio(o.bmsb->p * o.bmsb->p * lambda_min(o.bmsb->Gamma_sb),
                   p0 * p0 * lambda_min(*q.Gamma_sb));
    }
    case LinkId::kEstimEnvelope:
    case LinkId::kNominalDrift:
      return ratio(s.value, paper);
    case LinkId::kEpsUniform:
      return std::exp(paper - s.value);
    case LinkId::kGrowth:
      if (s.cls == SubstituteClass::kSound) {
        // value = the tau-uniform bound max(|x0|, G/(1 - ||A||^kappa)) against the paper's
        // |x0| + G tau_0' that ln K charges
        return ratio(baseline.log_K - baseline.tau0_prime_approx * std::log(1.0 / baseline.lambda),
                     s.value);
      }
      return ratio(paper, s.value);
    default:
      return ratio(paper, s.value);
  }
}

}  // namespace

ChainState EvaluateSubstitutes(const Problem& problem, const bounds::Quantities& q,
                               const ChainOverrides& base,
                               const std::vector<const Substitute*>& substitutes, double tau_star) {
  ChainOverrides o = base;
  for (const Substitute* s : substitutes) s->apply(o);
  return EvaluateChain(problem, q, o, tau_star);
}

LedgerResult ComputeLedger(const Problem& problem, const bounds::Quantities& q,
                           const LedgerSettings& settings) {
  LedgerResult r;
  r.settings = settings;
  r.tau_star = settings.tau_star > 0.0
                   ? settings.tau_star
                   : static_cast<double>(problem.simulation.horizon / problem.kappa);
  for (const std::string& c : settings.chains) {
    if (c != "safe" && c != "calibrated" && c != "oracle") {
      RejectValue("--chains", "chain", c, "safe, calibrated or oracle", "slack ledger");
    }
  }
  auto wants = [&](const char* order) {
    return std::find(settings.orders.begin(), settings.orders.end(), order) !=
           settings.orders.end();
  };
  // The baseline is the paper (every default); the counterfactual states use eps_policy.
  r.baseline = EvaluateChain(problem, q, {}, r.tau_star);
  r.eps_fraction = *q.epsilon / *q.epsilon_max;
  r.factors = StaticFactorsOf(problem, q);
  r.observed_quantile_at_tau = settings.observed_quantile_at_tau;
  ChainOverrides base;
  base.eps_policy = settings.eps_policy;
  const bool measure = settings.measure_links && !settings.from_results;
  MeasurementSettings ms = settings.measure;
  ms.alpha_envelope = settings.alpha / 2.0;
  ms.alpha_growth = settings.alpha / 2.0;

  // --- the rows and their substitutes ------------------------------------------
  std::vector<Substitute> sound = SoundSubstitutes(problem, q);
  for (const LinkInfo& info : Links()) {
    LedgerRow row;
    row.info = info;
    row.constant = ConstantName(info.id);
    row.paper_value = PaperValue(info.id, problem, q);
    if (auto it = settings.links.find(info.id); it != settings.links.end()) row.choice = it->second;
    for (Substitute& s : sound) {
      if (s.link == info.id && s.apply) row.substitutes.push_back(s);
    }
    r.rows.push_back(std::move(row));
  }
  auto row_of = [&](LinkId id) -> LedgerRow& { return r.rows.at(static_cast<std::size_t>(id)); };
  for (const Substitute& g : settings.given) {
    Substitute s = g;
    s.method = "given: " + s.method;
    if ((s.cls == SubstituteClass::kCalibrated || s.cls == SubstituteClass::kExtrapolated) &&
        s.validation && s.validation->verdict == "FAIL") {
      r.validation_failed = true;
      r.notes.push_back(fmt::format("the given {} substitute of {} FAILED its fresh-trial "
                                    "validation ({} violations in {} trials): refused, not used",
                                    ToString(s.cls), ToString(s.link), s.validation->violations,
                                    s.validation->trials));
    }
    row_of(s.link).substitutes.push_back(std::move(s));
  }
  // The certified / quadrature substitutes of checks/ledger_measurements.h need no simulation.
  auto try_add = [&](LinkId id, auto make) {
    try {
      row_of(id).substitutes.push_back(make());
    } catch (const InputError& e) {
      row_of(id).note = e.what();
    } catch (const NumericalError& e) {
      row_of(id).note = e.what();
    }
  };
  try_add(LinkId::kCeError, [&] { return CertifiedControlError(problem, q); });
  try_add(LinkId::kNoiseJoint, [&] { return JointNoiseExponent(problem, q); });
  {
    // The oracle row of the cited theorem's constants (design §2.2 L4): c_err = 1.
    Substitute o;
    o.link = LinkId::kEstimConstants;
    o.cls = SubstituteClass::kOracle;
    o.value = 1.0;
    o.method = "what if the cited theorem (prop:estim-bound) had c_err = 1";
    o.valid_on = "none (a floor for any proof)";
    o.assumption = "none: an oracle row, never a certificate";
    const bounds::EstimConstants c{1.0, problem.estim_profile.c_T, problem.estim_profile.c_p};
    o.apply = [c](ChainOverrides& x) { x.estim_constants = c; };
    row_of(LinkId::kEstimConstants).substitutes.push_back(std::move(o));
  }
  // User values (class U): validated here (InputError: exit 2), flagged, out of the chains.
  for (LedgerRow& row : r.rows) {
    if (row.choice.mode != LinkMode::kValue) continue;
    ChainOverrides probe;
    ApplyUserValue(row.info.id, row.choice.value, problem, q, probe);
    Substitute u;
    u.link = row.info.id;
    u.cls = SubstituteClass::kUser;
    u.value = row.choice.value;
    u.method = fmt::format("user-given: --link {}={}", ToString(row.info.id), row.choice.value);
    u.valid_on = "unknown";
    u.assumption = "none: user-given and unproven";
    const LinkId id = row.info.id;
    const double v = row.choice.value;
    auto ctx = std::make_shared<std::pair<Problem, bounds::Quantities>>(problem, q);
    u.apply = [id, v, ctx](ChainOverrides& x) { ApplyUserValue(id, v, ctx->first, ctx->second, x); };
    row.substitutes.push_back(std::move(u));
    r.notes.push_back(fmt::format("link {} is user-given (class U, unproven): shown one at a "
                                  "time only, kept out of the safe and calibrated chains",
                                  ToString(id)));
  }
  if (!measure) {
    row_of(LinkId::kEstimEnvelope).note =
        settings.from_results ? "unavailable: --from-results runs no simulation (class C)"
                              : "not measured (no simulation was asked for)";
  }

  // --- the chains, cumulative in proof order ------------------------------------
  std::string headline = "calibrated";
  if (std::find(settings.chains.begin(), settings.chains.end(), headline) == settings.chains.end()) {
    headline = settings.chains.empty() ? "safe" : settings.chains.front();
  }
  std::vector<std::string> chain_names = settings.chains;
  if (std::find(chain_names.begin(), chain_names.end(), headline) == chain_names.end()) {
    chain_names.insert(chain_names.begin(), headline);
  }
  bool envelope_used = false, growth_used = false;
  for (const std::string& name : chain_names) {
    Chain chain;
    ChainOverrides o = base;
    ChainState previous = EvaluateChain(problem, q, o, r.tau_star);
    for (LedgerRow& row : r.rows) {
      const LinkId id = row.info.id;
      // off: left out; paper: the identity; VALUE: class U, kept out of the chains.
      if (!InChains(id) || row.choice.mode != LinkMode::kAuto) continue;
      // The calibrated envelope measures the slack that remains after the earlier
      // substitutes of this chain (design §3.1).
      if (id == LinkId::kEstimEnvelope && measure && Admits(name, SubstituteClass::kCalibrated) &&
          row.choice.mode == LinkMode::kAuto) {
        EnvelopeCalibration details;
        Substitute s = CalibrateEnvelope(problem, q, o, ms, &details);
        s.method = fmt::format("{} chain: {}", name, s.method);
        if (s.validation && s.validation->verdict == "FAIL") {
          r.validation_failed = true;
          r.notes.push_back(fmt::format(
              "the calibrated envelope of the {} chain FAILED its fresh-trial validation "
              "({} violations in {} trials): refused, not used",
              name, s.validation->violations, s.validation->trials));
        }
        if (name == headline) {
          r.confidence.extrapolation_needed = details.extrapolation.needed;
          r.confidence.extrapolation_factor = details.extrapolation.factor;
          r.confidence.extrapolation_assumption = details.extrapolation.assumption;
          r.confidence.extrapolation_diagnostic = details.extrapolation.diagnostic;
        }
        row.substitutes.push_back(std::move(s));
      }
      // The growth UCB (X) when no proved growth bound applies and kappa tau_0' is simulable.
      if (id == LinkId::kGrowth && measure && Admits(name, SubstituteClass::kExtrapolated) &&
          row.choice.mode == LinkMode::kAuto && !GeometricGrowth(problem, q)) {
        if (std::optional<Substitute> g = GrowthUcb(problem, q, previous.tau0_prime_approx, ms)) {
          g->method = fmt::format("{} chain: {}", name, g->method);
          row.substitutes.push_back(std::move(*g));
        }
      }
      int idx = -1;
      for (int i = 0; i < static_cast<int>(row.substitutes.size()); ++i) {
        const Substitute& s = row.substitutes[i];
        const bool measured = s.cls == SubstituteClass::kCalibrated ||
                              s.cls == SubstituteClass::kExtrapolated;
        if (measured && s.method.rfind(name + " chain:", 0) != 0 &&
            s.method.rfind("given:", 0) != 0) {
          continue;  // measured against another chain's upstream shape
        }
        if (!Admits(name, s.cls) || !s.apply) continue;
        if (s.validation && s.validation->verdict == "FAIL") continue;
        auto rank = [&](SubstituteClass c) {
          if (name == "oracle" && c == SubstituteClass::kOracle) return 0;
          if (c == SubstituteClass::kCalibrated) return 1;
          if (c == SubstituteClass::kExtrapolated) return 2;
          return 3;
        };
        if (idx < 0 || rank(s.cls) < rank(row.substitutes[idx].cls)) idx = i;
      }
      if (idx < 0) continue;
      const Substitute& s = row.substitutes[idx];
      s.apply(o);
      const ChainState state = EvaluateChain(problem, q, o, r.tau_star);
      chain.links.push_back(id);
      chain.classes.push_back(s.cls);
      chain.steps.push_back(state);
      row.used[name] = idx;
      if (name == headline) row.cumulative = EffectOf(state, previous);
      if (s.cls == SubstituteClass::kCalibrated || s.cls == SubstituteClass::kExtrapolated) {
        (id == LinkId::kEstimEnvelope ? envelope_used : growth_used) = true;
      }
      previous = state;
    }
    chain.final_state = previous;
    if (std::find(settings.chains.begin(), settings.chains.end(), name) != settings.chains.end()) {
      r.chains[name] = std::move(chain);
    } else {
      r.chains[name] = chain;  // the headline chain, computed for the rows
    }
  }

  // --- one at a time, link slack, elasticities -----------------------------------
  for (LedgerRow& row : r.rows) {
    const LinkId id = row.info.id;
    int idx = -1;
    if (auto it = row.used.find(headline); it != row.used.end()) idx = it->second;
    if (idx < 0) {
      for (int i = 0; i < static_cast<int>(row.substitutes.size()); ++i) {
        const Substitute& s = row.substitutes[i];
        if (s.validation && s.validation->verdict == "FAIL") continue;
        if (s.cls == SubstituteClass::kSound || s.cls == SubstituteClass::kUser ||
            s.cls == SubstituteClass::kOracle) {
          idx = i;
          break;
        }
      }
    }
    if (idx < 0) continue;
    Substitute chosen = row.substitutes[idx];
    // A calibrated envelope was measured against the chain's upstream shape; one at a time
    // it is measured against the paper's (its own calibration, at the plant's horizon).
    if (measure && wants("one") && id == LinkId::kEstimEnvelope &&
        (chosen.cls == SubstituteClass::kCalibrated ||
         chosen.cls == SubstituteClass::kExtrapolated)) {
      MeasurementSettings one = ms;
      one.max_horizon = std::max<std::int64_t>(ms.horizon, problem.simulation.horizon);
      Substitute s = CalibrateEnvelope(problem, q, base, one);
      s.method = "one at a time: " + s.method;
      if (s.validation && s.validation->verdict == "FAIL") {
        r.validation_failed = true;
        r.notes.push_back("the one-at-a-time envelope FAILED its fresh-trial validation: refused");
      } else {
        chosen = s;
      }
      row.substitutes.push_back(std::move(s));
    }
    if (!InChains(id) && id != LinkId::kBoundTime) continue;
    row.link_slack = LinkSlack(id, row.paper_value, chosen, r.baseline, q);
    if (!wants("one") || id == LinkId::kBoundTime) continue;
    const ChainState s = EvaluateSubstitutes(problem, q, base, {&chosen}, r.tau_star);
    row.one_at_a_time = EffectOf(s, r.baseline);
    // Secant elasticities where the substitute's value is the same constant as the paper's
    // (not for bmsb, eps-uniform, fold-K, nor a proved growth bound, whose values summarise
    // a different form).
    const bool same_constant =
        id == LinkId::kGramUpper || id == LinkId::kEstimConstants ||
        id == LinkId::kEstimEnvelope || id == LinkId::kCeError || id == LinkId::kNoiseJoint ||
        id == LinkId::kNominalDrift ||
        (id == LinkId::kGrowth && chosen.cls != SubstituteClass::kSound);
    const double x = (same_constant && chosen.value != 0.0 && row.paper_value / chosen.value > 0.0)
                         ? std::log(chosen.value / row.paper_value)
                         : 0.0;
    if (x != 0.0 && std::isfinite(x)) {
      row.elasticity_tau0 = std::log(s.tau0_prime_approx / r.baseline.tau0_prime_approx) / x;
      row.elasticity_logK = std::log(s.log_K / r.baseline.log_K) / x;
    }
  }

  // --- Shapley by branch (and by link) on the headline chain ---------------------
  if (wants("shapley")) {
    const Chain& h = r.chains.at(headline);
    auto shapley_over = [&](const std::vector<std::string>& names,
                            const std::vector<std::vector<LinkId>>& members) {
      Shapley out;
      const int n = static_cast<int>(names.size());
      for (int i = 0; i < n; ++i) out.groups[names[i]] = members[i];
      std::vector<std::vector<double>> v(ShapleyQuantities().size(),
                                         std::vector<double>(std::size_t{1} << n));
      for (std::uint32_t mask = 0; mask < (1u << n); ++mask) {
        std::set<LinkId> on;
        for (int i = 0; i < n; ++i) {
          if (mask & (1u << i)) on.insert(members[i].begin(), members[i].end());
        }
        std::vector<const Substitute*> subs;
        for (const LedgerRow& row : r.rows) {  // proof order
          if (!on.count(row.info.id)) continue;
          subs.push_back(&row.substitutes.at(row.used.at(headline)));
        }
        const ChainState s = EvaluateSubstitutes(problem, q, base, subs, r.tau_star);
        for (std::size_t k = 0; k < ShapleyQuantities().size(); ++k) {
          v[k][mask] = QuantityOf(s, ShapleyQuantities()[k]);
        }
      }
      // phi_i = sum_{S not containing i} |S|! (n - |S| - 1)! / n! (v(S + i) - v(S)).
      std::vector<double> fact(n + 1, 1.0);
      for (int i = 1; i <= n; ++i) fact[i] = fact[i - 1] * i;
      for (std::size_t k = 0; k < ShapleyQuantities().size(); ++k) {
        const std::string& key = ShapleyQuantities()[k];
        for (int i = 0; i < n; ++i) {
          double phi = 0.0;
          for (std::uint32_t mask = 0; mask < (1u << n); ++mask) {
            if (mask & (1u << i)) continue;
            const int size = __builtin_popcount(mask);
            phi += fact[size] * fact[n - size - 1] / fact[n] *
                   (v[k][mask | (1u << i)] - v[k][mask]);
          }
          out.d_log10[key][names[i]] = phi;
        }
        out.total[key] = v[k][(1u << n) - 1] - v[k][0];
      }
      return out;
    };
    std::vector<std::string> names;
    std::vector<std::vector<LinkId>> members;
    for (Branch b : {Branch::kEstimation, Branch::kPerturbation, Branch::kDrift, Branch::kAssembly}) {
      names.emplace_back(ToString(b));
      members.emplace_back();
      for (LinkId id : h.links) {
        if (InfoOf(id).branch == b) members.back().push_back(id);
      }
    }
    r.shapley = shapley_over(names, members);
    if (settings.shapley_links) {
      std::vector<std::string> link_names;
      std::vector<std::vector<LinkId>> link_members;
      for (LinkId id : h.links) {
        link_names.emplace_back(ToString(id));
        link_members.push_back({id});
      }
      r.shapley_links = shapley_over(link_names, link_members);
    }
  }

  // --- confidence accounting (design §2.3) ---------------------------------------
  if (envelope_used) r.confidence.alpha_split[LinkId::kEstimEnvelope] = ms.alpha_envelope;
  if (growth_used) r.confidence.alpha_split[LinkId::kGrowth] = ms.alpha_growth;
  for (const auto& [id, a] : r.confidence.alpha_split) r.confidence.alpha_total += a;
  r.confidence.statement =
      r.confidence.alpha_total > 0.0
          ? fmt::format("the calibrated chain holds with confidence 1 - {:.4g} over the ledger's "
                        "own simulation and with probability >= 1 - delta over the plant; the "
                        "paper's chain stays the certificate",
                        r.confidence.alpha_total)
          : "every substitute used is proved (class S): the counterfactual chain is a theorem; "
            "the paper's chain stays the certificate";
  for (const auto& [name, chain] : r.chains) {
    if (std::find(chain.links.begin(), chain.links.end(), LinkId::kGrowth) != chain.links.end() &&
        GeometricGrowth(problem, q)) {
      r.notes.push_back(fmt::format(
          "the {} chain uses the geometric growth bound (||A|| < 1): it owes nothing to "
          "learning",
          name));
    }
  }
  return r;
}

}  // namespace boundcheck::ledger
