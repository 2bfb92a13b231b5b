#include "bounds/quantities.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "bounds/drift.h"
#include "bounds/estimation.h"
#include "bounds/noise.h"
#include "bounds/perturbation.h"
#include "bounds/reachability.h"
#include "bounds/stability.h"
#include "lib/errors.h"
#include "lib/linalg.h"

namespace boundcheck::bounds {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Smallest u_max satisfying assump:large-sat-level when C/u_max = ratio is
// fixed. margin(u) = u (1 - ratio)/||R^dagger|| - M_Vbar(ratio u) - M_Wbar is
// concave in u (M_Vbar(C) = ln E e^{C |R S_1|} is a log-moment-generating
// function of C, hence convex, and the first term is linear), so {margin > 0}
// is an interval: find the maximiser by golden section and the left root by
// bisection.
struct RatioQuery {
  std::optional<double> u_min;
  double sup_margin = -kInf;
  std::string note;
};

RatioQuery SmallestUmaxAtFixedRatio(const Eigen::MatrixXd& R, int m, double ratio,
                                    double norm_R_pinv, double M_Wbar) {
  RatioQuery out;
  if (!std::isfinite(M_Wbar)) {
    out.note = "none exists: M_Wbar is infinite";
    return out;
  }
  // rho_V >= max |R s| over the product of unit balls (sum of the block norms):
  // M_Vbar(C) <= C rho_V. The search is capped where C rho_V = 100, beyond which
  // e^{|Vbar|} spans more than 40 decades and the quadrature of M_Vbar is not
  // trusted; the asymptotic slope (1 - ratio)/||R^dagger|| - ratio rho_V (a lower
  // bound on the slope of the margin for large u, since M_Vbar(C) <= C rho_V)
  // says whether the margin can still become positive beyond the cap.
  double rho_V = 0.0;
  for (Eigen::Index i = 0; i + m <= R.cols(); i += m) rho_V += SpectralNorm(R.middleCols(i, m));
  const double u_cap = 100.0 / (ratio * rho_V);
  auto margin = [&](double u) {
    return u * (1.0 - ratio) / norm_R_pinv -
           LogExpNormUniformBallImage(R, m, ratio * u).value - M_Wbar;
  };
  // Golden section for the maximiser of the concave margin on (0, u_cap].
  double a = 1e-9 * u_cap, b = u_cap;
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - phi * (b - a), d = a + phi * (b - a);
  double fc = margin(c), fd = margin(d);
  for (int it = 0; it < 120 && (b - a) > 1e-9 * b; ++it) {
    if (fc < fd) {
      a = c; c = d; fc = fd; d = a + phi * (b - a); fd = margin(d);
    } else {
      b = d; d = c; fd = fc; c = b - phi * (b - a); fc = margin(c);
    }
  }
  const double u_star = 0.5 * (a + b);
  const double best = margin(u_star);
  out.sup_margin = best;
  if (best <= 0.0) {
    const double slope = (1.0 - ratio) / norm_R_pinv - ratio * rho_V;
    if (u_star > 0.99 * u_cap && slope > 0.0) {
      out.note = fmt::format("holds beyond u_max = {:.6g} (outside the range where M_Vbar is "
                             "computed; the margin grows at least like {:.3g} u_max)",
                             u_cap, slope);
    } else {
      out.note = fmt::format("none exists: the supremum of the margin over u_max is {:.6g} "
                             "(at u_max = {:.6g})",
                             best, u_star);
    }
    return out;
  }
  // margin(0+) = -M_Wbar <= 0 < margin(u_star): bisect for the left root.
  double left = 0.0, right = u_star;
  for (int it = 0; it < 200 && (right - left) > 1e-12 * right; ++it) {
    const double mid = 0.5 * (left + right);
    if (mid > 0.0 && margin(mid) > 0.0) right = mid; else left = mid;
  }
  out.u_min = right;
  return out;
}

void AddErrata(Quantities& q) {
  q.errata = {
      {"E1", "W̄ = Σ_{i<κ} A^i W_{κ(τ+1)-1-i}, so M_W̄ uses Σ_{i<κ} A^i Σ_W A^{iᵀ} "
             "(eqn:closed-loop-system)"},
      {"E2", "def:q_7 uses ‖(R Rᵀ)^{-1}‖, not ‖(Rᵀ R)^{-1}‖"},
      {"E3", "def:q_8: q_6(κ,ε,…) read as q_6(ε,κ,…)"},
      {"E4", "def:e uses the sub-Gaussian variance proxy of W (λ_max(Σ_W) for Gaussian W)"},
      {"E5", "lemma:bound-time-stable: factor 2 on f_4 and f_5 restored in L_1..L_5"},
      {"E6", "theorem:stability-bound-all-epsilon: λ^{-1} in K is λ(ε)^{-1}; K(ε,δ/2) is "
             "K(ε,δ/2,x_0)"},
      {"F1", "lemma:control-error-simplified: chord of the convex q_2 on [0, q_1/2]"},
      {"F2", "L_4 gains + ln det Γ_sb^{-1} (eqn:lemma-bound-time-stable-20)"},
      {"F3", "T_0 and τ_0' are integers: ceilings of the real bounds"},
      {"F4", "q_1 = q_4 (q_5 → ∞ as ε → q_3)"},
      {"F5", "A must be nonsingular for m_q > 0; checked and reported"},
  };
}

struct SimplifiedBound2 {
  BoundTimeConstants lemma;
  SimplifiedBoundConstants theorem;
};

}  // namespace

