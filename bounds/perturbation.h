#pragma once
// Perturbation bounds on the certainty-equivalent control (supplement:
// lemma:control-error, lemma:control-error-simplified and the matrix lemmas
// lemma:perturb-bound-matrix-power, lemma:perturb-matrix-power-product).
//
// Throughout, (A, B) = (A_1, B_1) is the true, kappa-step reachable plant and
// (A_2, B_2) = (Abar, Bbar) any estimate with ||Abar - A|| <= eps and
// ||Bbar - B|| <= eps (spectral norm). With R = R_kappa(A, B),
// g = g(A, B) = R^dagger A^kappa (bounds/reachability.h) and
//   S_9(eps) = sum_{i=0}^{kappa-1} q_9(eps, i, A, B)   (bounds ||R_2 - R_1||, eqn:lemma-control-error-2)
// the chain is
//   q_6(eps) = S_9^2 + 2 ||R|| S_9                                           (def:q_6)
//   q_8(eps) = ||(R R^T)^{-1}||^2 q_6 / (1 - ||(R R^T)^{-1}|| q_6)            (def:q_8)
//   q_7(eps) = S_9 q_8 + ||R|| q_8 + N_7 S_9                                  (def:q_7)
//   q_5(eps) = q_7 q_10(eps, kappa, A) + ||R^dagger|| q_10(eps, kappa, A)
//              + ||A^kappa|| q_7                                              (def:q_5)
//   q_2(eps, r) = 2 r q_5 / (sigma_min(g) - q_5)                              (def:q_2)
//   q_3 = sup{a > 0 : q_6(eps) < sigma_min(R R^T) on [0, a]}                   (lemma:control-error)
//   q_4 = sup{a > 0 : q_5(eps) < sigma_min(g) on [0, a]}                       (lemma:control-error)
//   q_1 = min(q_3, q_4)                                                       (def:q_1)
//   m_q = q_1 / 2                                                             (def:m_q)
//   M_q = 4 q_5(q_1/2) / (q_1 (sigma_min(g) - q_5(q_1/2)))                    (def:M_q)
// where N_7 = ||(R R^T)^{-1}|| (ERRATA E2, the default) or the printed
// ||(R^T R)^{-1}|| (Q7Form::kPrinted).
//
// Errata applied: E2 (q_7 norm, selectable), E3 (def:q_8's q_6(kappa, eps) is
// read as q_6(eps, kappa); no numerical change), F1 (the chain of
// lemma:control-error-simplified is q_2(eps) <= (2 q_2(q_1/2)/q_1) eps = M_q D eps
// by convexity of q_2 with q_2(0) = 0), F4 (q_8, q_7, q_5, q_2 are defined only
// for eps < q_3 and q_5 -> inf as eps -> q_3, so q_1 = q_4 < q_3 always),
// F5 (singular A: sigma_min(g) = 0 and q_4, q_1, m_q, M_q are undefined).

#include <optional>
#include <string>

#include <Eigen/Dense>

#include "bounds/reachability.h"

namespace boundcheck::bounds {

// q_10(delta, i, M_1) of lemma:perturb-bound-matrix-power (def:q_10): for every
// M_2 with ||M_2 - M_1|| <= delta, ||M_2^i - M_1^i|| <= q_10. Recursion
//   q_10(delta, 1) = delta,
//   q_10(delta, i) = q_10(delta, i-1) delta + ||M_1^{i-1}|| delta + ||M_1|| q_10(delta, i-1).
// Equal to (s + delta)^i - s^i when M_1 = s I. Domain: delta >= 0 finite,
// i >= 1, M_1 square; otherwise throws InputError citing def:q_10.
double Q10(double delta, int i, const Eigen::MatrixXd& M1);

// q_9(delta, i, M_1, N_1) of lemma:perturb-matrix-power-product (def:q_9): for
// ||M_2 - M_1|| <= delta and ||N_2 - N_1|| <= delta, ||M_2^i N_2 - M_1^i N_1|| <= q_9.
//   q_9(delta, 0) = delta,
//   q_9(delta, i) = q_10(delta, i, M_1) delta + ||M_1^i|| delta + ||N_1|| q_10(delta, i, M_1).
// Domain: delta >= 0 finite, i >= 0, M_1 square, N_1 with as many rows as M_1;
// otherwise throws InputError citing def:q_9.
double Q9(double delta, int i, const Eigen::MatrixXd& M1, const Eigen::MatrixXd& N1);

// Which norm def:q_7 multiplies S_9 by (ERRATA E2).
enum class Q7Form {
  kCorrected,  // ||(R R^T)^{-1}||, as the proof uses (eqn:lemma-control-error-7)
  kPrinted,    // ||(R^T R)^{-1}||, as printed; +inf whenever kappa m > n
};
const char* ToString(Q7Form form);

// The q-chain of lemma:control-error for one plant (A, B, kappa), with the
// norms it needs cached at construction. Cheap to evaluate (O(kappa) flops per
// call). q_3, q_4 are computed once, at construction, by bracketed root finding.
class PerturbationBounds {
 public:
  // Throws InputError when (A, B) is not kappa-step reachable (rank R_kappa(A, B)
  // < n, assump:reachable) or when ComputeReachability rejects the input.
  // Never throws for singular A or for an infinite printed q_7 norm: then
  // defined() is false and reason() says why. Throws NumericalError if a root
  // finder does not converge.
  PerturbationBounds(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, int kappa,
                     Q7Form form = Q7Form::kCorrected);

