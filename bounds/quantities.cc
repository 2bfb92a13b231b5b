#include "bounds/quantities.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "bounds/design_queries.h"
#include "bounds/drift.h"
#include "bounds/estim_bound_all_time.h"
#include "bounds/noise_constants.h"
#include "bounds/perturbation.h"
#include "bounds/reachability.h"
#include "bounds/stability.h"
#include "lib/enum_names.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"

namespace boundcheck::bounds {
namespace {

// Why the design queries are absent when QuantitiesOptions::design_queries is false.
constexpr std::string_view kDesignQueriesNotAsked =
    "not asked for (QuantitiesOptions::design_queries; `boundcheck bounds --design`)";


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

namespace {
constexpr auto kBmsbSourceNames = MakeEnumNames<BmsbSource>(
    {{BmsbSource::kNotEvaluated, ""}, {BmsbSource::kGiven, "given"},
     {BmsbSource::kCertified, "certified"}, {BmsbSource::kAbsent, "absent"}});
}  // namespace

const char* ToString(BmsbSource source) { return kBmsbSourceNames.Name(source); }

std::optional<BmsbSource> BmsbSourceFromString(std::string_view name) {
  return kBmsbSourceNames.Find(name);
}

bool Quantities::TheoremApplies() const { return FailingEvaluated(*this, kTheoremResult).empty(); }

namespace {

void ComputeBmsbAndDownstream(const Problem& problem, const QuantitiesOptions& options,
                              const Quantities* plant_part, Quantities& q);

// The note ComputeBmsbAndDownstream leaves when the certificate search finds nothing.
constexpr const char* kNoUsableCertificate = "BMSB certificate: none usable: ";

// Who to blame for an epsilon the theorem cannot use, in the shape of the plant reader
// for a plant file ("plant.toml: key 'bound.epsilon' is ...") and of lib/require.h for a
// Problem built in code ("ComputeQuantities: problem.epsilon is ..."). Without the key
// the default is to blame, not a key the file does not have (issue 26, class 10).
struct EpsilonSource {
  std::string where, what;
};
EpsilonSource EpsilonSourceOf(const Problem& problem, bool defaulted) {
  const bool from_file = !problem.source_path.empty();
  EpsilonSource s;
  s.where = from_file ? problem.source_path : std::string("ComputeQuantities");
  if (defaulted) {
    s.what = from_file ? "the default epsilon = epsilon_max / 2 (the file has no bound.epsilon)"
                       : "the default epsilon = epsilon_max / 2 (problem.epsilon is not set)";
  } else {
    s.what = from_file ? "key 'bound.epsilon'" : "problem.epsilon";
  }
  return s;
}

// QuantitiesOptions::on_phase, when set.
void Phase(const QuantitiesOptions& options, int phase, std::string_view what) {
  if (options.on_phase) options.on_phase(phase, what);
}

// Hand-given BMSB constants: the certificate at the given (k, Gamma_sb) and the
// certified alternative (quantities.h, bmsb_at_given / bmsb_certified). `plant_part`:
// q as it was before the BMSB constants, which the alternative shares (it differs
// from `problem` only in [bmsb] certify).
void CertifyGivenBmsb(const Problem& problem, const QuantitiesOptions& options,
                      const Quantities* plant_part, Quantities& q) {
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
  if (plant_part == nullptr) return;
  if (!options.certified_alternative) {
    q.not_computed.push_back("certified_alternative");
    return;
  }

  Problem alternative = problem;
  alternative.bmsb.certify = true;
  try {
    // What ComputeQuantities(alternative) computes, without recomputing the plant part
    // (reachability, perturbation, noise constants, design queries): the same numbers.
    // The design queries as asked for q (the JSON of the alternative has none of them).
    Quantities alt = *plant_part;
    ComputeBmsbAndDownstream(alternative, {.design_queries = options.design_queries}, nullptr,
                             alt);
    if (!alt.bmsb_p) {  // the search found no usable certificate (its note says why)
      q.bmsb_certificate_refused = "no certified alternative";
      for (const std::string& note : alt.notes) {
        if (note.rfind(kNoUsableCertificate, 0) == 0) q.bmsb_certificate_refused += ": " + note;
      }
      return;
    }
    q.bmsb_certified = std::make_shared<const Quantities>(std::move(alt));
  } catch (const NumericalError& e) {
    q.bmsb_certificate_refused = std::string("no certified alternative: ") + e.what();
  }
}

}  // namespace

namespace {

// The plant-file keys each part of ComputeQuantities reads (the parts of
// QuantitiesOptions::on_phase, 1-based): a numerical failure inside a part names them.
constexpr const char* kPhaseKeys[kQuantityPhases + 1] = {
    "'plant.A', 'plant.B', 'controller.kappa'",
    "'plant.A', 'plant.B', 'controller.kappa'",
    "'plant.A', 'plant.B', 'controller.kappa'",
    "'plant.A', 'plant.B', 'controller.kappa', 'controller.excitation', 'disturbance.covariance'",
    "'controller.u_max', 'controller.excitation', 'plant.A', 'plant.B', 'disturbance.covariance'",
    "'plant.A', 'plant.B', 'plant.x0', 'controller.u_max', 'controller.excitation', "
    "'disturbance.covariance', 'bound.delta', 'bound.epsilon', [bmsb]",
    "'plant.A', 'plant.B', 'plant.x0', 'controller.u_max', 'controller.excitation', "
    "'disturbance.covariance', 'bound.delta', 'bound.epsilon', [bound.constants]"};

Quantities ComputeQuantitiesParts(const Problem& problem, const QuantitiesOptions& options);

}  // namespace

Quantities ComputeQuantities(const Problem& problem, const QuantitiesOptions& options) {
  int phase = 0;
  std::string what;
  QuantitiesOptions tracked = options;
  tracked.on_phase = [&](int p, std::string_view w) {
    phase = p;
    what = w;
    if (options.on_phase) options.on_phase(p, w);
  };
  try {
    return ComputeQuantitiesParts(problem, tracked);
  } catch (const NumericalError& e) {
    // In the parser's shape (the command prefixes the plant file): the keys involved,
    // what could not be computed, and why.
    throw NumericalError(
        fmt::format("keys {}: {} could not be computed: {}. Values this far from the unit "
                    "scale are outside what boundcheck computes (docs/plant-file.md, "
                    "\"Admissible ranges\")",
                    kPhaseKeys[phase], phase == 0 ? std::string("the quantities") : what,
                    e.what()),
        e.best_value());
  }
}

namespace {

Quantities ComputeQuantitiesParts(const Problem& problem, const QuantitiesOptions& options) {
  Quantities q;
  AddErrata(q);
  q.n = problem.n();
  q.m = problem.m();
  q.kappa = problem.kappa;
  const double D = problem.D();

  // --- Reachability (assump:reachable) -------------------------------------
  Phase(options, 1, "reachability (R_κ, its SVD)");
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

  // The rows of bounds/assumptions.h, in its order.
  q.assumptions.push_back(RowStatus(
      "assump:disturbance", problem.w_law == DisturbanceLaw::kGaussian, std::nullopt,
      problem.w_law == DisturbanceLaw::kGaussian
          ? "Gaussian W: sub-Gaussian with variance proxy λ_max(Σ_W)"
          : fmt::format("{} W is not sub-Gaussian: outside the theorem", ToString(problem.w_law))));
  q.assumptions.push_back(RowStatus(
      "assump:reachable/norm", NormAtMostOne(r.norm_A), 1.0 - r.norm_A,
      fmt::format("‖A‖ = {:.6g}, ρ(A) = {:.6g}", r.norm_A, r.spectral_radius_A)));
  q.assumptions.push_back(RowStatus(
      "assump:reachable/rank", r.reachable, std::sqrt(std::max(0.0, r.sigma_min_RRt)),
      fmt::format("rank R_κ = {} (n = {}, SVD tolerance {:.3g}), σ_min(R_κ) = {:.6g}, "
                  "controllability index {}",
                  r.rank, q.n, r.rank_tolerance, std::sqrt(std::max(0.0, r.sigma_min_RRt)),
                  r.controllability_index)));
  q.assumptions.push_back(
      RowStatus("assump:exciting-noise", true, 0.0,
                fmt::format("{} V of radius C = {:.6g}: sup |V| = C (margin 0 by construction)",
                            ToString(problem.v_law), problem.C)));
  q.assumptions.push_back(RowStatus("F5:nonsingular-A", !r.A_singular, SigmaMin(problem.A),
                                    fmt::format("σ_min(A) = {:.6g}, σ_min(g(A,B)) = {:.6g}",
                                                SigmaMin(problem.A), r.sigma_min_g)));
  if (!r.reachable) {
    q.notes.push_back("(A, B) is not κ-step reachable: no further quantity is defined");
    return q;
  }

  // --- Perturbation (lemma:control-error) ----------------------------------
  Phase(options, 2, "perturbation constants (q-functions, m_q, M_q)");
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
  Phase(options, 3, "noise constants (M_W̄, M_V̄)");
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

  // --- Assumption 4 of the paper = assump:large-sat-level ----------------------
  Phase(options, 4, "assump:large-sat-level and the smallest admissible u_max");
  q.assumption3_margin = D / r.norm_R_pinv - nc.M_Vbar - nc.M_Wbar;
  const bool large_sat = q.assumption3_margin > 0.0;
  q.min_u_max_fixed_C = SmallestUmaxAtFixedC(problem.C, r.norm_R_pinv, nc.M_Vbar, nc.M_Wbar);
  UmaxAtFixedRatio rq;
  if (options.design_queries) {
    rq = SmallestUmaxAtFixedRatio(r.R, problem.m(), problem.C / problem.u_max, r.norm_R_pinv,
                                  nc.M_Wbar);
    if (!rq.converged) q.notes.push_back("design query (C/u_max fixed): " + rq.note);
  } else {
    rq.note = std::string(kDesignQueriesNotAsked);
    q.not_computed.push_back("design_queries");
    q.notes.push_back(
        "design queries min_u_max_fixed_ratio and epsilon_min_sup_bound not computed: " +
        std::string(kDesignQueriesNotAsked));
  }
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
    q.assumptions.push_back(RowStatus("assump:large-sat-level", large_sat,
                                      std::isfinite(q.assumption3_margin)
                                          ? std::optional<double>(q.assumption3_margin)
                                          : std::nullopt,
                                      detail));
  }