bool Quantities::TheoremApplies() const {
  for (const auto& a : assumptions) {
    if (a.required_by_theorem && !a.holds) return false;
  }
  return true;
}

namespace {

// Hand-given BMSB constants: the certificate at the given (k, Gamma_sb) and the
// certified alternative (quantities.h, bmsb_at_given / bmsb_certified).
void CertifyGivenBmsb(const Problem& problem, bool alternative_too, Quantities& q) {
  try {
    BmsbPlantOf(problem);
  } catch (const InputError& e) {
    q.bmsb_certificate_refused = e.what();
    return;
  }
  const int n = problem.n(), m = problem.m();
  const Eigen::MatrixXd& G = *q.Gamma_sb;
  // The certificate's form diag(gamma_x^2 I_n, gamma_u^2 I_m), exactly?
  const double gx2 = G(0, 0), gu2 = G(n, n);
  bool exact = true;
  for (int i = 0; i < n + m; ++i) {
    for (int j = 0; j < n + m; ++j) {
      const double want = i != j ? 0.0 : (i < n ? gx2 : gu2);
      if (G(i, j) != want) exact = false;
    }
  }
  double gamma_x = std::sqrt(gx2), gamma_u = std::sqrt(gu2);
  if (!exact) {
    const double lmax = SymmetricEigenvalues(G)(n + m - 1);
    gamma_x = gamma_u = std::sqrt(lmax);
  }
  Quantities::BmsbAtGiven at;
  at.certificate = CertifyBmsbForProblem(problem, *q.bmsb_k, gamma_x, gamma_u);
  at.exact_form = exact;
  at.covers_given = *q.bmsb_p <= at.certificate.p;
  q.bmsb_at_given = std::move(at);
  if (!alternative_too) return;

  Problem alternative = problem;
  alternative.bmsb.certify = true;
  try {
    q.bmsb_certified = std::make_shared<const Quantities>(ComputeQuantities(alternative));
  } catch (const NumericalError& e) {
    q.bmsb_certificate_refused = std::string("no certified alternative: ") + e.what();
  }
}

}  // namespace

