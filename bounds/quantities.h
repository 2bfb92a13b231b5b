#pragma once
// Every explicit quantity of the paper for one plant, with the assumptions and
// their margins: the data behind `boundcheck bounds`, the checker and the
// report. Each field names the paper label it comes from; quantities that are
// undefined for a plant are std::nullopt, with the reason recorded.

#include <cstdint>
#include <memory>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "bounds/assumptions.h"
#include "bounds/bmsb_select.h"
#include "bounds/drift.h"
#include "lib/problem.h"

namespace boundcheck::bounds {

// Where the BMSB constants of a Quantities come from (Quantities::bmsb_source), named
// "given", "certified" and "absent" in `bounds --json` ("bmsb"."source") and the reports.
// kNotEvaluated (named ""): ComputeQuantities stopped before the BMSB part ((A, B) not
// kappa-step reachable).
enum class BmsbSource { kNotEvaluated, kGiven, kCertified, kAbsent };
const char* ToString(BmsbSource source);
// nullopt for a name that is none of them.
std::optional<BmsbSource> BmsbSourceFromString(std::string_view name);

struct Erratum {
  std::string id;       // "E1", "E2", ... (../shared/paper/ERRATA.md)
  std::string summary;  // what was corrected
};

// The quantities the paper defines, in the corrected form (errata applied),
// plus the printed form where it differs.
struct Quantities {
  // Reachability (assump:reachable, eqn:control-strategy).
  int n = 0, m = 0, kappa = 0, controllability_index = 0, rank_R = 0;
  double rank_tolerance = 0, norm_A = 0, spectral_radius_A = 0;
  double norm_R = 0, norm_R_pinv = 0, sigma_min_RRt = 0, sigma_min_g = 0;
  bool A_singular = false;

  // Perturbation (lemma:control-error, lemma:control-error-simplified).
  std::optional<double> q3, q4, q1, m_q, M_q;

  // Noise (text after eqn:closed-loop-system; E1, E4).
  double M_Wbar = 0, M_Vbar = 0, tr_Sigma_V = 0, tr_Sigma_W = 0;
  std::optional<double> subgaussian_proxy;
  std::string M_Wbar_method, M_Vbar_method;
  double M_Wbar_error = 0, M_Vbar_error = 0;

  // Drift (lemma:stability-deterministic-param, theorem:stability-bound-all-epsilon).
  double assumption3_margin = 0;  // D/||R_*^dagger|| - M_Vbar - M_Wbar (assump:large-sat-level)
  std::optional<double> epsilon, epsilon_max, lambda, beta, log_N3, N3;
  bool epsilon_defaulted = false;

  // BMSB constants used (assump:bmsb): given or certified.
  std::optional<int> bmsb_k;
  std::optional<Eigen::MatrixXd> Gamma_sb;
  std::optional<double> bmsb_p;
  BmsbSource bmsb_source = BmsbSource::kNotEvaluated;
  // bmsb_source == kCertified ([bmsb] certify = true; it wins over constants given in
  // the same table, which are then ignored with a note): the chosen certificate, the
  // target it minimised and a summary of the search (bounds/bmsb_select.h).
  std::optional<BmsbSelection> bmsb_selection;
  // bmsb_source == kGiven and the laws are ones the certificate handles (Gaussian W,
  // V uniform on a ball; bounds/bmsb.h): what boundcheck can PROVE beside what was given
  // (docs/bmsb-certificate.md, "Hand-given constants").
  //  - bmsb_at_given: the certificate at the given k and a Gamma_sb' >= the given Gamma_sb
  //    of the certificate's form diag(gamma_x^2 I_n, gamma_u^2 I_m): Gamma_sb itself when it
  //    has that form, else gamma_x^2 = gamma_u^2 = lambda_max(Gamma_sb). A (k, Gamma_sb', p')
  //    certificate implies (k, Gamma_sb, p') (the threshold sqrt(zeta^T Gamma zeta) only
  //    shrinks), so the given p is proven when p <= bmsb_at_given->p.
  //  - bmsb_certified (only with QuantitiesOptions::certified_alternative): every
  //    quantity again with [bmsb] certify = true (same target): the certified
  //    alternative, with its own T_0, tau_0', K and bound. The downstream quantities
  //    above still use the GIVEN constants.
  //  - bmsb_certificate_refused: why neither exists (law not handled, or no candidate
  //    with a finite target); empty otherwise.
  struct BmsbAtGiven {
    BmsbCertificate certificate;
    bool exact_form = false;  // Gamma_sb' == the given Gamma_sb
    bool covers_given = false;  // given p <= certificate.p
  };
  std::optional<BmsbAtGiven> bmsb_at_given;
  std::shared_ptr<const Quantities> bmsb_certified;
  std::string bmsb_certificate_refused;

  // Estimation (prop:estim-bound-all-time): T_0(delta, x0) and T_0(delta/2, x0).
  std::optional<std::uint64_t> T0, T0_half_delta;
  std::optional<double> e_at_T0;  // e(T_0, delta, x0)

