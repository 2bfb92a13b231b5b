#include "bounds/counterfactual.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <boost/math/constants/constants.hpp>
#include <fmt/format.h>

#include "bounds/bmsb.h"
#include "bounds/bmsb_select.h"
#include "bounds/reachability.h"
#include "bounds/stability.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"

// How the chain is evaluated (docs/ledger.md, "How the chain is evaluated").
//
// A chain state is the paper's computation of theorem:stability-bound-all-epsilon run
// again with some inputs replaced. The replacements sit where the paper's constants are
// used, inside the bounds/ functions themselves (DriftHooks of bounds/drift.h,
// EstimationHooks of bounds/estim_bound_all_time.h, drift.hooks.growth_* read by ln K in
// bounds/stability.cc); this file only fills them in and then calls EpsilonMax,
// TheoremBoundParts, T0Count, Lambda, Beta and LogN3 exactly as bounds/quantities.cc
// does. With ChainOverrides{} every hook is empty and the state is the Quantities of
// `bounds --json`, bit for bit (tests/bounds/counterfactual_test.cc, on every committed
// plant). The only arithmetic of its own is at the assembly level, where the paper has
// no function to call: the min of the two cases (both existing functions), its sup and
// the informative time under that min.

namespace boundcheck::ledger {
namespace {

constexpr const char* kTheorem = "theorem:stability-bound-all-epsilon";

std::vector<LinkInfo> MakeLinks() {
  using B = Branch;
  return {
      {LinkId::kBmsb, {"assump:bmsb", "def:bmsb"}, B::kEstimation,
       "the BMSB constants (an input of the proof)", {"k", "Gamma_sb", "p"}},
      {LinkId::kGramUpper,
       {"eqn:prop-estim-bound-all-time-5", "eqn:prop-estim-bound-all-time-6",
        "eqn:prop-estim-bound-all-time-7", "eqn:prop-estim-bound-all-time-8",
        "eqn:prop-estim-bound-all-time-11"},
       B::kEstimation, "second-moment growth and Markov on the Gram matrix",
       {"C_1(T) = f_2(T)", "Gamma_bar"}},
      {LinkId::kEstimConstants, {"prop:estim-bound", "eqn:estim-bound-conclusion"},
       B::kEstimation, "prop:estim-bound at one T (the cited theorem's constants)",
       {"c_err", "c_T", "c_p"}},
      {LinkId::kUnionT,
       {"eqn:prop-estim-bound-all-time-13", "eqn:prop-estim-bound-all-time-16",
        "eqn:prop-estim-bound-all-time-17"},
       B::kEstimation, "the union bound over T with delta' = delta/(c(T+1)^2)",
       {"e(T, delta, x0)", "T_0(delta, x0)"}},
      {LinkId::kEstimEnvelope, {"prop:estim-bound-all-time", "def:e", "def:T_0"}, B::kEstimation,
       "the estimation error over all T (L1-L5 together)", {"e(T, delta/2, x0)", "T_0"}},
      {LinkId::kCeError,
       {"lemma:control-error", "lemma:control-error-simplified", "lemma:sat-func-bound",
        "lemma:unit-ball-error", "def:M_q", "def:m_q"},
       B::kPerturbation, "the control error |Delta u| <= M_q D eps", {"q_1..q_10", "m_q", "M_q"}},
      {LinkId::kNoiseJoint, {"eqn:lemma-stability-deterministic-param-1"}, B::kDrift,
       "E e^{|c + Vbar + Wbar|} <= e^{|c|} e^{M_Vbar} e^{M_Wbar}", {"M_Vbar", "M_Wbar"}},
      {LinkId::kNominalDrift,
       {"eqn:lemma-stability-deterministic-param-2", "eqn:lemma-stability-deterministic-param-3"},
       B::kDrift, "the nominal drift |c*(z)| - |z| <= -D/||R_*^dagger|| off K",
       {"-D/||R_*^dagger||"}},
      {LinkId::kDriftCe,
       {"eqn:lemma-stability-deterministic-param-4", "eqn:lemma-stability-deterministic-param-6",
        "def:lambda", "def:beta"},
       B::kDrift, "the control error in the drift, ||R_*(Delta u)|| <= ||R_*|| M_q D eps",
       {"lambda(eps)", "beta(eps)", "epsilon_max"}},
      {LinkId::kEpsUniform,
       {"eqn:prop-stability-random-varying-param-5", "eqn:combined-main-result-3"}, B::kDrift,
       "lambda(e(kappa i)) <= lambda(eps), beta(e(kappa i)) <= beta(eps) for i >= tau_0'",
       {"N_3"}},
      {LinkId::kGrowth,
       {"eqn:theorem-stability-final-1", "eqn:theorem-stability-final-5",
        "eqn:combined-main-result-1", "eqn:combined-main-result-2"},
       B::kAssembly, "the worst-case growth E e^{|Xbar_tau|} <= e^{|x0| + G tau}", {"G"}},
      {LinkId::kFoldK,
       {"eqn:cor-stability-bound-all-epsilon-4", "eqn:cor-stability-bound-all-epsilon-5",
        "eqn:combined-main-result-4"},
       B::kAssembly, "folding Case 2 into K lambda^tau", {"K"}},
      {LinkId::kMarkov,
       {"eqn:prop-stability-random-varying-param-15", "eqn:prop-stability-random-varying-param-16",
        "eqn:theorem-stability-final-8"},
       B::kTerminal, "Markov's inequality and the delta split", {"ln(2/delta)"}},
      {LinkId::kBoundTime, {"lemma:bound-time-stable", "theorem:simplified-bound-v3"},
       B::kTerminal, "tau_0' <= L_2 + L_1 ln(1/delta)", {"L_1..L_5", "N_1", "N_2"}},
  };
}

void RequireTheoremQuantities(const char* function, const bounds::Quantities& q) {
  if (!q.epsilon || !q.epsilon_max || !q.log_K || !q.tau0_prime_approx || !q.T0 ||
      !q.T0_half_delta) {
    RejectArguments(function,
                    "the plant's theorem quantities are undefined (epsilon, T_0, tau_0', ln K), "
                    "but the ledger needs a plant on which theorem:stability-bound-all-epsilon "
                    "is evaluated",
                    kTheorem);
  }
}

}  // namespace

const std::vector<LinkInfo>& Links() {
  static const std::vector<LinkInfo> links = MakeLinks();
  return links;
}

const LinkInfo& InfoOf(LinkId id) { return Links().at(static_cast<std::size_t>(id)); }

// ------------------------------------------------------------- the chain ---

bounds::EstimationInputs ChainEstimationInputs(const Problem& problem, const bounds::Quantities& q,
                                               const ChainOverrides& o) {
  const std::optional<bounds::EstimationInputs> base = bounds::EstimationInputsOf(problem, q);
  if (!base) {
    RejectArguments("EvaluateChain",
                    "the plant has no BMSB constants or no sub-Gaussian proxy of W, but the "
                    "ledger needs the estimation inputs of def:e",
                    "prop:estim-bound-all-time");
  }
  bounds::EstimationInputs in = *base;
  if (o.bmsb) {
    in.k = o.bmsb->k;
    in.p = o.bmsb->p;
    in.Gamma_sb = o.bmsb->Gamma_sb;
  }
  if (o.estim_constants) in.constants = *o.estim_constants;
  in.hooks.moment = o.moment_bound;
  if (o.moment_bound == bounds::MomentBound::kGeometric) in.hooks.norm_A = q.norm_A;
  in.hooks.envelope_scale = o.envelope_scale;
  in.hooks.burn_in = o.burn_in;
  return in;
}

bounds::DriftInputs ChainDriftInputs(const Problem& problem, const bounds::Quantities& q,
                                     const ChainOverrides& o) {
  const std::optional<bounds::DriftInputs> base = bounds::DriftInputsOf(problem, q);
  if (!base) {
    RejectArguments("EvaluateChain",
                    "m_q or M_q is undefined, but the ledger needs the drift inputs of def:lambda",
                    "lemma:control-error-simplified");
  }
  bounds::DriftInputs in = *base;
  in.hooks.nominal_drift = o.nominal_drift;
  if (!o.noise_terms.empty()) {
    in.hooks.noise_terms = o.noise_terms;
  } else if (o.noise_exponent) {
    in.hooks.noise_terms = {*o.noise_exponent};
  }
  in.hooks.control_error = o.ce_error;
  switch (o.growth.form) {
    case GrowthForm::kPaper:
      break;
    case GrowthForm::kValue:
      in.hooks.growth_exponent = o.growth.value;
      break;
    case GrowthForm::kGeometric: {
      // The F6 line before eqn:theorem-stability-final-5: with a = ||A||^kappa < 1,
      // ln E e^{|Xbar_tau|} <= a^tau |x0| + G (1 - a^tau)/(1 - a) <= max(|x0|, G/(1 - a))
      // for every tau, G with the noise terms of this chain.
      if (!(q.norm_A < 1.0)) {
        RejectValue("EvaluateChain", "||A||", q.norm_A, "< 1 for the geometric growth",
                    "eqn:theorem-stability-final-5");
      }
      const double G = bounds::WorstCaseGrowthExponent(in);
      const double a = std::pow(q.norm_A, problem.kappa);
      in.hooks.growth_initial = std::max(problem.x0.norm(), G / (1.0 - a));
      in.hooks.growth_exponent = 0.0;
      break;
    }
  }
  return in;
}

double ChainEpsilon(const Problem& problem, const bounds::Quantities& q, const ChainOverrides& o) {
  RequireTheoremQuantities("ChainEpsilon", q);
  const bounds::DriftInputs drift = ChainDriftInputs(problem, q, o);
  const double eps_max = bounds::EpsilonMax(drift);
  if (!(eps_max > 0.0)) {
    RejectValue("EvaluateChain", "epsilon_max", eps_max, "> 0 after the overrides",
                "assump:large-sat-level");
  }
  switch (o.eps_policy) {
    case EpsPolicy::kFixed:
      return *q.epsilon;
    case EpsPolicy::kMinSup:
      return bounds::EpsilonMinimisingSupBound(problem.delta, problem.kappa, drift,
                                               ChainEstimationInputs(problem, q, o));
    case EpsPolicy::kFraction:
      break;
  }
  if (o.eps_fraction) {
    RequireInInterval("EvaluateChain", "eps_fraction", *o.eps_fraction, {0.0, 1.0, true, true},
                      kTheorem);
    return *o.eps_fraction * eps_max;
  }
  // The plant's eps itself while epsilon_max is the plant's (the identity), else the
  // same fraction of the new epsilon_max.
  if (eps_max == *q.epsilon_max) return *q.epsilon;
  return (*q.epsilon / *q.epsilon_max) * eps_max;
}

ChainState EvaluateChain(const Problem& problem, const bounds::Quantities& q,
                         const ChainOverrides& o, double tau_star) {
  RequireTheoremQuantities("EvaluateChain", q);
  RequireFiniteNonnegative("EvaluateChain", "tau_star", tau_star, kTheorem);
  const bounds::EstimationInputs est = ChainEstimationInputs(problem, q, o);
  const bounds::DriftInputs drift = ChainDriftInputs(problem, q, o);
  ChainState s;
  s.epsilon_max = bounds::EpsilonMax(drift);
  s.epsilon = ChainEpsilon(problem, q, o);
  // As bounds/quantities.cc: T_0(delta), T_0(delta/2) and the theorem's parts.
  s.T0 = bounds::T0Count(bounds::FailureProbability::FromDelta(problem.delta), est);
  s.T0_half_delta = bounds::T0Count(bounds::FailureProbability::FromDelta(problem.delta / 2.0), est);
  const bounds::StabilityBoundParts parts = bounds::TheoremBoundParts(
      s.epsilon, bounds::FailureProbability::FromDelta(problem.delta), problem.kappa, drift, est);
  s.lambda = bounds::Lambda(drift, s.epsilon);
  s.beta = bounds::Beta(drift, s.epsilon);
  if (!(s.lambda < 1.0)) {
    RejectValue("EvaluateChain", "lambda(epsilon)", s.lambda, "< 1 in double precision", kTheorem);
  }
  s.log_N3 = parts.log_N3;
  s.tau0_prime = parts.tau0_prime;
  s.tau0_prime_approx = parts.tau0_prime.approx;
  s.log_K = parts.log_K;
  // L13: the limit along the shrinking estimation error, beta(0)/(1 - lambda(0)).
  s.bound_limit = o.eps_uniform ? parts.log_2_over_delta + bounds::LogN3(drift, 0.0)
                                : parts.Limit();
  if (o.assembly == Assembly::kFoldedK) {
    s.bound_at_tau = parts.At(tau_star);
    s.bound_sup = parts.Sup();
    s.tau_informative = parts.InformativeTime();
    return s;
  }
  // L16: min(Case 1, Case 2); Case 1 (At) decreases in tau, Case 2 does not decrease.
  const double norm_x0 = est.norm_x0;
  auto case2 = [&](double tau) {
    return bounds::LogWorstCaseGrowthBound(tau, parts.log_2_over_delta, drift, norm_x0);
  };
  s.bound_at_tau = std::min(parts.At(tau_star), case2(tau_star));
  const double G = bounds::WorstCaseGrowthExponent(drift);
  if (case2(0.0) >= parts.At(0.0)) {
    s.bound_sup = parts.At(0.0);
  } else if (G == 0.0) {
    s.bound_sup = case2(0.0);
  } else {
    // The sup of the min is at the crossing; bracket it and bisect. For tau <= lo the min is
    // <= case2(lo) <= case2(hi), for tau >= hi it is <= At(hi) <= At(lo), and in between
    // <= case2(hi): so max(case2(hi), At(lo)) bounds the sup from above.
    double lo = 0.0, hi = 1.0;
    while (case2(hi) < parts.At(hi)) {
      lo = hi;
      hi *= 2.0;
      if (!(hi < 1e300)) throw NumericalError("EvaluateChain: no crossing of the two cases", hi);
    }
    for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      (case2(mid) < parts.At(mid) ? lo : hi) = mid;
    }
    s.bound_sup = std::max(case2(hi), parts.At(lo));
  }
  // inf{tau : min(At, case2)(t) <= Limit + 1 for all t >= tau}: At does so on
  // [InformativeTime, oo), case2 on an initial interval [0, tau_c] (all of [0, oo) when
  // G = 0 and case2 <= Limit + 1); their union is [0, oo) when they overlap.
  const double level = parts.Limit() + 1.0;
  const double tau_main = parts.InformativeTime();
  double tau_c = -1.0;
  if (case2(0.0) <= level) {
    tau_c = G == 0.0 ? std::numeric_limits<double>::infinity()
                     : (level - case2(0.0)) / G;
  }
  s.tau_informative = tau_c >= tau_main ? 0.0 : tau_main;
  return s;
}

