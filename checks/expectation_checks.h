#pragma once
// Monte Carlo checks of the expectation claims of lemma:stability-deterministic-param
// for the frozen-estimate closed loop (eqn:parameterized-closed-loop-system):
//
//   Z_{tau+1} = c(Z_tau) + Vtilde_tau + Wtilde_tau,
//   c(z)      = A^kappa z + R_* sat_D(-g(Abar, Bbar) z),
//
// with (Abar, Bbar) fixed in the closed eps-balls around (A, B), eps in [0, m_q].
//
//   lemma:stability-deterministic-param   the drift conditions of its proof
//       (eqn:geometric-condition-1/-2 with V = e^{|.|}):
//       off K = {z : |g(A, B) z| <= D}:  E[e^{|Z_1|} | Z_0 = z] <= lambda(eps) e^{|z|} (def:lambda)
//       on K:                            E[e^{|Z_1|} | Z_0 = z] <= beta(eps)            (def:beta)
//   eqn:deterministic-param-bounds        E[e^{|Z_tau|} | Z_0 = z]
//       <= lambda^tau e^{|z|} + beta sum_{k<tau} lambda^{tau-1-k},   tau = 1..kMultiStepHorizon
//
// Adversarial instances: (Abar, Bbar) on the sphere of radius eps and z are
// chosen by a seeded search (random samples + NLopt Subplex) that maximises
// the deterministic part of the exponent: |c(z)| - |z| off K (z just outside
// K, z = t rho(z^) z^ with rho = D/|g z^| and t = 1.001, and far away, t = 10
// and 100), |c(z)| on K (t in [0, 1]), plus z = 0. eps: the plant's theorem
// eps when defined, else m_q/2 (the paper's own plants fail
// assump:large-sat-level, which these claims do not need), and eps = m_q.
//
// Statistics (checks/check.h, lib/stats.h). Samples are Y = e^{|Z_tau| - s}
// with the shift s = |z| (so the claims compare with lambda^tau + beta
// e^{-|z|} sum ...; exact rescaling, no overflow); s = 0 for z in K.
//   FAIL: truncated-mean lower bounds (valid for any tail), levels
//     {4, 16, 64, 256} x bound fixed in advance.
//   PASS: Cantelli upper bounds with an analytic bound v >= E[Y^2]:
//     one block, exact c:  E e^{2|Z_1|} <= e^{2|c(z)|} E e^{2|Vbar|} E e^{2|Wbar|}
//       (|Z_1| <= |c| + |Vbar| + |Wbar|, V and W independent), where
//       E e^{2|Wbar|} = exp(LogExpNormGaussian(4 Sigma_Wbar)) and
//       E e^{2|Vbar|} = exp(LogExpNormUniformBallImage(2 R_*, m, C)) (bounds/noise_constants.h);
//     tau blocks: the same drift argument for V2 = e^{2|.|}: with
//       Delta = min(2D, 2D ||gbar - g|| / (sigma_min(g) - ||gbar - g||))
//       (>= sup_x |sat_D(-gbar x) - sat_D(-g x)|, by lemma:sat-func-bound and
//       lemma:unit-ball-error as in the proof of lemma:control-error),
//       lambda2 = exp(2(-D/||R_*^dagger|| + ||R_*|| Delta) + L2V + L2W),
//       beta2   = exp(2 ||R_*|| Delta + L2V + L2W), L2V = ln E e^{2|Vbar|}, L2W likewise,
//       E e^{2|Z_tau|} <= lambda2^{tau-1} e^{2|c(z)| + L2V + L2W} + beta2 sum_{k<tau-1} lambda2^k
//       (prop:geometric-stability for V2 from the first block on; needs ||A|| <= 1 and
//       rank R_* = n, otherwise no variance bound is used and the check cannot PASS).
//   A check covers G claims (instances, and taus): FAIL p-value
//   min(1, G min_i p_fail_i) (Bonferroni), PASS p-value max_i p_pass_i (the
//   intersection-union test: "every claim holds" is supported iff each is, at
//   level alpha, with no multiplicity penalty). Reported observed / bound /
//   slack / interval are those of the piece with the largest mean/bound
//   (interval lower end at alpha/G, upper end at alpha).
//
// NOT-APPLICABLE when assump:disturbance (Gaussian W), assump:reachable
// (||A|| <= 1, rank R_* = n, kappa <= n) fails; nothing is simulated when
// m_q is undefined (singular A, ERRATA F5) or the plant is not reachable.
// Results are reproducible from ctx.seed and independent of ctx.threads.

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "bounds/drift.h"
#include "bounds/quantities.h"
#include "checks/check.h"
#include "checks/claim_labels.h"
#include "lib/problem.h"