  const Reachability& reachability() const { return reach_; }
  Q7Form form() const { return form_; }
  // N_7: the norm def:q_7 uses (norm_RRt_inv or norm_RtR_inv).
  double q7_norm() const { return q7_norm_; }

  // S_9(eps) = sum_{i<kappa} q_9(eps, i, A, B); eps >= 0 (eqn:lemma-control-error-2).
  double SumQ9(double eps) const;
  // q_10(eps, kappa, A); eps >= 0 (def:q_10).
  double Q10Kappa(double eps) const;
  // def:q_6; domain eps >= 0. A polynomial in eps with nonnegative coefficients.
  double Q6(double eps) const;
  // def:q_8 (ERRATA E3, F4); domain eps in [0, q_3).
  double Q8(double eps) const;
  // def:q_7 (ERRATA E2); domain eps in [0, q_3). q_7(0) = 0 even when N_7 = +inf
  // (the convention 0 * inf = 0: at eps = 0, R_2 = R_1). +inf for eps > 0 then.
  double Q7(double eps) const;
  // def:q_5; domain eps in [0, q_3). Bounds ||g(Abar, Bbar) - g(A, B)||
  // (eqn:lemma-control-error-10).
  double Q5(double eps) const;
  // def:q_2; domain eps in [0, q_1) and r > 0; throws InputError when q_1 is
  // undefined. The bound of lemma:control-error on
  // |sat_r(-g(Abar, Bbar) x) - sat_r(-g(A, B) x)|.
  double Q2(double eps, double r) const;

  // lemma:control-error: the root of q_6(eps) = sigma_min(R R^T). Always defined
  // for a reachable plant. Returned as the lower end of the final bracket, so
  // q_6(eps) < sigma_min(R R^T) for every computed eps < q3().
  double q3() const { return q3_; }
  // lemma:control-error: the root of q_5(eps) = sigma_min(g), in (0, q_3);
  // nullopt when !defined(). Lower end of the final bracket, as for q3().
  std::optional<double> q4() const { return q4_; }
  // def:q_1 = min(q_3, q_4) (equal to q_4 by ERRATA F4); nullopt when !defined().
  std::optional<double> q1() const { return q1_; }
  // def:m_q = q_1/2; nullopt when !defined().
  std::optional<double> m_q() const { return m_q_; }
  // def:M_q; nullopt when !defined().
  std::optional<double> M_q() const { return M_q_; }

  // False when q_4 (hence q_1, m_q, M_q) is undefined: sigma_min(g) = 0 because
  // A is singular (ERRATA F5), or the printed q_7 norm is +inf (ERRATA E2).
  bool defined() const { return q4_.has_value(); }
  // Why !defined(); empty when defined().
  const std::string& reason() const { return reason_; }

 private:
  void CheckBelowQ3(const char* name, const char* label, double eps) const;

  Reachability reach_;
  Q7Form form_;
  double q7_norm_ = 0.0;
  // ||A^i|| for i = 0..kappa, and ||B||.
  Eigen::VectorXd norm_A_powers_;
  double norm_B_ = 0.0;
  double q3_ = 0.0;
  std::optional<double> q4_, q1_, m_q_, M_q_;
  std::string reason_;
};

// The constants of lemma:control-error-simplified, flat. When !defined, q4, q1,
// m_q, M_q are NaN and reason says why; q3 is always set.
struct PerturbationConstants {
  double q3 = 0.0;
  double q4 = 0.0;
  double q1 = 0.0;
  double m_q = 0.0;
  double M_q = 0.0;
  bool defined = false;
  std::string reason;
  Q7Form form = Q7Form::kCorrected;
};

// PerturbationBounds(A, B, kappa, form) flattened; throws as its constructor.
PerturbationConstants ComputePerturbationConstants(const Eigen::MatrixXd& A,
                                                   const Eigen::MatrixXd& B, int kappa,
                                                   Q7Form form = Q7Form::kCorrected);

// lemma:control-error-simplified: M_q D eps, a bound on
// |sat_D(-g(Abar, Bbar) x) - sat_D(-g(A, B) x)| for all x, all Abar, Bbar in the
// closed eps-balls around A, B (ERRATA F1 for the chain). Throws InputError when
// the constants are undefined, D <= 0, or eps is not in [0, m_q].
double ControlErrorBoundSimplified(const PerturbationConstants& constants, double D, double eps);

}  // namespace boundcheck::bounds