// ---------------------------------------------------------- paper values ---

std::string ConstantName(LinkId id) {
  switch (id) {
    case LinkId::kBmsb: return "p";
    case LinkId::kGramUpper: return "t^2 in f_2 (at t_eps)";
    case LinkId::kEstimConstants: return "c_err";
    case LinkId::kUnionT: return "(T+1)^2 in s(T)";
    case LinkId::kEstimEnvelope: return "S-hat";
    case LinkId::kCeError: return "M_q (Delta'(0)/D)";
    case LinkId::kNoiseJoint: return "M_Vbar + M_Wbar";
    case LinkId::kNominalDrift: return "-D/||R_*^dagger||";
    case LinkId::kDriftCe: return "||R_*||";
    case LinkId::kEpsUniform: return "ln N_3";
    case LinkId::kGrowth: return "G";
    case LinkId::kFoldK: return "B(tau*)";
    case LinkId::kMarkov: return "ln(2/delta)";
    case LinkId::kBoundTime: return "L_2 + L_1 ln(2/delta)";
  }
  return "?";
}

double PaperValue(LinkId id, const Problem& problem, const bounds::Quantities& q) {
  RequireTheoremQuantities("PaperValue", q);
  const bounds::DriftInputs drift = ChainDriftInputs(problem, q, {});
  switch (id) {
    case LinkId::kBmsb: return *q.bmsb_p;
    case LinkId::kGramUpper: {
      const double t = StaticFactorsOf(problem, q).t_eps;
      return t * t;
    }
    case LinkId::kEstimConstants: return problem.estim_profile.c_err;
    case LinkId::kUnionT: {
      const double t = StaticFactorsOf(problem, q).t_eps;
      return (t + 1.0) * (t + 1.0);
    }
    case LinkId::kEstimEnvelope: return 1.0;
    case LinkId::kCeError: return drift.M_q;
    case LinkId::kNoiseJoint: return q.M_Vbar + q.M_Wbar;
    case LinkId::kNominalDrift: return -(drift.D / drift.norm_R_pinv);
    case LinkId::kDriftCe: return q.norm_R;
    case LinkId::kEpsUniform: return *q.log_N3;
    case LinkId::kGrowth: return bounds::WorstCaseGrowthExponent(drift);
    case LinkId::kFoldK: {
      const double tau = static_cast<double>(problem.simulation.horizon / problem.kappa);
      return EvaluateChain(problem, q, {}, tau).bound_at_tau;
    }
    case LinkId::kMarkov:
      return bounds::FailureProbability::FromDelta(problem.delta).Halved().LogInvDelta();
    case LinkId::kBoundTime:
      return q.L2 && q.L1 ? *q.L2 + *q.L1 * std::log(2.0 / problem.delta)
                          : std::numeric_limits<double>::quiet_NaN();
  }
  return 0.0;
}