Quantities ComputeQuantities(const Problem& problem, const QuantitiesOptions& options) {
  Quantities q;
  AddErrata(q);
  q.n = problem.n();
  q.m = problem.m();
  q.kappa = problem.kappa;
  const double D = problem.D();

  // --- Reachability (assump:reachable) -------------------------------------
  const Reachability r = ComputeReachability(problem.A, problem.B, problem.kappa);
  q.controllability_index = r.controllability_index;
  q.rank_R = r.rank;
  q.rank_tolerance = r.rank_tolerance;
  q.norm_A = r.norm_A;
  q.spectral_radius_A = r.spectral_radius_A;
  q.norm_R = r.norm_R;
  q.norm_R_pinv = r.norm_R_pinv;
  q.sigma_min_RRt = r.sigma_min_RRt;
  q.sigma_min_g = r.sigma_min_g;
  q.A_singular = r.A_singular;

  q.assumptions.push_back(
      {"assump:disturbance", "W_t i.i.d., unbounded support, mean-zero, sub-Gaussian",
       problem.w_law == DisturbanceLaw::kGaussian, std::nullopt,
       problem.w_law == DisturbanceLaw::kGaussian
           ? "Gaussian W: sub-Gaussian with variance proxy λ_max(Σ_W)"
           : fmt::format("{} W is not sub-Gaussian: outside the theorem", ToString(problem.w_law)),
       true});
  q.assumptions.push_back({"assump:reachable/norm", "‖A‖ ≤ 1", r.norm_A <= 1.0 + 1e-12,
                           1.0 - r.norm_A,
                           fmt::format("‖A‖ = {:.6g}, ρ(A) = {:.6g}", r.norm_A,
                                       r.spectral_radius_A),
                           true});
  q.assumptions.push_back(
      {"assump:reachable/rank", "(A, B) κ-step reachable, κ ≤ n", r.reachable,
       std::sqrt(std::max(0.0, r.sigma_min_RRt)),
       fmt::format("rank R_κ = {} (n = {}, SVD tolerance {:.3g}), σ_min(R_κ) = {:.6g}, "
                   "controllability index {}",
                   r.rank, q.n, r.rank_tolerance, std::sqrt(std::max(0.0, r.sigma_min_RRt)),
                   r.controllability_index),
       true});
  q.assumptions.push_back(
      {"assump:exciting-noise", "V_t i.i.d., |V_t| ≤ C, independent of W", true, 0.0,
       fmt::format("{} V of radius C = {:.6g}: sup |V| = C (margin 0 by construction)",
                   ToString(problem.v_law), problem.C),
       true});
  q.assumptions.push_back({"F5:nonsingular-A", "A nonsingular (hidden assumption, ERRATA F5)",
                           !r.A_singular, SigmaMin(problem.A),
                           fmt::format("σ_min(A) = {:.6g}, σ_min(g(A,B)) = {:.6g}",
                                       SigmaMin(problem.A), r.sigma_min_g),
                           true});
  if (!r.reachable) {
    q.notes.push_back("(A, B) is not κ-step reachable: no further quantity is defined");
    return q;
  }

  // --- Perturbation (lemma:control-error) ----------------------------------
  const PerturbationConstants pc = ComputePerturbationConstants(problem.A, problem.B, problem.kappa);
  if (pc.defined) {
    q.q3 = pc.q3;
    q.q4 = pc.q4;
    q.q1 = pc.q1;
    q.m_q = pc.m_q;
    q.M_q = pc.M_q;
  } else {
    q.notes.push_back("q_4, m_q, M_q undefined: " + pc.reason);
  }

  // --- Noise ------------------------------------------------------------------
  const NoiseConstants nc = ComputeNoiseConstants(problem, r.R);
  q.M_Wbar = nc.M_Wbar;
  q.M_Vbar = nc.M_Vbar;
  q.tr_Sigma_V = nc.tr_Sigma_V;
  q.tr_Sigma_W = nc.tr_Sigma_W;
  q.subgaussian_proxy = nc.subgaussian_proxy;
  q.M_Wbar_method = nc.w_detail.method;
  q.M_Vbar_method = nc.v_detail.method;
  q.M_Wbar_error = nc.w_detail.error_estimate;
  q.M_Vbar_error = nc.v_detail.error_estimate;

  // --- Assumption 3 of the issue = assump:large-sat-level ----------------------
  q.assumption3_margin = D / r.norm_R_pinv - nc.M_Vbar - nc.M_Wbar;
  const bool large_sat = q.assumption3_margin > 0.0;
  q.min_u_max_fixed_C = problem.C + r.norm_R_pinv * (nc.M_Vbar + nc.M_Wbar);
  if (!std::isfinite(*q.min_u_max_fixed_C)) q.min_u_max_fixed_C.reset();
  const RatioQuery rq = SmallestUmaxAtFixedRatio(r.R, problem.m(), problem.C / problem.u_max,
                                                 r.norm_R_pinv, nc.M_Wbar);
  q.min_u_max_fixed_ratio = rq.u_min;
  q.min_u_max_fixed_ratio_note = rq.note;
  {
    std::string detail = fmt::format(
        "D/‖R_*^†‖ = {:.6g}, M_V̄ = {:.6g}, M_W̄ = {:.6g}", D / r.norm_R_pinv, nc.M_Vbar, nc.M_Wbar);
    if (!large_sat) {
      if (q.min_u_max_fixed_C) {
        detail += fmt::format("; holds for u_max > {:.6g} with C = {:.6g} fixed",
                              *q.min_u_max_fixed_C, problem.C);
      }
      if (rq.u_min) {
        detail += fmt::format("; with C/u_max = {:.4g} fixed, for u_max > {:.6g}",
                              problem.C / problem.u_max, *rq.u_min);
      } else {
        detail += fmt::format("; with C/u_max = {:.4g} fixed: {}", problem.C / problem.u_max,
                              rq.note);
      }
    }
    q.assumptions.push_back({"assump:large-sat-level", "D/‖R_*^†‖ > M_V̄ + M_W̄", large_sat,
                             std::isfinite(q.assumption3_margin)
                                 ? std::optional<double>(q.assumption3_margin)
                                 : std::nullopt,
                             detail, true});
  }

  // --- BMSB constants (assump:bmsb) -------------------------------------------
  // certify = true wins over constants given in the same [bmsb] table
  // (docs/bmsb-certificate.md, "Wiring into the product").
  if (problem.bmsb.certify) {
    BmsbPlantOf(problem);  // refuses W not Gaussian / V not uniform on a ball (InputError)
    BmsbTargetContext ctx;
    // Gaussian W: sigma2 = lambda_max(Sigma_W) (E4).
    ctx.base = EstimationInputsBase(problem, *nc.subgaussian_proxy, nc.tr_Sigma_V, nc.tr_Sigma_W);
    ctx.delta = problem.delta;
    ctx.kappa = problem.kappa;
    if (q.M_q && q.m_q && large_sat) {
      // The eps the downstream quantities use (below): [bound] epsilon, or half of
      // EpsilonMax, which does not depend on the BMSB constants.
      const DriftInputs drift{r.norm_R, r.norm_R_pinv, *q.M_q, *q.m_q, D, nc.M_Vbar, nc.M_Wbar};
      const double eps_max = EpsilonMax(drift);
      const double eps = problem.epsilon.value_or(0.5 * eps_max);
      if (eps > 0.0 && eps < eps_max) {
        ctx.drift = drift;
        ctx.epsilon = eps;
      }
    }
    BmsbSelection sel = SelectBmsb(problem, ctx);
    const BmsbCertificate& c = sel.certificate;
    q.bmsb_k = c.k;
    q.Gamma_sb = c.GammaSb(q.n);
    q.bmsb_p = c.p;
    q.bmsb_source = "certified";
    q.assumptions.push_back(
        {"assump:bmsb", "(k, Γ_sb, p)-BMSB of Z_t", true, std::nullopt,
         fmt::format("certified (k = {}, gamma_x = {:.6g}, gamma_u = {:.6g}, p = {:.6g}); "
                     "Γ_sb = diag(gamma_x² I_n, gamma_u² I_m), p ≤ p* ≤ {:.6g}, chosen to "
                     "minimise {} = {:.6g}",
                     c.k, c.gamma_x, c.gamma_u, c.p, c.p_upper, ToString(sel.target),
                     sel.target_value),
         true});
    if (problem.bmsb.k || problem.bmsb.Gamma_sb || problem.bmsb.p) {
      q.notes.push_back(
          "[bmsb] certify = true: the k, gamma_sb, p given in the plant file are ignored "
          "(the certificate wins)");
    }
    if (!sel.fallback_note.empty()) q.notes.push_back("BMSB certificate: " + sel.fallback_note);
    q.notes.push_back(fmt::format(
        "BMSB certificate: {} certificates evaluated over k in [{}, {}] (bounds/bmsb_select.h); "
        "default form of docs/bmsb-certificate.md (f = {}, n_b = {})",
        sel.search.evaluations, sel.search.per_k.empty() ? 0 : sel.search.per_k.front().k,
        sel.search.per_k.empty() ? 0 : sel.search.per_k.back().k, c.shift_factor,
        c.block_starts));
    q.bmsb_selection = std::move(sel);
  } else if (problem.bmsb.given()) {
    q.bmsb_k = *problem.bmsb.k;
    q.Gamma_sb = *problem.bmsb.Gamma_sb;
    q.bmsb_p = *problem.bmsb.p;
    q.bmsb_source = "given";
    CertifyGivenBmsb(problem, options.certified_alternative, q);
    std::string proof = "not proven by boundcheck";
    if (q.bmsb_at_given) {
      const Quantities::BmsbAtGiven& g = *q.bmsb_at_given;
      proof = fmt::format(
          "{}: the certificate at k = {}{} gives p ≥ {:.6g} ({} the given p)",
          g.covers_given ? "proven by the certificate" : "NOT proven: the certificate does not cover it",
          g.certificate.k,
          g.exact_form ? ", the given Γ_sb"
                       : fmt::format(", Γ_sb' = {:.6g} I ≥ Γ_sb", g.certificate.gamma_x * g.certificate.gamma_x),
          g.certificate.p, g.covers_given ? "≥" : "<");
    } else if (!q.bmsb_certificate_refused.empty()) {
      proof = "not proven by boundcheck (" + q.bmsb_certificate_refused + ")";
    }
    q.assumptions.push_back({"assump:bmsb", "(k, Γ_sb, p)-BMSB of Z_t", true, std::nullopt,
                             fmt::format("given by the user (k = {}, p = {:.6g}, λ_min(Γ_sb) = "
                                         "{:.6g}); {}",
                                         *q.bmsb_k, *q.bmsb_p,
                                         SymmetricEigenvalues(*q.Gamma_sb)(0), proof),
                             true});
  } else {
    q.bmsb_source = "absent";
    q.assumptions.push_back({"assump:bmsb", "(k, Γ_sb, p)-BMSB of Z_t", false, std::nullopt,
                             "no BMSB constants given", true});
  }

  // --- Drift -------------------------------------------------------------------
  if (!q.M_q) return q;
  const DriftInputs drift{r.norm_R, r.norm_R_pinv, *q.M_q, *q.m_q, D, nc.M_Vbar, nc.M_Wbar};
  if (large_sat) {
    q.epsilon_max = EpsilonMax(drift);
    q.epsilon_defaulted = !problem.epsilon.has_value();
    q.epsilon = problem.epsilon.value_or(0.5 * *q.epsilon_max);
    if (*q.epsilon >= *q.epsilon_max) {
      throw InputError(fmt::format(
          "{}: key 'bound.epsilon' is {:.6g}, but must be < epsilon_max = {:.6g} "
          "(theorem:stability-bound-all-epsilon)",
          problem.source_path, *q.epsilon, *q.epsilon_max));
    }
    q.lambda = Lambda(drift, *q.epsilon);
    // Just below epsilon_max, lambda(epsilon) = exp(ln lambda) rounds to 1 and
    // every later use of ln lambda (the Theorem 2 bound, tau_0') is 0: refuse
    // here, so that what `bounds` accepts `certify` can compute.
    if (!(*q.lambda < 1.0)) {
      throw InputError(fmt::format(
          "{}: key 'bound.epsilon' is {:.17g}, but must be < epsilon_max = {:.17g} by enough "
          "that lambda(epsilon) < 1 in double precision (here lambda = {:.17g}; "
          "theorem:stability-bound-all-epsilon)",
          problem.source_path, *q.epsilon, *q.epsilon_max, *q.lambda));
    }
    q.beta = Beta(drift, *q.epsilon);
    q.log_N3 = LogN3(drift, *q.epsilon);
    q.N3 = std::exp(*q.log_N3);
  } else {
    q.notes.push_back(
        "ε, λ(ε), β(ε), N_3, τ_0', ln K and the Theorem 2 bound are undefined: "
        "assump:large-sat-level fails");
  }

  // --- Estimation (prop:estim-bound-all-time) ----------------------------------
  if (!q.bmsb_p || !nc.subgaussian_proxy) {
    if (!nc.subgaussian_proxy) q.notes.push_back("e, T_0 undefined: W has no sub-Gaussian proxy");
    return q;
  }
  const EstimationInputs est = *EstimationInputsOf(problem, q);
  q.T0 = T0(problem.delta, est);
  q.T0_half_delta = T0(problem.delta / 2.0, est);
  q.e_at_T0 = E(static_cast<double>(*q.T0), problem.delta, est);

  if (!q.epsilon && q.m_q) {
    q.tau0_prime_outside_eps = 0.5 * *q.m_q;
    const ExactCount c = Tau0PrimeCount(*q.tau0_prime_outside_eps,
                                        FailureProbability::FromDelta(problem.delta).Halved(),
                                        problem.kappa, est);
    q.tau0_prime_outside_approx = c.approx;
    if (c.fits_uint64) q.tau0_prime_outside = c.value;
  }
  if (!q.epsilon) return q;
  // theorem:stability-bound-all-epsilon at (eps, delta/2, x0) (ERRATA E6).
  const FailureProbability delta = FailureProbability::FromDelta(problem.delta);
  const StabilityBoundParts parts =
      TheoremBoundParts(*q.epsilon, delta, problem.kappa, drift, est);
  q.tau0_prime_approx = parts.tau0_prime.approx;
  if (parts.tau0_prime.fits_uint64) {
    q.tau0_prime = parts.tau0_prime.value;
  } else {
    q.notes.push_back("τ_0' exceeds 2^64 - 1: only its double approximation is given");
  }
  q.log_K = parts.log_K;
  q.bound_limit = parts.Limit();
  q.bound_sup = parts.Sup();

  // lemma:bound-time-stable and theorem:simplified-bound-v3, corrected and printed,
  // at delta/2 (where the theorem evaluates tau_0').
  const SimplifiedBound2 corrected{BoundTimeStableConstants(*q.epsilon, problem.kappa, est,
                                                            ErrataForm::kCorrected),
                                   SimplifiedBound(*q.epsilon, problem.kappa, drift, est,
                                                   ErrataForm::kCorrected)};
  const SimplifiedBound2 printed{BoundTimeStableConstants(*q.epsilon, problem.kappa, est,
                                                          ErrataForm::kPrinted),
                                 SimplifiedBound(*q.epsilon, problem.kappa, drift, est,
                                                 ErrataForm::kPrinted)};
  q.L1 = corrected.lemma.L1;
  q.L2 = corrected.lemma.L2;
  q.N1 = corrected.theorem.N1;
  q.log_N2 = corrected.theorem.log_N2;
  q.L1_printed = printed.lemma.L1;
  q.L2_printed = printed.lemma.L2;
  q.N1_printed = printed.theorem.N1;
  q.log_N2_printed = printed.theorem.log_N2;
  q.lemma_bound_time_stable_holds =
      CheckBoundTimeStable(*q.epsilon, delta.Halved(), problem.kappa, est, ErrataForm::kCorrected)
          .holds;
  q.lemma_bound_time_stable_printed_holds =
      CheckBoundTimeStable(*q.epsilon, delta.Halved(), problem.kappa, est, ErrataForm::kPrinted)
          .holds;
  q.epsilon_min_sup_bound = EpsilonMinimisingSupBound(problem.delta, problem.kappa, drift, est);
  return q;
}

