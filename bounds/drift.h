#pragma once
// The geometric-drift constants of lemma:stability-deterministic-param and the
// admissible range of epsilon in theorem:stability-bound-all-epsilon.
//
// Everything here is a closed-form function of seven plain numbers computed
// elsewhere (||R_*||, ||R_*^dagger||, M_q, m_q, D, M_Vbar, M_Wbar). lambda and
// beta are exponentials of O(1) exponents; the Log* forms are the primary ones.

#include <optional>
#include <vector>

namespace boundcheck::bounds {

// The numbers the drift constants depend on. All must be finite.
//   norm_R      ||R_*|| > 0, R_* = R_kappa(A, B)              (assump:reachable)
//   norm_R_pinv ||R_*^dagger|| > 0
//   M_q, m_q    > 0, the constants of lemma:control-error-simplified
//               (def:M_q, def:m_q)
//   D           > 0, the saturation level D = U_max - C
//   M_Vbar      ln E[e^{|Vbar|}] >= 0
//   M_Wbar      ln E[e^{|Wbar|}] >= 0 (ERRATA E1: Wbar = sum_i A^i W_.)
//   hooks       the slack ledger's substitutes (bounds/counterfactual.h); the defaults
//               are the paper's, bit for bit.
//
// A monotone upper bound Delta(eps) of the control error |Delta u| that replaces
// M_q D eps of lemma:control-error-simplified (L6-L8 of the ledger). Two forms:
//   linear (eps_grid empty): Delta(eps) = slope D eps on [0, domain], evaluated as
//     ||R_*|| slope D eps in the operation order of the paper's ||R_*|| M_q D eps, so that
//     {slope = M_q, domain = m_q} reproduces the paper bit for bit;
//   piecewise linear: Delta interpolates (eps_grid[i], delta[i]), eps_grid[0] = 0,
//     strictly increasing, delta[0] >= 0, non-decreasing; domain = eps_grid.back().
struct ControlErrorCurve {
  double slope = 0.0;
  double domain = 0.0;
  std::vector<double> eps_grid, delta;
  // Delta(eps) of the piecewise-linear form for eps in [0, Domain()]; InputError outside
  // and for the linear form.
  double At(double eps) const;
  // The domain; validates the curve (InputError quoting the offending point).
  double Domain() const;
};

// The ledger's hooks into the drift constants (ledger links L9, L10, L15, L6-L8).
//   nominal_drift   replaces D/||R_*^dagger|| (def:lambda, LargeSatLevelMargin)
//   noise_terms     replace (M_Vbar, M_Wbar), added in order (empty: the paper's two)
//   control_error   replaces M_q D eps (def:lambda, def:beta, EpsilonMax; its domain
//                   replaces m_q)
//   growth_exponent replaces ||R_*|| D + noise of WorstCaseGrowthExponent
//   growth_initial  replaces |x0| in ln K (bounds/stability.h) and Case 2
struct DriftHooks {
  std::optional<double> nominal_drift;
  std::vector<double> noise_terms;
  std::optional<ControlErrorCurve> control_error;
  std::optional<double> growth_exponent;
  std::optional<double> growth_initial;
};

struct DriftInputs {
  double norm_R = 0.0;
  double norm_R_pinv = 0.0;
  double M_q = 0.0;
  double m_q = 0.0;
  double D = 0.0;
  double M_Vbar = 0.0;
  double M_Wbar = 0.0;
  DriftHooks hooks;
};

// ln lambda(eps) = ||R_*|| M_q D eps - D/||R_*^dagger|| + M_Vbar + M_Wbar (def:lambda).
// Domain: eps in [0, m_q] (lemma:stability-deterministic-param); throws
// InputError outside it or for invalid inputs.
double LogLambda(const DriftInputs& in, double eps);

// ln beta(eps) = ||R_*|| M_q D eps + M_Vbar + M_Wbar (def:beta). Domain as LogLambda.
double LogBeta(const DriftInputs& in, double eps);

// lambda(eps) = exp(LogLambda) and beta(eps) = exp(LogBeta). Same domain.
double Lambda(const DriftInputs& in, double eps);
double Beta(const DriftInputs& in, double eps);

// D/||R_*^dagger|| - M_Vbar - M_Wbar: Assumption 4 (assump:large-sat-level) holds iff this
// is > 0. (The JSON key of `bounds --json` keeps its name assumption3_margin: a contract
// other tools read.) Throws InputError for invalid inputs.
double LargeSatLevelMargin(const DriftInputs& in);

// min(m_q, LargeSatLevelMargin / (||R_*|| M_q D)): theorem:stability-bound-all-epsilon
// holds for eps in the open interval (0, EpsilonMax). On it lambda(eps) < 1
// (remark:lemma-stability-deterministic-param). Returns a value <= 0 when
// Assumption 4 (assump:large-sat-level) fails (then no eps is admissible).
double EpsilonMax(const DriftInputs& in);

// ln N3(eps) = ln(beta(eps) / (1 - lambda(eps))), the limit term of
// eqn:cor-stability-bound-all-epsilon-main-bound (N3 of theorem:simplified-bound-v3),
// computed as LogBeta - log(-expm1(LogLambda)) so it stays accurate as
// lambda -> 0 and as lambda -> 1. Domain: eps in [0, m_q] with lambda(eps) < 1;
// throws InputError otherwise.
double LogN3(const DriftInputs& in, double eps);

// The growth exponent of the worst-case bound eqn:theorem-stability-final-5:
// ||R_*|| D + M_Vbar + M_Wbar. With -ln lambda(eps) added it is the per-block
// exponent of K (theorem:stability-bound-all-epsilon, ERRATA E6).
double WorstCaseGrowthExponent(const DriftInputs& in);

}  // namespace boundcheck::bounds