void ApplyPaperValue(LinkId id, const Problem& problem, const bounds::Quantities& q,
                     ChainOverrides& o) {
  RequireTheoremQuantities("ApplyPaperValue", q);
  const bounds::DriftInputs drift = ChainDriftInputs(problem, q, {});
  switch (id) {
    case LinkId::kBmsb:
      o.bmsb = BmsbConstants{*q.bmsb_k, *q.bmsb_p, *q.Gamma_sb};
      break;
    case LinkId::kGramUpper:
      o.moment_bound = bounds::MomentBound::kPaperQuadratic;
      break;
    case LinkId::kEstimConstants:
      o.estim_constants = bounds::EstimConstants{
          problem.estim_profile.c_err, problem.estim_profile.c_T, problem.estim_profile.c_p};
      break;
    case LinkId::kUnionT:
      break;
    case LinkId::kEstimEnvelope:
      o.envelope_scale = 1.0;
      o.burn_in.reset();
      break;
    case LinkId::kCeError:
      o.ce_error = bounds::ControlErrorCurve{drift.M_q, drift.m_q, {}, {}};
      break;
    case LinkId::kNoiseJoint:
      o.noise_exponent.reset();
      o.noise_terms = {q.M_Vbar, q.M_Wbar};
      break;
    case LinkId::kNominalDrift:
      o.nominal_drift = drift.D / drift.norm_R_pinv;
      break;
    case LinkId::kDriftCe:
      break;
    case LinkId::kEpsUniform:
      o.eps_uniform = false;
      break;
    case LinkId::kGrowth:
      // G of the chain's own noise terms (the paper's unless noise-joint is substituted).
      o.growth = {GrowthForm::kValue,
                  bounds::WorstCaseGrowthExponent(ChainDriftInputs(problem, q, [&] {
                    ChainOverrides c = o;
                    c.growth = {};
                    return c;
                  }()))};
      break;
    case LinkId::kFoldK:
      o.assembly = Assembly::kFoldedK;
      break;
    case LinkId::kMarkov:
    case LinkId::kBoundTime:
      break;
  }
}