EstimationInputs EstimationInputsBase(const Problem& problem, double sigma2, double tr_Sigma_V,
                                      double tr_Sigma_W) {
  EstimationInputs in;
  in.n = problem.n();
  in.m = problem.m();
  in.sigma2 = sigma2;
  in.tr_Sigma_V = tr_Sigma_V;
  in.tr_Sigma_W = tr_Sigma_W;
  in.norm_B = SpectralNorm(problem.B);
  in.D = problem.D();
  in.norm_x0 = problem.x0.norm();
  in.constants = {problem.estim_profile.c_err, problem.estim_profile.c_T,
                  problem.estim_profile.c_p};  // [bound.constants]
  return in;
}

std::optional<EstimationInputs> EstimationInputsOf(const Problem& problem, const Quantities& q) {
  if (!q.bmsb_k || !q.bmsb_p || !q.Gamma_sb || !q.subgaussian_proxy) return std::nullopt;
  EstimationInputs in =
      EstimationInputsBase(problem, *q.subgaussian_proxy, q.tr_Sigma_V, q.tr_Sigma_W);
  in.k = *q.bmsb_k;
  in.p = *q.bmsb_p;
  in.Gamma_sb = *q.Gamma_sb;
  return in;
}

std::optional<double> TheoremBoundAt(const Quantities& q, double delta, double tau) {
  if (!q.log_K || !q.lambda || !q.log_N3) return std::nullopt;
  return LogTheoremBoundFromParts(tau, std::log(2.0 / delta), *q.log_K, std::log(*q.lambda),
                                  *q.log_N3);
}

}  // namespace boundcheck::bounds