  const Quantities plant_part = q;
  ComputeBmsbAndDownstream(problem, options, &plant_part, q);
  return q;
}

// assump:bmsb from the BMSB certificate search ([bmsb] certify = true): the constants
// chosen, or the failing row when no candidate has a finite target.
void AddCertifiedBmsb(const Problem& problem, Quantities& q) {
  const bool large_sat = q.assumption3_margin > 0.0;
  BmsbPlantOf(problem);  // refuses W not Gaussian / V not uniform on a ball (InputError)
  BmsbTargetContext ctx;
  // Gaussian W: sigma2 = lambda_max(Sigma_W) (E4).
  ctx.base = EstimationInputsBase(problem, *q.subgaussian_proxy, q.tr_Sigma_V, q.tr_Sigma_W);
  ctx.delta = problem.delta;
  ctx.kappa = problem.kappa;
  if (q.M_q && q.m_q && large_sat) {
    // The eps ComputeDownstream uses: [bound] epsilon, or half of
    // EpsilonMax, which does not depend on the BMSB constants.
    const DriftInputs drift = *DriftInputsOf(problem, q);
    const double eps_max = EpsilonMax(drift);
    const double eps = problem.epsilon.value_or(0.5 * eps_max);
    if (eps > 0.0 && eps < eps_max) {
      ctx.drift = drift;
      ctx.epsilon = eps;
    }
  }
  BmsbSelection sel;
  bool certified = true;
  try {
    sel = SelectBmsb(problem, ctx);
  } catch (const NumericalError& e) {
    certified = false;
    // No candidate had a finite target: every certified p gives a T_0 (or the target
    // asked for) beyond what is representable, e.g. an excitation C far below the
    // noise or a u_max far above it. A result, not a failure: assump:bmsb is not
    // certified, so e, T_0 and the bound are undefined and the theorem does not apply.
    q.bmsb_source = BmsbSource::kCertified;
    q.assumptions.push_back(RowStatus(
        "assump:bmsb", false, std::nullopt,
        fmt::format("NOT certified: no (k, Γ_sb, p) of the certificate search gives a finite "
                    "{} ({}); the keys it depends on: {}",
                    ToString(problem.bmsb.target), e.what(), kPhaseKeys[5])));
    q.notes.push_back(std::string(kNoUsableCertificate) + e.what());
  }
  if (certified) {
    const BmsbCertificate& c = sel.certificate;
    q.bmsb_k = c.k;
    q.Gamma_sb = c.GammaSb(q.n);
    q.bmsb_p = c.p;
    q.bmsb_source = BmsbSource::kCertified;
    q.assumptions.push_back(RowStatus(
        "assump:bmsb", true, std::nullopt,
        fmt::format("certified (k = {}, gamma_x = {:.6g}, gamma_u = {:.6g}, p = {:.6g}); "
                    "Γ_sb = diag(gamma_x² I_n, gamma_u² I_m), p ≤ p* ≤ {:.6g}, chosen to "
                    "minimise {} = {:.6g}",
                    c.k, c.gamma_x, c.gamma_u, c.p, c.p_upper, ToString(sel.target),
                    sel.target_value)));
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
  }
}

// assump:bmsb from constants given by hand, with what the certificate proves of them
// (CertifyGivenBmsb).
void AddGivenBmsb(const Problem& problem, const QuantitiesOptions& options,
                  const Quantities* plant_part, Quantities& q) {
  q.bmsb_k = *problem.bmsb.k;
  q.Gamma_sb = *problem.bmsb.Gamma_sb;
  q.bmsb_p = *problem.bmsb.p;
  q.bmsb_source = BmsbSource::kGiven;
  CertifyGivenBmsb(problem, options, plant_part, q);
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
  q.assumptions.push_back(RowStatus(
      "assump:bmsb", true, std::nullopt,
      fmt::format("given by the user (k = {}, p = {:.6g}, λ_min(Γ_sb) = {:.6g}); {}", *q.bmsb_k,
                  *q.bmsb_p, SymmetricEigenvalues(*q.Gamma_sb)(0), proof)));
}

// Drift (lemma:stability-deterministic-param), estimation (prop:estim-bound-all-time) and
// stability (theorem:stability-bound-all-epsilon, theorem:simplified-bound-v3) from the
// BMSB constants q holds.
void ComputeDownstream(const Problem& problem, const QuantitiesOptions& options, Quantities& q) {
  const bool large_sat = q.assumption3_margin > 0.0;
  // --- Drift -------------------------------------------------------------------
  Phase(options, 6, "drift and estimation constants (λ(ε), β(ε), T_0, τ_0', K, N_1..N_3)");
  if (!q.M_q) return;
  const DriftInputs drift = *DriftInputsOf(problem, q);
  if (large_sat) {
    q.epsilon_max = EpsilonMax(drift);
    q.epsilon_defaulted = !problem.epsilon.has_value();
    q.epsilon = problem.epsilon.value_or(0.5 * *q.epsilon_max);
    const EpsilonSource eps_source = EpsilonSourceOf(problem, q.epsilon_defaulted);
    if (*q.epsilon >= *q.epsilon_max) {
      RejectArgument(eps_source.where, eps_source.what, fmt::format("{:.6g}", *q.epsilon),
                     fmt::format("< epsilon_max = {:.6g}", *q.epsilon_max),
                     "theorem:stability-bound-all-epsilon");
    }
    q.lambda = Lambda(drift, *q.epsilon);
    // Just below epsilon_max, lambda(epsilon) = exp(ln lambda) rounds to 1 and
    // every later use of ln lambda (the Theorem 2 bound, tau_0') is 0: refuse
    // here, so that what `bounds` accepts `certify` can compute.
    if (!(*q.lambda < 1.0)) {
      RejectArgument(eps_source.where, eps_source.what, fmt::format("{:.17g}", *q.epsilon),
                     fmt::format("< epsilon_max = {:.17g} by enough that lambda(epsilon) < 1 in "
                                 "double precision",
                                 *q.epsilon_max),
                     fmt::format("here lambda = {:.17g}; theorem:stability-bound-all-epsilon",
                                 *q.lambda));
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
  if (!q.bmsb_p || !q.subgaussian_proxy) {
    if (!q.subgaussian_proxy) q.notes.push_back("e, T_0 undefined: W has no sub-Gaussian proxy");
    return;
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
  if (!q.epsilon) return;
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
  if (options.design_queries) {
    q.epsilon_min_sup_bound = EpsilonMinimisingSupBound(problem.delta, problem.kappa, drift, est);
  }
}

// Everything from the BMSB constants on, into q holding the plant part (everything
// above); plant_part: a copy of that (the certified alternative starts from it).
void ComputeBmsbAndDownstream(const Problem& problem, const QuantitiesOptions& options,
                              const Quantities* plant_part, Quantities& q) {
  // --- BMSB constants (assump:bmsb) -------------------------------------------
  Phase(options, 5,
        problem.bmsb.certify || options.certified_alternative
            ? "BMSB constants (assump:bmsb: the certificate search)"
            : "BMSB constants (assump:bmsb)");
  // certify = true wins over constants given in the same [bmsb] table
  // (docs/bmsb-certificate.md, "Wiring into the product").
  if (problem.bmsb.certify) {
    AddCertifiedBmsb(problem, q);
  } else if (problem.bmsb.given()) {
    AddGivenBmsb(problem, options, plant_part, q);
  } else {
    q.bmsb_source = BmsbSource::kAbsent;
    q.assumptions.push_back(
        RowStatus("assump:bmsb", false, std::nullopt, "no BMSB constants given"));
  }
  ComputeDownstream(problem, options, q);
}

}  // namespace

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

std::optional<DriftInputs> DriftInputsOf(const Problem& problem, const Quantities& q) {
  if (!q.M_q || !q.m_q) return std::nullopt;
  DriftInputs in;
  in.norm_R = q.norm_R;
  in.norm_R_pinv = q.norm_R_pinv;
  in.M_q = *q.M_q;
  in.m_q = *q.m_q;
  in.D = problem.D();
  in.M_Vbar = q.M_Vbar;
  in.M_Wbar = q.M_Wbar;
  return in;
}

std::optional<double> TheoremBoundAt(const Quantities& q, double delta, double tau) {
  if (!q.log_K || !q.lambda || !q.log_N3) return std::nullopt;
  return LogTheoremBoundFromParts(tau, std::log(2.0 / delta), *q.log_K, std::log(*q.lambda),
                                  *q.log_N3);
}

}  // namespace boundcheck::bounds
