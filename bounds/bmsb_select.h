#pragma once
// Choosing the BMSB constants (k, Gamma_sb, p) of assump:bmsb for a plant: the
// certificate of bounds/bmsb.h (docs/bmsb-certificate.md) evaluated by
// OptimiseBmsb over (k, gamma_x, gamma_u), Gamma_sb = diag(gamma_x^2 I_n, gamma_u^2 I_m),
// minimising one of the paper's downstream quantities (the "target"):
//   "T0"          T_0(delta, x0) of def:T_0 (bounds/estim_bound_all_time.h), the burn-in of
//                 prop:estim-bound-all-time;
//   "tau0_prime"  tau_0'(eps, delta/2, x0) of def:tau_0' (bounds/stability.h), the one
//                 theorem:stability-bound-all-epsilon uses;
//   "bound"       the Theorem 2 bound ln(2/delta) + ln(K(eps, delta/2, x0) lambda^tau + N3)
//                 (eqn:cor-stability-bound-all-epsilon-main-bound) at tau = target_tau
//                 (0: its supremum over tau, attained at tau = 0).
// Every target is evaluated with EstimationInputs built from the plant and the
// candidate's (k, Gamma_sb, p) exactly as bounds/quantities.cc builds them for the
// downstream quantities, so the chosen constants are the ones the product then uses.
//
// eps (targets "tau0_prime" and "bound"): the eps of [bound] epsilon when given,
// otherwise half of EpsilonMax (bounds/drift.h), the same default as
// ComputeQuantities; EpsilonMax does not depend on the BMSB constants. When eps is
// undefined (Assumption 4, assump:large-sat-level, fails, or m_q / M_q are undefined)
// these targets cannot be evaluated: SelectBmsb then minimises T0 instead and says so
// in `fallback_note` (a plant that fails an assumption is a result, not an error).
//
// Robustness: a candidate whose p is 0 (gamma_u >= C, k = 1) or whose target is
// undefined or beyond 2^64 (T_0, tau_0' overflow: NumericalError) counts as +inf;
// InputError from a target propagates (it is a bug or bad input, not a bad candidate).

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "bounds/bmsb.h"
#include "bounds/drift.h"
#include "bounds/estim_bound_all_time.h"
#include "lib/problem.h"

namespace boundcheck::bounds {

// The target enumeration and its names (ToString) are the plant's: lib/problem.h.
using ::boundcheck::BmsbTarget;
// The inverse of ToString(BmsbTarget); throws InputError for any other string.
BmsbTarget BmsbTargetFromString(std::string_view text);

// Everything the targets need that does not depend on the BMSB constants.
struct BmsbTargetContext {
  // EstimationInputs without (k, p, Gamma_sb): n, m, sigma2, tr_Sigma_V, tr_Sigma_W,
  // norm_B, D, norm_x0, constants (bounds/estim_bound_all_time.h).
  EstimationInputs base;
  double delta = 0.05;  // [bound] delta, in (0, 1)
  int kappa = 0;        // block length of Algorithm 1
  // Set when eps is defined (see top); needed by kTau0Prime and kBound.
  std::optional<DriftInputs> drift;
  std::optional<double> epsilon;
};

// `base` with k, p and Gamma_sb = diag(gamma_x^2 I_n, gamma_u^2 I_m) filled in.
EstimationInputs EstimationInputsFor(const EstimationInputs& base, int k, double gamma_x,
                                     double gamma_u, double p);

// The target's value for one certificate (see top):
//   kT0:        T_0(delta, x0) as a double (exact integer below 2^53);
//   kTau0Prime: tau_0'(eps, delta/2, x0) (ExactCount::approx);
//   kBound:     the log of the Theorem 2 bound at tau.
// +inf when cert.p <= 0 or the value overflows (NumericalError from T_0 / tau_0').
// Throws InputError when kTau0Prime / kBound is asked without drift and epsilon in the
// context, or for invalid inputs.
double BmsbTargetValue(const BmsbCertificate& cert, const BmsbTargetContext& context,
                       BmsbTarget target, double tau = 0.0);

struct BmsbSelectOptions {
  int k_min = 2, k_max = 8;       // k = 1 never works (bounds/bmsb.h)
  BmsbOptimiseOptions optimise;   // NLopt method, budget, search box, certificate options
};

// A short account of the search for reports.
struct BmsbSearchSummary {
  int evaluations = 0;             // certificates computed
  int finite_evaluations = 0;      // of them with a finite target
  struct PerK {
    int k = 0;
    double gamma_x = 0.0, gamma_u = 0.0, p = 0.0;
    double target_value = 0.0;     // +inf when no candidate with this k had a finite target
  };
  std::vector<PerK> per_k;         // the best candidate for each k in [k_min, k_max]
};

struct BmsbSelection {
  BmsbCertificate certificate;     // the chosen (k, gamma_x, gamma_u, p) and diagnostics
  BmsbTarget target = BmsbTarget::kT0;  // the target actually minimised
  BmsbTarget requested = BmsbTarget::kT0;
  std::string fallback_note;       // non-empty when target != requested (why)
  double target_tau = 0.0;         // kBound: the tau used
  double target_value = 0.0;       // BmsbTargetValue(certificate, ..., target, target_tau)
  std::optional<double> epsilon;   // the eps used by kTau0Prime / kBound
  BmsbSearchSummary search;
  EstimationInputs estimation;     // EstimationInputsFor(base, k, gamma_x, gamma_u, p)
};

// Certifies and chooses (k, Gamma_sb, p) for `problem` minimising the target named
// by problem.bmsb.target (at problem.bmsb.target_tau), with the context built by the
// caller (ComputeQuantities builds it from the plant's constants). Refuses laws the
// certificate cannot handle with the InputError of BmsbPlantOf (W not Gaussian, V not
// uniform on a ball); NumericalError (best value +inf) when no candidate has a finite
// target.
BmsbSelection SelectBmsb(const Problem& problem, const BmsbTargetContext& context,
                         const BmsbSelectOptions& options = {});

}  // namespace boundcheck::bounds