namespace boundcheck::bounds {
namespace {

nlohmann::json Num(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return *v;
}
nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }
nlohmann::json Int(const std::optional<std::uint64_t>& v) {
  if (!v) return nullptr;
  return *v;
}
nlohmann::json Matrix(const Eigen::MatrixXd& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(row);
  }
  return rows;
}

std::string Fmt(const std::optional<double>& v) {
  if (!v) return "—";
  if (std::isinf(*v)) return *v > 0 ? "+inf" : "-inf";
  return fmt::format("{:.8g}", *v);
}
std::string Fmt(double v) { return Fmt(std::optional<double>(v)); }
std::string Fmt(const std::optional<std::uint64_t>& v) {
  return v ? fmt::format("{}", *v) : "—";
}
// A count given exactly when it fits in 64 bits, else as "~double" ("—": undefined).
std::string FmtCount(const std::optional<std::uint64_t>& exact, const std::optional<double>& approx) {
  if (exact) return Fmt(exact);
  return approx ? "~" + Fmt(approx) : "—";
}

// The certificate and search fields of `bmsb` (bounds/bmsb_select.h).
void WriteCertificate(nlohmann::json& b, const BmsbCertificate& c) {
  b["k"] = c.k;
  b["gamma_x"] = Num(c.gamma_x);
  b["gamma_u"] = Num(c.gamma_u);
  b["p"] = Num(c.p);
  b["p_upper"] = Num(c.p_upper);
  b["cells"] = c.cells;
  b["converged"] = c.converged;
  b["b_cell"] = {Num(c.b_lo), Num(c.b_hi)};
  b["error_accounted"] = Num(c.error_accounted);
  b["shift_factor"] = Num(c.shift_factor);
  b["block_starts"] = c.block_starts;
  b["note"] = c.note;
}