void ApplyUserValue(LinkId id, double v, const Problem& problem, const bounds::Quantities& q,
                    ChainOverrides& o) {
  RequireTheoremQuantities("ApplyUserValue", q);
  const std::string what = fmt::format("--link {}=VALUE", ToString(id));
  const bounds::DriftInputs drift = ChainDriftInputs(problem, q, {});
  switch (id) {
    case LinkId::kBmsb:
      RequireInInterval(what, "p", v, {0.0, 1.0, true, false}, "def:bmsb");
      o.bmsb = BmsbConstants{*q.bmsb_k, v, *q.Gamma_sb};
      return;
    case LinkId::kEstimConstants:
      RequireFinitePositive(what, "c_err", v, "prop:estim-bound");
      o.estim_constants = bounds::EstimConstants{v, problem.estim_profile.c_T,
                                                 problem.estim_profile.c_p};
      return;
    case LinkId::kEstimEnvelope:
      RequireFinitePositive(what, "S-hat", v, "prop:estim-bound-all-time");
      o.envelope_scale = v;
      return;
    case LinkId::kCeError:
      RequireFinitePositive(what, "the control-error slope M_q (Delta = M_q D eps)", v,
                            "lemma:control-error-simplified");
      o.ce_error = bounds::ControlErrorCurve{v, drift.m_q, {}, {}};
      return;
    case LinkId::kNoiseJoint:
      RequireFiniteNonnegative(what, "M_{V+W}", v, "eqn:lemma-stability-deterministic-param-1");
      o.noise_terms.clear();
      o.noise_exponent = v;
      return;
    case LinkId::kNominalDrift:
      if (!(std::isfinite(v) && v < 0.0)) {
        RejectValue(what, "the nominal drift", v, "finite and < 0",
                    "eqn:lemma-stability-deterministic-param-2");
      }
      o.nominal_drift = -v;
      return;
    case LinkId::kGrowth:
      RequireFiniteNonnegative(what, "G", v, "eqn:theorem-stability-final-5");
      o.growth = {GrowthForm::kValue, v};
      return;
    case LinkId::kGramUpper:
    case LinkId::kUnionT:
    case LinkId::kDriftCe:
    case LinkId::kEpsUniform:
    case LinkId::kFoldK:
    case LinkId::kMarkov:
    case LinkId::kBoundTime:
      break;
  }
  RejectValue("--link", ToString(id), v,
              "paper, auto or off (this link takes no number)", kTheorem);
}