namespace boundcheck::checks {

// tau = 1..kMultiStepHorizon for eqn:deterministic-param-bounds.
inline constexpr int kMultiStepHorizon = 20;
// The noise moments L2V, L2W enter the variance bound with this many of their
// error estimates added (quadrature estimates are conservative already; RQMC
// estimates are one standard error).
inline constexpr double kNoiseErrorMargin = 4.0;

// Everything the checks need from the plant.
struct DriftModel {
  Eigen::MatrixXd A, B, A_kappa, R, g;  // R = R_*, g = g(A, B)
  int kappa = 0;
  double D = 0.0, C = 0.0;
  double sigma_min_g = 0.0;
  bounds::DriftInputs drift;     // ||R_*||, ||R_*^dagger||, M_q, m_q, D, M_Vbar, M_Wbar
  double log_E_exp_2V = 0.0;     // ln E e^{2|Vbar|} (+ margin)
  double log_E_exp_2W = 0.0;     // ln E e^{2|Wbar|} (+ margin); +inf for Student-t W
  std::vector<double> epsilons;  // the eps values checked (see the top of this file)
  std::string eps_note;
  bool defined = false;          // false: nothing can be simulated (see `reason`)
  bool variance_bounds = false;  // multi-step variance bound available (||A|| <= 1, rank n)
  std::string reason;            // why !defined
};
// Never throws for a plant that fails an assumption (the checks' applicability is the
// framework's: CheckSpec, checks/registry.h); InputError for invalid input as bounds/
// throws it.
DriftModel BuildDriftModel(const Problem& problem);  // computes the quantities
DriftModel BuildDriftModel(const Problem& problem, const bounds::Quantities& q);

// c(z) = A^kappa z + R_* sat_D(-gbar z) for the gain gbar = g(Abar, Bbar).
Eigen::VectorXd DeterministicPart(const DriftModel& model, const Eigen::MatrixXd& gbar,
                                  const Eigen::VectorXd& z);
// Delta(gbar) above: a rigorous bound on sup_x |sat_D(-gbar x) - sat_D(-g x)|.
double ControlErrorSupBound(const DriftModel& model, const Eigen::MatrixXd& gbar);
// ln of the variance bounds above, for Y = e^{|Z_tau| - shift}, tau >= 1:
// tau = 1 uses the exact |c(z)|; tau >= 2 needs model.variance_bounds
// (otherwise +inf).
double LogSecondMomentBound(const DriftModel& model, const Eigen::MatrixXd& gbar,
                            const Eigen::VectorXd& z, int tau, double shift);
// ln(lambda^tau e^{|z| - shift} + beta e^{-shift} sum_{k<tau} lambda^{tau-1-k}) at eps, tau >= 0.
double LogMultiStepBound(const DriftModel& model, double eps, double norm_z, int tau, double shift);

// One frozen instance: the estimate, the initial state and which condition it tests.
struct FrozenInstance {
  std::string name;
  Eigen::MatrixXd A_bar, B_bar;
  Eigen::VectorXd z;
  double eps = 0.0;
  bool on_K = false;
};
// The instances of lemma:stability-deterministic-param (seeded search; see
// the top of this file). Requires model.defined.
std::vector<FrozenInstance> DriftInstances(const CheckContext& ctx, const DriftModel& model);

// Samples of |Z_tau| for tau = 1..taus, trial i = 0..count-1 (row-major:
// [i * taus + tau - 1]), chaining sim::BlockMap with stream seed `seed`.
// Split over `threads` threads; the values do not depend on the split.
std::vector<double> SampleFrozenNorms(const Problem& problem, const FrozenInstance& instance,
                                      std::uint64_t seed, std::int64_t count, int taus,
                                      int threads);

CheckResult CheckDriftConditions(const CheckContext& ctx);
CheckResult CheckMultiStepDriftBound(const CheckContext& ctx);

// Registers the two checks above (called by RegisterBuiltinChecks).
void RegisterExpectationChecks();

}  // namespace boundcheck::checks