// What follows from the BMSB constants: T_0, e(T_0), tau_0' (exact, decimal, double;
// and outside the theorem), ln K and the Theorem 2 bound.
void WriteDownstream(nlohmann::json& out, const Quantities& q) {
  out["T0"] = Int(q.T0);
  out["T0_half_delta"] = Int(q.T0_half_delta);
  out["e_at_T0"] = Num(q.e_at_T0);
  out["tau0_prime"] = Int(q.tau0_prime);
  out["tau0_prime_decimal"] = q.tau0_prime ? nlohmann::json(std::to_string(*q.tau0_prime))
                                           : nlohmann::json();
  out["tau0_prime_approx"] = Num(q.tau0_prime_approx);
  out["tau0_prime_outside_eps"] = Num(q.tau0_prime_outside_eps);
  out["tau0_prime_outside"] = Int(q.tau0_prime_outside);
  out["tau0_prime_outside_approx"] = Num(q.tau0_prime_outside_approx);
  out["log_K"] = Num(q.log_K);
  out["bound_limit"] = Num(q.bound_limit);
  out["bound_sup"] = Num(q.bound_sup);
}

void WriteSelection(nlohmann::json& b, const BmsbSelection& s) {
  WriteCertificate(b, s.certificate);
  b["target"] = ToString(s.target);
  b["target_value"] = Num(s.target_value);
  b["requested_target"] = ToString(s.requested);
  b["target_fallback"] = s.fallback_note.empty() ? nlohmann::json() : nlohmann::json(s.fallback_note);
  b["target_tau"] = Num(s.target_tau);
  b["epsilon"] = Num(s.epsilon);
  nlohmann::json per_k = nlohmann::json::array();
  for (const auto& row : s.search.per_k) {
    per_k.push_back({{"k", row.k},
                     {"gamma_x", Num(row.gamma_x)},
                     {"gamma_u", Num(row.gamma_u)},
                     {"p", Num(row.p)},
                     {"target_value", Num(row.target_value)}});
  }
  b["search"] = {{"evaluations", s.search.evaluations},
                 {"finite_evaluations", s.search.finite_evaluations},
                 {"per_k", per_k}};
}

}  // namespace

nlohmann::json ToJson(const Quantities& q, const Problem& problem) {
  nlohmann::json j;
  j["name"] = problem.name;
  j["n"] = q.n;
  j["m"] = q.m;
  j["kappa"] = q.kappa;
  j["delta"] = problem.delta;
  auto& Q = j["quantities"];
  Q["norm_A"] = Num(q.norm_A);
  Q["spectral_radius_A"] = Num(q.spectral_radius_A);
  Q["rank_R"] = q.rank_R;
  Q["rank_tolerance"] = Num(q.rank_tolerance);
  Q["controllability_index"] = q.controllability_index;
  Q["norm_R"] = Num(q.norm_R);
  Q["norm_R_pinv"] = Num(q.norm_R_pinv);
  Q["sigma_min_RRt"] = Num(q.sigma_min_RRt);
  Q["sigma_min_g"] = Num(q.sigma_min_g);
  Q["q3"] = Num(q.q3);
  Q["q4"] = Num(q.q4);
  Q["q1"] = Num(q.q1);
  Q["m_q"] = Num(q.m_q);
  Q["M_q"] = Num(q.M_q);
  Q["M_Wbar"] = Num(q.M_Wbar);
  Q["M_Vbar"] = Num(q.M_Vbar);
  Q["M_Wbar_method"] = q.M_Wbar_method;
  Q["M_Vbar_method"] = q.M_Vbar_method;
  Q["M_Wbar_error"] = Num(q.M_Wbar_error);
  Q["M_Vbar_error"] = Num(q.M_Vbar_error);
  Q["tr_Sigma_V"] = Num(q.tr_Sigma_V);
  Q["tr_Sigma_W"] = Num(q.tr_Sigma_W);
  Q["subgaussian_proxy"] = Num(q.subgaussian_proxy);
  Q["assumption3_margin"] = Num(q.assumption3_margin);
  Q["epsilon"] = Num(q.epsilon);
  Q["epsilon_defaulted"] = q.epsilon_defaulted;
  Q["epsilon_max"] = Num(q.epsilon_max);
  Q["lambda"] = Num(q.lambda);
  Q["beta"] = Num(q.beta);
  Q["N3"] = Num(q.N3);
  Q["log_N3"] = Num(q.log_N3);
  WriteDownstream(Q, q);
  Q["L1"] = Num(q.L1);
  Q["L2"] = Num(q.L2);
  Q["N1"] = Num(q.N1);
  Q["log_N2"] = Num(q.log_N2);
  Q["lemma_bound_time_stable_holds"] =
      q.lemma_bound_time_stable_holds ? nlohmann::json(*q.lemma_bound_time_stable_holds)
                                      : nlohmann::json();
  Q["min_u_max_fixed_C"] = Num(q.min_u_max_fixed_C);
  Q["min_u_max_fixed_ratio"] = Num(q.min_u_max_fixed_ratio);
  Q["epsilon_min_sup_bound"] = Num(q.epsilon_min_sup_bound);
  auto& P = j["printed"];
  P["L1"] = Num(q.L1_printed);
  P["L2"] = Num(q.L2_printed);
  P["N1"] = Num(q.N1_printed);
  P["log_N2"] = Num(q.log_N2_printed);
  P["lemma_bound_time_stable_holds"] =
      q.lemma_bound_time_stable_printed_holds
          ? nlohmann::json(*q.lemma_bound_time_stable_printed_holds)
          : nlohmann::json();
  j["bmsb"] = nlohmann::json::object();
  j["bmsb"]["source"] = q.bmsb_source;
  if (q.bmsb_k) {
    j["bmsb"]["k"] = *q.bmsb_k;
    j["bmsb"]["p"] = Num(q.bmsb_p);
    j["bmsb"]["Gamma_sb"] = Matrix(*q.Gamma_sb);
  }
  if (q.bmsb_selection) WriteSelection(j["bmsb"], *q.bmsb_selection);
  if (q.bmsb_at_given) {
    auto& g = j["bmsb"]["at_given"];
    WriteCertificate(g, q.bmsb_at_given->certificate);
    g["exact_form"] = q.bmsb_at_given->exact_form;
    g["covers_given"] = q.bmsb_at_given->covers_given;
  }
  if (q.bmsb_certified && q.bmsb_certified->bmsb_selection) {
    const Quantities& a = *q.bmsb_certified;
    auto& c = j["bmsb"]["certified_alternative"];
    WriteSelection(c, *a.bmsb_selection);
    c["Gamma_sb"] = Matrix(*a.Gamma_sb);
    WriteDownstream(c, a);
  }
  if (!q.bmsb_certificate_refused.empty()) j["bmsb"]["certificate_refused"] = q.bmsb_certificate_refused;
  j["assumptions"] = nlohmann::json::array();
  for (const auto& a : q.assumptions) {
    j["assumptions"].push_back({{"id", a.id},
                                {"title", a.title},
                                {"holds", a.holds},
                                {"margin", Num(a.margin)},
                                {"detail", a.detail}});
  }
  j["theorem_applies"] = q.TheoremApplies();
  j["errata"] = nlohmann::json::array();
  for (const auto& e : q.errata) j["errata"].push_back(e.id);
  j["errata_detail"] = nlohmann::json::array();
  for (const auto& e : q.errata) j["errata_detail"].push_back({{"id", e.id}, {"summary", e.summary}});
  j["notes"] = q.notes;
  j["representation"] =
      "integers (T0, T0_half_delta, tau0_prime) are exact JSON integers (unsigned 64-bit); "
      "tau0_prime may exceed 2^53, so readers that parse JSON numbers as doubles should use "
      "tau0_prime_decimal (exact, a string); tau0_prime is null beyond 2^64-1, with "
      "tau0_prime_approx giving its value as a double";
  return j;
}