// ----------------------------------------------------------- substitutes ---

Substitute SoundSubstitute(LinkId link, double value, std::string method, std::string valid_on,
                           std::string assumption, std::function<void(ChainOverrides&)> apply) {
  Substitute s;
  s.link = link;
  s.cls = SubstituteClass::kSound;
  s.value = value;
  s.method = std::move(method);
  s.valid_on = std::move(valid_on);
  s.assumption = std::move(assumption);
  s.validated = true;
  s.apply = std::move(apply);
  return s;
}

std::optional<Substitute> BmsbReselect(const Problem& problem, const bounds::Quantities& q) {
  RequireTheoremQuantities("BmsbReselect", q);
  if (!q.subgaussian_proxy) return std::nullopt;
  try {
    bounds::BmsbPlantOf(problem);  // refuses laws the certificate does not handle
  } catch (const InputError&) {
    return std::nullopt;
  }
  Problem p = problem;
  p.bmsb.certify = true;
  p.bmsb.target = BmsbTarget::kTau0Prime;
  bounds::BmsbTargetContext ctx;
  ctx.base = bounds::EstimationInputsBase(problem, *q.subgaussian_proxy, q.tr_Sigma_V, q.tr_Sigma_W);
  ctx.delta = problem.delta;
  ctx.kappa = problem.kappa;
  ctx.drift = *bounds::DriftInputsOf(problem, q);
  ctx.epsilon = *q.epsilon;
  bounds::BmsbSelectOptions options;
  options.optimise.certify.unimodal_shift = true;
  bounds::BmsbSelection sel;
  try {
    sel = bounds::SelectBmsb(p, ctx, options);
  } catch (const NumericalError&) {
    return std::nullopt;
  }
  const BmsbConstants c{sel.certificate.k, sel.certificate.p,
                        sel.certificate.GammaSb(problem.n())};
  return SoundSubstitute(
      LinkId::kBmsb, c.p,
      fmt::format("BMSB certificate re-selected for target tau0_prime with unimodal_shift "
                  "(f = 1): k = {}, gamma_x = {:.4g}, gamma_u = {:.4g}, p = {:.4g}",
                  c.k, sel.certificate.gamma_x, sel.certificate.gamma_u, c.p),
      "all T",
      "proved: the certificate of docs/bmsb-certificate.md (bounds/bmsb.h) with Fact 1' "
      "(Anderson's inequality for the symmetric unimodal shift)",
      [c](ChainOverrides& o) { o.bmsb = c; });
}

