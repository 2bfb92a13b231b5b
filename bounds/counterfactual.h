#pragma once
// The counterfactual chain of theorem:stability-bound-all-epsilon (the slack ledger,
// ../shared/design/slack-ledger.md §1-§4): the proof's links (LinkId, Links()), the
// overrides that replace one link's constant by a substitute (ChainOverrides, whose
// every default is the paper's), the chain state they give (EvaluateChain), the
// static factor table of tau_0' (StaticFactorsOf) and the sound closed-form
// substitutes (SoundSubstitutes).
//
// No formula is written twice: EvaluateChain calls the same bounds/ functions as
// `boundcheck bounds` (T0Count, AccuracyBlocksCount, EpsilonMax, LogLambda, LogBeta,
// LogN3, TheoremBoundParts, LogTheoremBoundFromParts) with the overridden inputs; the
// hooks sit inside those functions (DriftHooks of bounds/drift.h, EstimationHooks of
// bounds/estim_bound_all_time.h) and their defaults are the paper's, bit for bit. With
// ChainOverrides{} the state equals the Quantities of `bounds --json` exactly.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "bounds/drift.h"
#include "bounds/estim_bound_all_time.h"
#include "bounds/quantities.h"
#include "lib/enum_names.h"
#include "lib/problem.h"