std::string ToTable(const Quantities& q, const Problem& problem) {
  std::string out;
  auto row = [&out](const std::string& name, const std::string& label, const std::string& value) {
    out += fmt::format("  {:<22} {:<42} {}\n", name, label, value);
  };
  out += fmt::format("boundcheck bounds: {} (n = {}, m = {}, kappa = {}, delta = {:g})\n\n",
                     problem.name, q.n, q.m, q.kappa, problem.delta);
  out += "Assumptions\n";
  for (const auto& a : q.assumptions) {
    out += fmt::format("  {:<24} {:<6} margin {:<12} {}\n", a.id, a.holds ? "holds" : "FAILS",
                       Fmt(a.margin), a.detail);
  }
  out += fmt::format("  theorem applies: {}\n\nConstants (errata applied)\n",
                     q.TheoremApplies() ? "yes" : "no");
  row("||R_*||", "assump:reachable", Fmt(q.norm_R));
  row("||R_*^+||", "assump:reachable", Fmt(q.norm_R_pinv));
  row("sigma_min(R R^T)", "def:q_3", Fmt(q.sigma_min_RRt));
  row("sigma_min(g)", "def:q_4", Fmt(q.sigma_min_g));
  row("q_3", "def:q_1 (lemma:control-error)", Fmt(q.q3));
  row("q_4", "def:q_1 (lemma:control-error)", Fmt(q.q4));
  row("q_1", "def:q_1", Fmt(q.q1));
  row("m_q", "def:m_q", Fmt(q.m_q));
  row("M_q", "def:M_q", Fmt(q.M_q));
  row("M_Wbar", "assump:large-sat-level (E1)", Fmt(q.M_Wbar));
  row("M_Vbar", "assump:large-sat-level", Fmt(q.M_Vbar));
  row("tr Sigma_V", "def:e", Fmt(q.tr_Sigma_V));
  row("tr Sigma_W", "def:e", Fmt(q.tr_Sigma_W));
  row("sub-Gaussian proxy", "def:e (E4)", Fmt(q.subgaussian_proxy));
  row("Assumption 3 margin", "assump:large-sat-level", Fmt(q.assumption3_margin));
  row("epsilon", q.epsilon_defaulted ? "theorem:stability-bound-all-epsilon (default)"
                                     : "theorem:stability-bound-all-epsilon",
      Fmt(q.epsilon));
  row("epsilon_max", "theorem:stability-bound-all-epsilon", Fmt(q.epsilon_max));
  row("lambda(eps)", "def:lambda", Fmt(q.lambda));
  row("beta(eps)", "def:beta", Fmt(q.beta));
  row("N3", "theorem:simplified-bound-v3", Fmt(q.N3));
  row("BMSB (k, p)", "assump:bmsb (" + q.bmsb_source + ")",
      q.bmsb_k ? fmt::format("k = {}, p = {}", *q.bmsb_k, Fmt(q.bmsb_p)) : "—");
  if (q.bmsb_selection) {
    const BmsbSelection& s = *q.bmsb_selection;
    row("BMSB gamma_x, gamma_u", "assump:bmsb (certified)",
        fmt::format("{}, {} (p <= p* <= {})", Fmt(s.certificate.gamma_x),
                    Fmt(s.certificate.gamma_u), Fmt(s.certificate.p_upper)));
    row("BMSB target", "bounds/bmsb_select.h",
        fmt::format("{} = {}", ToString(s.target), Fmt(s.target_value)));
  }
  row("T_0(delta)", "def:T_0", Fmt(q.T0));
  row("T_0(delta/2)", "def:T_0", Fmt(q.T0_half_delta));
  row("tau_0'(eps,delta/2)", "def:tau_0'",
      FmtCount(q.tau0_prime, q.tau0_prime_approx));
  if (q.tau0_prime_outside_eps) {
    row("tau_0'(m_q/2,delta/2)", "def:tau_0' (outside the theorem)",
        FmtCount(q.tau0_prime_outside, q.tau0_prime_outside_approx) +
            fmt::format(" at eps = m_q/2 = {}", Fmt(q.tau0_prime_outside_eps)));
  }
  row("ln K(eps,delta/2)", "theorem:stability-bound-all-epsilon (E6)", Fmt(q.log_K));
  row("bound at tau = 0", "eqn:cor-stability-bound-all-epsilon-main-bound", Fmt(q.bound_sup));
  row("bound limit", "ln(2/delta) + ln N3", Fmt(q.bound_limit));
  row("L1 / printed", "lemma:bound-time-stable (E5, F2, F3)",
      Fmt(q.L1) + " / " + Fmt(q.L1_printed));
  row("L2 / printed", "lemma:bound-time-stable (E5, F2, F3)",
      Fmt(q.L2) + " / " + Fmt(q.L2_printed));
  row("N1 / printed", "theorem:simplified-bound-v3", Fmt(q.N1) + " / " + Fmt(q.N1_printed));
  row("ln N2 / printed", "theorem:simplified-bound-v3",
      Fmt(q.log_N2) + " / " + Fmt(q.log_N2_printed));
  if (q.lemma_bound_time_stable_holds) {
    row("L2 + L1 ln(2/d) >= tau0'", "lemma:bound-time-stable",
        std::string(*q.lemma_bound_time_stable_holds ? "holds" : "FAILS") + " (printed: " +
            (*q.lemma_bound_time_stable_printed_holds ? "holds" : "FAILS") + ")");
  }
  if (q.bmsb_at_given || q.bmsb_certified || !q.bmsb_certificate_refused.empty()) {
    out += "\nBMSB certificate (assump:bmsb; the constants above are the given ones)\n";
    if (q.bmsb_at_given) {
      const BmsbCertificate& c = q.bmsb_at_given->certificate;
      row("at the given k, Gamma_sb", "docs/bmsb-certificate.md",
          fmt::format("p >= {} (k = {}, gamma_x = {}, gamma_u = {}{}): given p = {} {}", Fmt(c.p),
                      c.k, Fmt(c.gamma_x), Fmt(c.gamma_u),
                      q.bmsb_at_given->exact_form ? "" : ", dominating Gamma_sb", Fmt(q.bmsb_p),
                      q.bmsb_at_given->covers_given ? "PROVEN" : "NOT PROVEN"));
    }
    if (q.bmsb_certified && q.bmsb_certified->bmsb_selection) {
      const Quantities& a = *q.bmsb_certified;
      const BmsbSelection& s = *a.bmsb_selection;
      row("certified alternative", "assump:bmsb (certify = true)",
          fmt::format("k = {}, gamma_x = {}, gamma_u = {}, p = {} (minimises {})",
                      s.certificate.k, Fmt(s.certificate.gamma_x), Fmt(s.certificate.gamma_u),
                      Fmt(s.certificate.p), ToString(s.target)));
      row("  T_0(delta)", "def:T_0", Fmt(a.T0));
      row("  T_0(delta/2)", "def:T_0", Fmt(a.T0_half_delta));
      row("  tau_0'(eps,delta/2)", "def:tau_0'",
          FmtCount(a.tau0_prime, a.tau0_prime_approx));
      row("  ln K(eps,delta/2)", "theorem:stability-bound-all-epsilon (E6)", Fmt(a.log_K));
    }
    if (!q.bmsb_certificate_refused.empty()) row("refused", "bounds/bmsb.h", q.bmsb_certificate_refused);
  }
  out += "\nDesign queries\n";
  row("smallest u_max, C fixed", "assump:large-sat-level", Fmt(q.min_u_max_fixed_C));
  row("smallest u_max, C/u_max", "assump:large-sat-level",
      q.min_u_max_fixed_ratio ? Fmt(q.min_u_max_fixed_ratio) : q.min_u_max_fixed_ratio_note);
  row("eps minimising sup bound", "theorem:stability-bound-all-epsilon",
      Fmt(q.epsilon_min_sup_bound));
  out += "\nErrata applied: ";
  for (std::size_t i = 0; i < q.errata.size(); ++i) out += (i ? ", " : "") + q.errata[i].id;
  out += "\n";
  for (const auto& note : q.notes) out += "Note: " + note + "\n";
  return out;
}

}  // namespace boundcheck::bounds