std::optional<Substitute> GeometricMoment(const Problem& problem, const bounds::Quantities& q) {
  if (!(q.norm_A < 1.0)) return std::nullopt;
  const double gap = 1.0 - q.norm_A;
  const double factor = 1.0 / (gap * gap);
  return SoundSubstitute(
      LinkId::kGramUpper, factor,
      fmt::format("t^2 -> (1 - ||A||)^-2 = {:.4g} in f_2 (||A|| = {:.4g})", factor, q.norm_A),
      "all T",
      "proved: (sum_{s<t} ||A||^s)^2 <= (1 - ||A||)^-2 in the chain of "
      "eqn:prop-estim-bound-all-time-3, for ||A|| < 1",
      [](ChainOverrides& o) { o.moment_bound = bounds::MomentBound::kGeometric; });
}

std::optional<Substitute> NominalDriftClosedForm(const Problem& problem,
                                                 const bounds::Quantities& q) {
  if (!bounds::NormAtMostOne(q.norm_A)) return std::nullopt;
  const bounds::Reachability r = bounds::ComputeReachability(problem.A, problem.B, problem.kappa);
  if (!r.reachable) return std::nullopt;
  const double norm_g = SpectralNorm(r.g);
  if (!(norm_g > 0.0)) return std::nullopt;
  const double drift = problem.D() / norm_g;
  return SoundSubstitute(
      LinkId::kNominalDrift, -drift,
      fmt::format("closed form sup_{{z not in K}} (|c*(z)| - |z|) = -D/||g(A,B)||, "
                  "||g(A,B)|| = {:.6g}",
                  norm_g),
      "all z off K",
      "proved for ||A|| <= 1: off K, c*(z) = A^kappa z (1 - D/|g z|), and with z = r zhat "
      "|c*(z)| - |z| is non-increasing in r, so the sup is at r = D/|g zhat|, where it is "
      "-D/|g zhat| <= -D/||g||",
      [drift](ChainOverrides& o) { o.nominal_drift = drift; });
}