namespace boundcheck::ledger {

using bounds::ExactCount;

// ------------------------------------------------------------------ links ---

// The links of the proof of theorem:stability-bound-all-epsilon in proof order
// (design §1.2, §4.1). The string ids are contracts (JSON, --link ID=...).
enum class LinkId {
  kBmsb,            // "bmsb"            L1   assump:bmsb, def:bmsb
  kGramUpper,       // "gram-upper"      L2, L3 eqn:prop-estim-bound-all-time-5 .. -11
  kEstimConstants,  // "estim-constants" L4   prop:estim-bound (oracle only)
  kUnionT,          // "union-T"         L5   eqn:prop-estim-bound-all-time-16 (ceiling only)
  kEstimEnvelope,   // "estim-envelope"  L1-L5 remainder (calibrated envelope)
  kCeError,         // "ce-error"        L6-L8 lemma:control-error-simplified
  kNoiseJoint,      // "noise-joint"     L9   eqn:lemma-stability-deterministic-param-1
  kNominalDrift,    // "nominal-drift"   L10  eqn:lemma-stability-deterministic-param-2
  kDriftCe,         // "drift-ce"        L11  eqn:lemma-stability-deterministic-param-4
  kEpsUniform,      // "eps-uniform"     L13  eqn:combined-main-result-3
  kGrowth,          // "growth"          L15  eqn:theorem-stability-final-5
  kFoldK,           // "fold-K"          L16  eqn:cor-stability-bound-all-epsilon-4
  kMarkov,          // "markov"          L17  terminal
  kBoundTime,       // "bound-time"      T1   lemma:bound-time-stable
};
inline constexpr auto kLinkIdNames = MakeEnumNames<LinkId>({
    {LinkId::kBmsb, "bmsb"},
    {LinkId::kGramUpper, "gram-upper"},
    {LinkId::kEstimConstants, "estim-constants"},
    {LinkId::kUnionT, "union-T"},
    {LinkId::kEstimEnvelope, "estim-envelope"},
    {LinkId::kCeError, "ce-error"},
    {LinkId::kNoiseJoint, "noise-joint"},
    {LinkId::kNominalDrift, "nominal-drift"},
    {LinkId::kDriftCe, "drift-ce"},
    {LinkId::kEpsUniform, "eps-uniform"},
    {LinkId::kGrowth, "growth"},
    {LinkId::kFoldK, "fold-K"},
    {LinkId::kMarkov, "markov"},
    {LinkId::kBoundTime, "bound-time"},
});
inline const char* ToString(LinkId id) { return kLinkIdNames.Name(id); }
inline std::optional<LinkId> LinkIdFromString(std::string_view name) {
  return kLinkIdNames.Find(name);
}

// Substitute classes (design §2.1): S sound (proved or certified), C calibrated (an
// upper confidence bound validated on fresh trials), X extrapolated (C beyond the
// simulated range, under a stated assumption), O oracle (a searched or point value, the
// unsafe direction; only in the oracle chain), U user-given (--link ID=VALUE; unproven).
enum class SubstituteClass { kSound, kCalibrated, kExtrapolated, kOracle, kUser };
inline constexpr auto kSubstituteClassNames = MakeEnumNames<SubstituteClass>({
    {SubstituteClass::kSound, "S"},
    {SubstituteClass::kCalibrated, "C"},
    {SubstituteClass::kExtrapolated, "X"},
    {SubstituteClass::kOracle, "O"},
    {SubstituteClass::kUser, "U"},
});
inline const char* ToString(SubstituteClass c) { return kSubstituteClassNames.Name(c); }

// The branches of the Shapley attribution (design §3.1); kTerminal holds markov and
// bound-time, which no chain substitutes.
enum class Branch { kEstimation, kPerturbation, kDrift, kAssembly, kTerminal };
inline constexpr auto kBranchNames = MakeEnumNames<Branch>({
    {Branch::kEstimation, "estimation"},
    {Branch::kPerturbation, "perturbation"},
    {Branch::kDrift, "drift"},
    {Branch::kAssembly, "assembly"},
    {Branch::kTerminal, "terminal"},
});
inline const char* ToString(Branch b) { return kBranchNames.Name(b); }

struct LinkInfo {
  LinkId id = LinkId::kBmsb;
  std::vector<std::string> labels;    // the paper's LaTeX labels the link uses
  Branch branch = Branch::kEstimation;
  std::string bounds;                 // what the link bounds, one phrase
  std::vector<std::string> produces;  // the constants it produces ("k", "p", "Gamma_sb", ...)
};
// Every link, in proof order (the order of LinkId).
const std::vector<LinkInfo>& Links();
const LinkInfo& InfoOf(LinkId id);

// ------------------------------------------------------------- overrides ---

// The BMSB constants (k, Gamma_sb, p) of assump:bmsb used by the chain (L1).
struct BmsbConstants {
  int k = 0;
  double p = 0.0;
  Eigen::MatrixXd Gamma_sb;
};

// The worst-case growth of eqn:theorem-stability-final-5 used in ln K and Case 2 (L15):
//   kPaper:     |x0| + G tau with G = ||R_*|| D + (noise terms) (WorstCaseGrowthExponent);
//   kGeometric: ||A|| < 1 only: the F6 line before eqn:theorem-stability-final-5,
//               ln E e^{|Xbar_tau|} <= max(|x0|, G/(1 - ||A||^kappa)) for every tau; it owes
//               nothing to learning;
//   kValue:     |x0| + value tau (value replaces G; value = G is the paper, bit for bit).
enum class GrowthForm { kPaper, kGeometric, kValue };
struct GrowthOverride {
  GrowthForm form = GrowthForm::kPaper;
  double value = 0.0;
};

// How the two cases of the proof of the theorem are assembled (L16):
//   kFoldedK:    the paper: B(tau) = ln(2/delta) + ln(K lambda^tau + N3) for every tau;
//   kMinOfCases: B(tau) = min(that, Case 2: ln(2/delta) + growth(tau)); both are proved for
//                every tau (eqn:cor-stability-bound-all-epsilon-4, eqn:combined-main-result-2).
enum class Assembly { kFoldedK, kMinOfCases };

// How eps is chosen after a link moves epsilon_max (design §2.2 L11):
//   kFraction: eps = f epsilon_max', f = the plant's eps/epsilon_max (or eps_fraction);
//              the plant's eps, bit for bit, while epsilon_max is unchanged;
//   kFixed:    the plant's eps (must stay below epsilon_max');
//   kMinSup:   the eps minimising the sup over tau of the bound (EpsilonMinimisingSupBound
//              with the overridden inputs).
enum class EpsPolicy { kFraction, kFixed, kMinSup };
inline constexpr auto kEpsPolicyNames = MakeEnumNames<EpsPolicy>({
    {EpsPolicy::kFraction, "fraction"},
    {EpsPolicy::kFixed, "fixed"},
    {EpsPolicy::kMinSup, "min-sup"},
});
inline const char* ToString(EpsPolicy p) { return kEpsPolicyNames.Name(p); }
inline std::optional<EpsPolicy> EpsPolicyFromString(std::string_view name) {
  return kEpsPolicyNames.Find(name);
}

// Every field's default reproduces the paper (design §4.2).
struct ChainOverrides {
  // L1: the BMSB constants (default: the plant's, given or certified).
  std::optional<BmsbConstants> bmsb;
  // L4 (oracle only): the constants of prop:estim-bound (default [bound.constants]).
  std::optional<bounds::EstimConstants> estim_constants;
  // L2, L3: the second-moment bound behind f2 of def:e and def:T_0.
  bounds::MomentBound moment_bound = bounds::MomentBound::kPaperQuadratic;
  // L1-L5 envelope (C): e(T) -> e(T)/envelope_scale, i.e. the exact crossing count at
  // eps' = S-hat eps; burn_in = T_a replaces T_0 (def:tau_0', def:T_0).
  double envelope_scale = 1.0;
  std::optional<std::uint64_t> burn_in;
  // L6-L8: the control-error bound replacing M_q D eps (default: M_q D eps in the
  // operation order of LogLambda; ControlErrorCurve{.slope = M_q, .domain = m_q} is the
  // paper, bit for bit).
  std::optional<bounds::ControlErrorCurve> ce_error;
  // L10: the nominal drift, replacing D/||R_*^dagger|| of def:lambda (a positive number:
  // -D/||g(A,B)|| is given as D/||g(A,B)||).
  std::optional<double> nominal_drift;
  // L9: the joint noise exponent M_{V+W}, replacing M_Vbar + M_Wbar in def:lambda,
  // def:beta and G. noise_terms (when not empty) gives the terms themselves, added in
  // order: {M_Vbar, M_Wbar} is the paper, bit for bit; noise_exponent = v is {v}.
  std::optional<double> noise_exponent;
  std::vector<double> noise_terms;
  // L15, L16, L13.
  GrowthOverride growth;
  Assembly assembly = Assembly::kFoldedK;
  // L13: the limit uses beta(0)/(1 - lambda(0)) (lambda along the shrinking estimation
  // error) instead of N3(eps); it acts on bound_limit only.
  bool eps_uniform = false;
  EpsPolicy eps_policy = EpsPolicy::kFraction;
  std::optional<double> eps_fraction;  // kFraction: f in (0, 1); default the plant's
};

// ----------------------------------------------------------------- state ---

// One chain state (design §3.1, JSON keys = these names, §4.3). T0 = T_0(delta, x0),
// T0_half_delta = T_0(delta/2, x0) (T_a when burn_in is set), tau0_prime exact
// (approx beyond 2^64), bound_at_tau = B(tau_star), bound_sup = sup_tau B, bound_limit =
// its limit, tau_informative = inf{tau >= 0 : B(t) <= (limit of B) + 1 for all t >= tau}.
struct ChainState {
  ExactCount T0, T0_half_delta;
  double epsilon = 0, epsilon_max = 0, lambda = 0, beta = 0, log_N3 = 0;
  ExactCount tau0_prime;
  double tau0_prime_approx = 0, log_K = 0, bound_at_tau = 0, bound_sup = 0, bound_limit = 0,
         tau_informative = 0;
};

// The chain with `overrides` at block time tau_star >= 0. Requires a plant on which the
// theorem's quantities are defined (q.epsilon, q.log_K set) and an admissible eps after
// the overrides; throws InputError otherwise (quoting the value), NumericalError when a
// count overflows the double range.
ChainState EvaluateChain(const Problem& problem, const bounds::Quantities& q,
                         const ChainOverrides& overrides, double tau_star);

// The inputs the chain evaluates (the plant's, with `overrides` applied): for
// substitutes that need them (checks/ledger_measurements: e_cf of the envelope).
bounds::EstimationInputs ChainEstimationInputs(const Problem& problem, const bounds::Quantities& q,
                                               const ChainOverrides& overrides);
bounds::DriftInputs ChainDriftInputs(const Problem& problem, const bounds::Quantities& q,
                                     const ChainOverrides& overrides);
// The eps the chain uses under overrides.eps_policy (see EpsPolicy).
double ChainEpsilon(const Problem& problem, const bounds::Quantities& q,
                    const ChainOverrides& overrides);

// ----------------------------------------------------------- substitutes ---

struct Validation {
  std::int64_t trials = 0, violations = 0;
  double lower = 0, upper = 0;  // Clopper-Pearson interval of the violation frequency
  std::string verdict;          // "PASS" / "FAIL" (against delta/2 at alpha_i)
};

// One substitute for one link. value = the link's scalar summary (S-hat, the Delta
// slope, M_{V+W}, -D/||g||, G, p, ...); apply writes it into the overrides.
struct Substitute {
  LinkId link = LinkId::kBmsb;
  SubstituteClass cls = SubstituteClass::kSound;
  double value = 0.0;
  std::string method;      // how it was obtained
  double level = 0;        // alpha_i of a C/X substitute (0 for S/O)
  std::string valid_on;    // e.g. "T in [1000, 200000]" or "all T"
  std::string assumption;  // what it rests on (proved by ..., calibrated ..., A-ext, ...)
  bool validated = false;
  std::optional<Validation> validation;
  std::function<void(ChainOverrides&)> apply;
};

// A class-S substitute (validated = true: a proof needs no fresh trials).
Substitute SoundSubstitute(LinkId link, double value, std::string method, std::string valid_on,
                           std::string assumption, std::function<void(ChainOverrides&)> apply);

// The sound closed-form substitutes (design §2.2), those that apply to the plant:
//   bmsb          BmsbReselect: SelectBmsb with target tau0_prime and unimodal_shift
//                 (plants with [bmsb] certify or a law the certificate handles);
//   gram-upper    GeometricMoment (||A|| < 1);
//   nominal-drift NominalDriftClosedForm: -D/||g(A,B)||, g(A,B) = R_*^dagger A^kappa;
//   eps-uniform   EpsUniform;
//   growth        GeometricGrowth (||A|| < 1; "owes nothing to learning");
//   fold-K        MinOfCases;
//   bound-time    BoundTimeExact (the exact tau_0' in place of L_2 + L_1 ln(2/delta); no
//                 effect on the chain state, a row of its own).
// Each one's assumption says what it rests on.
std::vector<Substitute> SoundSubstitutes(const Problem& problem, const bounds::Quantities& q);
std::optional<Substitute> BmsbReselect(const Problem& problem, const bounds::Quantities& q);
std::optional<Substitute> GeometricMoment(const Problem& problem, const bounds::Quantities& q);
std::optional<Substitute> NominalDriftClosedForm(const Problem& problem,
                                                 const bounds::Quantities& q);
Substitute EpsUniform(const Problem& problem, const bounds::Quantities& q);
std::optional<Substitute> GeometricGrowth(const Problem& problem, const bounds::Quantities& q);
Substitute MinOfCases(const Problem& problem, const bounds::Quantities& q);
std::optional<Substitute> BoundTimeExact(const Problem& problem, const bounds::Quantities& q);

// The paper's value of each link's scalar summary (S-hat = 1, M_q, M_Vbar + M_Wbar,
// -D/||R_*^dagger||, G, p, ...), and the override that forces it explicitly (the
// per-link identity: applying it reproduces the baseline bit for bit).
double PaperValue(LinkId id, const Problem& problem, const bounds::Quantities& q);
std::string ConstantName(LinkId id);  // "S-hat", "M_q D", "M_Vbar + M_Wbar", ...
void ApplyPaperValue(LinkId id, const Problem& problem, const bounds::Quantities& q,
                     ChainOverrides& overrides);
// A user-given value (--link ID=VALUE, class U): the override it means, or InputError
// for a link that takes no value (estim-constants, union-T, markov, bound-time) or a
// value outside the link's range.
void ApplyUserValue(LinkId id, double value, const Problem& problem, const bounds::Quantities& q,
                    ChainOverrides& overrides);

// ---------------------------------------------------------- static table ---

// The static ledger of tau_0' (design §1.4): with t_eps the real crossing of
// e(t, delta/2) = eps (the accuracy term of def:tau_0'),
//   log10(t_eps/kappa) = log10 c_err^2 + log10 sigma2 + log10 p^-2 + log10 lambda_min^-1
//                        + log10 eps^-2 + log10 L(t_eps) + log10 kappa^-1,
// and L(t_eps) (nats) = union_T + moment_growth + log_det_Gamma_inv + covering + delta:
//   union_T = 2(N+1) ln(t+1), moment_growth = N ln f2(t), log_det_Gamma_inv =
//   -ln det Gamma_sb, covering = n + N ln(c_p/p), delta = (N+1) ln(c/(delta/2)).
// log10_tau0_prime is log10(t_eps/kappa), which equals log10 tau_0' up to the ceiling
// when T_0 does not bind (T0_binds false).
struct StaticFactors {
  double log10_tau0_prime = 0;
  struct Terms {
    double c_err2 = 0, sigma2 = 0, p_inv2 = 0, lambda_min_inv = 0, eps_inv2 = 0, L = 0,
           kappa_inv = 0;
  } terms;
  struct LParts {
    double union_T = 0, moment_growth = 0, log_det_Gamma_inv = 0, covering = 0, delta = 0;
  } L_parts;
  double L = 0;      // L(t_eps), nats
  double t_eps = 0;  // the real crossing (steps)
  bool T0_binds = false;
};
StaticFactors StaticFactorsOf(const Problem& problem, const bounds::Quantities& q);
// The same table for a chain state (its BMSB constants, estimation constants, moment bound,
// envelope scale and eps; burn_in only decides T0_binds).
StaticFactors StaticFactorsOf(const Problem& problem, const bounds::Quantities& q,
                              const ChainOverrides& overrides);

}  // namespace boundcheck::ledger