  // Stability (theorem:stability-bound-all-epsilon, lemma:bound-time-stable,
  // theorem:simplified-bound-v3), all at (eps, delta/2, x0) as the theorem uses them.
  std::optional<std::uint64_t> tau0_prime;  // exact; nullopt beyond 2^64 - 1
  std::optional<double> tau0_prime_approx;  // the same as a double (always, when defined)
  std::optional<double> log_K, bound_limit, bound_sup;  // bound_sup: its value at tau = 0
  // Outside the theorem: when its eps is undefined (assump:large-sat-level fails) but
  // m_q and the estimation inputs are defined, tau_0'(eps, delta/2, x0) of def:tau_0'
  // (defined for every eps > 0) at eps = m_q/2, the eps the lemma:bound-time-stable and
  // drift checks use then: how long learning takes until the estimate stays inside the
  // domain of lemma:control-error-simplified. Not an input of any bound.
  std::optional<double> tau0_prime_outside_eps;
  std::optional<std::uint64_t> tau0_prime_outside;  // exact; nullopt beyond 2^64 - 1
  std::optional<double> tau0_prime_outside_approx;
  std::optional<double> L1, L2, N1, log_N2;                         // corrected (E5, F2, F3)
  std::optional<double> L1_printed, L2_printed, N1_printed, log_N2_printed;  // as printed
  std::optional<bool> lemma_bound_time_stable_holds;          // L2 + L1 ln(1/delta) >= tau0'
  std::optional<bool> lemma_bound_time_stable_printed_holds;  // the same with printed L's

  // Design queries.
  std::optional<double> min_u_max_fixed_C;      // smallest u_max with Assumption 4, C fixed
  std::optional<double> min_u_max_fixed_ratio;  // same with C/u_max fixed
  std::string min_u_max_fixed_ratio_note;       // "none exists: sup of the margin is ..."
  std::optional<double> epsilon_min_sup_bound;  // eps minimising sup_tau of the Theorem 2 bound

  // What was not computed because QuantitiesOptions did not ask for it (those values are
  // nullopt / nullptr): "design_queries" (min_u_max_fixed_ratio, epsilon_min_sup_bound)
  // and "certified_alternative" (bmsb_certified, for hand-given constants the
  // certificate handles). ToJson names each under "not_computed".
  std::vector<std::string> not_computed;

  std::vector<AssumptionStatus> assumptions;
  std::vector<Erratum> errata;
  std::vector<std::string> notes;  // why a quantity is null, methods used, ...

  // Every assumption the theorem needs (bounds/assumptions.h, kTheoremResult) that q
  // evaluated holds.
  bool TheoremApplies() const;
};

struct QuantitiesOptions {
  // Hand-given BMSB constants: also compute the certified alternative
  // (Quantities::bmsb_certified: a full BMSB search, ~1200 certificates, 0.05 s for
  // m = 1 and ~1.5 s for m >= 2; docs/bounds-cost.md). `certify` and the
  // assump:bmsb/certificate check ask for it, `bounds` only with --certified-alternative;
  // the certificate at the given constants (bmsb_at_given) is always computed.
  bool certified_alternative = false;
  // The design queries that cost a search (Quantities::min_u_max_fixed_ratio: Brent and
  // toms748 over u_max, each step a quadrature of M_Vbar; epsilon_min_sup_bound: ~100
  // evaluations of tau_0'). false: both are nullopt, named in Quantities::not_computed.
  // min_u_max_fixed_C (a closed form) is always computed. `certify` asks for them,
  // `bounds` and `sweep` only with --design (docs/bounds-cost.md), the Python module's
  // bounds() with design=True: the default is theirs (about 2 ms against 30 ms).
  bool design_queries = false;
  // Called as each part of the computation begins, with its 1-based position among
  // kQuantityPhases parts and what it computes ("noise constants (M_W̄, M_V̄)"); the
  // command shows it as progress on large plants. Never changes a result.
  std::function<void(int phase, std::string_view what)> on_phase = nullptr;
};

// The number of parts ComputeQuantities reports through QuantitiesOptions::on_phase.
inline constexpr int kQuantityPhases = 6;

// Computes everything; never throws for a plant that fails an assumption
// (that is a result), only for invalid input or a numerical failure.
Quantities ComputeQuantities(const Problem& problem, const QuantitiesOptions& options = {});

// The inputs of def:e / def:T_0 (bounds/estim_bound_all_time.h) for `problem`: n, m, the
// noise numbers (sub-Gaussian proxy sigma2, tr Sigma_V, tr Sigma_W), ||B||, D, |x0| and
// [bound.constants]; k, p, Gamma_sb are left unset (the BMSB search fills them).
EstimationInputs EstimationInputsBase(const Problem& problem, double sigma2, double tr_Sigma_V,
                                      double tr_Sigma_W);
// The same with the BMSB constants and noise numbers of `q`: the inputs every
// downstream quantity of `q` uses. nullopt when q has no BMSB constants or W has no
// sub-Gaussian variance proxy (assump:disturbance, E4).
std::optional<EstimationInputs> EstimationInputsOf(const Problem& problem, const Quantities& q);

// The inputs of lemma:stability-deterministic-param (def:lambda, def:beta; bounds/drift.h)
// for `problem` from `q`: ||R_*||, ||R_*^dagger||, M_q, m_q, D, M_Vbar, M_Wbar, built here
// only. nullopt when m_q or M_q is undefined (lemma:control-error-simplified, ERRATA F5).
std::optional<DriftInputs> DriftInputsOf(const Problem& problem, const Quantities& q);

// The Theorem 2 bound ln(2/delta) + ln(K(eps,delta/2,x0) lambda^tau + N3)
// (eqn:cor-stability-bound-all-epsilon-main-bound) at sub-sampled time tau;
// nullopt when undefined for this plant.
std::optional<double> TheoremBoundAt(const Quantities& q, double delta, double tau);

// Presentation (ToJson, ToTable, the descriptor of each quantity): bounds/quantities_io.h.
// Design queries (min_u_max_*): bounds/design_queries.h.

}  // namespace boundcheck::bounds