Substitute EpsUniform(const Problem& problem, const bounds::Quantities& q) {
  RequireTheoremQuantities("EpsUniform", q);
  const bounds::DriftInputs drift = ChainDriftInputs(problem, q, {});
  return SoundSubstitute(
      LinkId::kEpsUniform, bounds::LogN3(drift, 0.0),
      "limit with lambda(e(kappa i)) -> lambda(0): ln N_3 = ln(beta(0)/(1 - lambda(0)))",
      "the limit tau -> oo",
      "proved: e(kappa i) -> 0 on the event of eqn:theorem-stability-final-6, and lambda, beta "
      "are continuous and increasing in eps; acts on the limit only",
      [](ChainOverrides& o) { o.eps_uniform = true; });
}

std::optional<Substitute> GeometricGrowth(const Problem& problem, const bounds::Quantities& q) {
  if (!(q.norm_A < 1.0)) return std::nullopt;
  ChainOverrides o;
  o.growth.form = GrowthForm::kGeometric;
  const double bound = *ChainDriftInputs(problem, q, o).hooks.growth_initial;
  return SoundSubstitute(
      LinkId::kGrowth, bound,
      fmt::format("ln E e^{{|Xbar_tau|}} <= max(|x0|, G/(1 - ||A||^kappa)) = {:.4g} for every "
                  "tau (||A|| = {:.4g}); owes nothing to learning",
                  bound, q.norm_A),
      "all tau",
      "proved for ||A|| < 1 by the F6 line before eqn:theorem-stability-final-5; it owes "
      "nothing to learning (boundedness holds for any bounded input)",
      [](ChainOverrides& c) { c.growth.form = GrowthForm::kGeometric; });
}

Substitute MinOfCases(const Problem& problem, const bounds::Quantities& q) {
  const double tau = static_cast<double>(problem.simulation.horizon / problem.kappa);
  ChainOverrides o;
  o.assembly = Assembly::kMinOfCases;
  return SoundSubstitute(
      LinkId::kFoldK, EvaluateChain(problem, q, o, tau).bound_at_tau,
      "B(tau) = min(Case 1, Case 2) instead of folding Case 2 into K lambda^tau", "all tau",
      "proved: both cases hold for every tau (eqn:cor-stability-bound-all-epsilon-4, "
      "eqn:combined-main-result-2 with gamma = delta/2)",
      [](ChainOverrides& c) { c.assembly = Assembly::kMinOfCases; });
}

std::optional<Substitute> BoundTimeExact(const Problem& problem, const bounds::Quantities& q) {
  RequireTheoremQuantities("BoundTimeExact", q);
  return SoundSubstitute(
      LinkId::kBoundTime, *q.tau0_prime_approx,
      "the exact integer tau_0'(eps, delta/2, x0) of def:tau_0' in place of L_2 + L_1 "
      "ln(2/delta)",
      "this eps and delta", "exact: the last-crossing count of bounds/estim_bound_all_time.cc",
      [](ChainOverrides&) {});  // not part of theorem:stability-bound-all-epsilon
}

std::vector<Substitute> SoundSubstitutes(const Problem& problem, const bounds::Quantities& q) {
  std::vector<Substitute> out;
  auto add = [&](std::optional<Substitute> s) {
    if (s) out.push_back(std::move(*s));
  };
  add(BmsbReselect(problem, q));
  add(GeometricMoment(problem, q));
  add(NominalDriftClosedForm(problem, q));
  add(EpsUniform(problem, q));
  add(GeometricGrowth(problem, q));
  add(MinOfCases(problem, q));
  add(BoundTimeExact(problem, q));
  return out;
}

// ---------------------------------------------------------- static table ---

StaticFactors StaticFactorsOf(const Problem& problem, const bounds::Quantities& q) {
  return StaticFactorsOf(problem, q, ChainOverrides{});
}

StaticFactors StaticFactorsOf(const Problem& problem, const bounds::Quantities& q,
                              const ChainOverrides& overrides) {
  RequireTheoremQuantities("StaticFactorsOf", q);
  bounds::EstimationInputs est = ChainEstimationInputs(problem, q, overrides);
  const bounds::FailureProbability half = bounds::FailureProbability::FromDelta(problem.delta).Halved();
  // The envelope scale enters as eps' = S-hat eps (the crossing of e = eps'), the table
  // is the paper's shape at eps'.
  const double eps = ChainEpsilon(problem, q, overrides) * est.hooks.envelope_scale;
  est.hooks.envelope_scale = 1.0;
  const ChainState state = EvaluateChain(problem, q, overrides, 0.0);
  // The real crossing t_eps of e(t, delta/2) = eps: in (T' - 1, T'] with T' the exact
  // stride-1 count (e decreases there), bisected to a few ulps.
  const ExactCount count = bounds::AccuracyBlocksCount(eps, half, 1, est);
  double hi = count.approx, lo = std::max(1.0, hi - 1.0);
  if (lo < hi && bounds::E(lo, half, est) > eps) {
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (!(mid > lo && mid < hi)) break;
      (bounds::E(mid, half, est) > eps ? lo : hi) = mid;
    }
  }
  StaticFactors f;
  f.t_eps = hi;
  const bounds::EBracketParts parts = bounds::EBracket(f.t_eps, half, est);
  f.L_parts.union_T = parts.union_T;
  f.L_parts.moment_growth = parts.moment_growth;
  f.L_parts.log_det_Gamma_inv = parts.log_det_Gamma_inv;
  f.L_parts.covering = parts.covering;
  f.L_parts.delta = parts.delta;
  f.L = parts.Sum();
  const bounds::GammaSpectrum spectrum = bounds::GammaSbSpectrum(est);
  f.terms.c_err2 = 2.0 * std::log10(est.constants.c_err);
  f.terms.sigma2 = std::log10(est.sigma2);
  f.terms.p_inv2 = -2.0 * std::log10(est.p);
  f.terms.lambda_min_inv = -std::log10(spectrum.lambda_min);
  f.terms.eps_inv2 = -2.0 * std::log10(eps);
  f.terms.L = std::log10(f.L);
  f.terms.kappa_inv = -std::log10(static_cast<double>(problem.kappa));
  f.log10_tau0_prime = std::log10(f.t_eps) - std::log10(static_cast<double>(problem.kappa));
  const double burn_in_blocks = std::ceil(state.T0_half_delta.approx / problem.kappa);
  f.T0_binds = burn_in_blocks >= state.tau0_prime_approx;
  return f;
}

}  // namespace boundcheck::ledger
