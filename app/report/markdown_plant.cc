// Sections "Plant and settings", "Assumptions", "Constants" and "BMSB
// certificate" of report.md (sections.h).
#include <fmt/format.h>

#include "app/report/format.h"
#include "app/report/sections.h"
#include "app/report/verdict.h"
#include "bounds/quantities_io.h"
#include "lib/linalg.h"
#include "lib/strings.h"

namespace boundcheck::report {

namespace {

// The constants table: every quantity of bounds::ToJson with its symbol and paper
// label, from the one descriptor table (bounds/quantities_io.h). The one place that
// renders it.
void RenderConstantsTable(const bounds::Quantities& q, MarkdownOut& out) {
  out.Line("| quantity | paper label | value |");
  out.Line("| --- | --- | --- |");
  for (const bounds::QuantityDescriptor& d : bounds::QuantityDescriptors()) {
    // Symbols hold '|' (M_W̄ = ln E e^{|W̄_τ|}): every cell through Cell (class 2 of
    // issue 26: that row had 5 cells under a 3-cell header, and GFM dropped its value).
    out.Line(fmt::format("| {} | {} | {} |", Cell(d.symbol), Cell(d.label),
                         Cell(JsonValueText(bounds::ToJson(d.value(q))))));
  }
}

}  // namespace

void RenderPlantAndSettings(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  const Problem& p = d.problem;
  const bounds::Quantities& q = d.quantities;
  out.Line("| item | value |");
  out.Line("| --- | --- |");
  out.Line(fmt::format("| n, m | {}, {} |", p.n(), p.m()));
  out.Line(fmt::format("| A | {} |", FormatMatrix(p.A)));
  out.Line(fmt::format("| B | {} |", FormatMatrix(p.B)));
  out.Line(
      fmt::format("| x_0 (\\|x_0\\| = {}) | {} |", FormatNumber(p.x0.norm()), FormatVector(p.x0)));
  std::string w_law = ToString(p.w_law);
  if (Describe(p.w_law).has_dof) w_law += fmt::format(" (dof {})", FormatNumber(p.w_dof));
  out.Line(
      fmt::format("| W_t (assump:disturbance) | {}, Σ_W = {} |", w_law, FormatMatrix(p.Sigma_W)));
  out.Line(fmt::format("| u_max, C, D = u_max − C | {}, {}, {} |", FormatNumber(p.u_max),
                       FormatNumber(p.C), FormatNumber(p.D())));
  out.Line(fmt::format("| κ | {}{} |", p.kappa,
                       p.kappa_given ? "" : " (defaulted: the controllability index)"));
  out.Line(fmt::format("| V_t (assump:exciting-noise) | {} of radius C |", ToString(p.v_law)));
  out.Line(fmt::format("| Ā_0, B̄_0 | {}, {} |", FormatMatrix(p.A0), FormatMatrix(p.B0)));
  if (q.bmsb_k && q.Gamma_sb && q.bmsb_p) {
    const std::string bmsb_ref = SectionRef(kBmsbSection);
    out.Line(fmt::format(
        "| BMSB (assump:bmsb) | k = {}, p = {}, Γ_sb = {} ({}) |", *q.bmsb_k,
        FormatNumber(*q.bmsb_p), FormatMatrix(*q.Gamma_sb),
        Cell(q.bmsb_source != bounds::BmsbSource::kGiven
                 ? std::string(ToString(q.bmsb_source)) + ", " + bmsb_ref
                 : (q.bmsb_at_given && q.bmsb_at_given->covers_given
                        ? "given in the plant file; proven by the certificate, " + bmsb_ref
                        : "given in the plant file, not proven; the certificate: " + bmsb_ref))));
  } else {
    out.Line(fmt::format("| BMSB (assump:bmsb) | {} |", Cell(ToString(q.bmsb_source))));
  }
  out.Line(fmt::format("| δ, ε | {}, {}{} |", FormatNumber(p.delta), Opt(q.epsilon),
                       q.epsilon_defaulted ? " (defaulted: ε_max / 2)" : ""));
  const EstimProfile defaults;
  if (p.estim_profile.c_err != defaults.c_err || p.estim_profile.c_T != defaults.c_T ||
      p.estim_profile.c_p != defaults.c_p) {
    out.Line(
        fmt::format("| constants of prop:estim-bound | c_err = {}, c_T = {}, c_p = {} (not the "
                    "printed 90, 10, 10) |",
                    FormatNumber(p.estim_profile.c_err), FormatNumber(p.estim_profile.c_T),
                    FormatNumber(p.estim_profile.c_p)));
  }
  out.Line();
  out.Line("| setting | value |");
  out.Line("| --- | --- |");
  out.Line(fmt::format("| simulation | {}, {} trials, horizon T = {} (τ ≤ {}), seed {} |",
                       ModeName(d), p.simulation.trials, p.simulation.horizon,
                       p.simulation.horizon / p.kappa, p.simulation.seed));
  if (d.checks) {
    out.Line(fmt::format(
        "| checks | {} (size scale {}, α = {}) |",
        d.options.claims.empty() ? "every registered check"
                                 : Cell(MarkdownText(Join(d.options.claims, ", "))),
        FormatNumber(d.options.scale), FormatNumber(d.options.alpha)));
  } else {
    out.Line(fmt::format("| checks | none: {} |", Cell(d.checks_skipped)));
  }
  if (!d.options.perturb.empty()) {
    out.Line(fmt::format("| negative controls (--perturb) | {} |",
                         Cell(MarkdownText(Join(d.options.perturb, ", ")))));
  }
  out.Line();
}

void RenderAssumptions(const SectionInput& in, MarkdownOut& out) {
  const Problem& p = in.data.problem;
  const bounds::Quantities& q = in.data.quantities;
  out.Line(
      fmt::format("The theorem (theorem:simplified-bound-v3, theorem:stability-bound-all-epsilon) "
                  "**{}** to this plant.",
                  q.TheoremApplies() ? "applies" : "does not apply"));
  out.Line();
  out.Line("| assumption | what | status | margin | the numbers behind it |");
  out.Line("| --- | --- | --- | --- | --- |");
  for (const auto& a : q.assumptions) {
    out.Line(fmt::format("| {} | {} | {} | {} | {} |", Cell(a.id), Cell(a.title),
                         a.holds ? "holds" : "**FAILS**", Opt(a.margin), Cell(a.detail)));
  }
  out.Line();
  const auto failing = bounds::FailingEvaluated(q, bounds::kTheoremResult);
  if (!failing.empty()) {
    for (const auto* a : failing) {
      out.Line(fmt::format("- **{} fails**{}. What would satisfy it: {}", a->id,
                           a->margin ? " (margin " + FormatNumber(*a->margin) + ")" : "",
                           bounds::FindAssumptionRow(a->id)->Remedy(q, p, FormatNumber)));
    }
    out.Line();
    out.Line(
        "The bound curves below are then undefined or outside the theorem; the simulation "
        "and the checks still run and report what happened (a violation there is not a "
        "counterexample to the paper: checks say NOT-APPLICABLE).");
    out.Line();
  }
  if (const auto* a3 = FindAssumption(q, "assump:large-sat-level"); a3 && a3->holds) {
    out.Line(fmt::format(
        "assump:large-sat-level holds with margin {} (D/‖R_*^†‖ = {} > M_V̄ + M_W̄ = {}).",
        Opt(a3->margin), FormatNumber(p.D() / q.norm_R_pinv), FormatNumber(q.M_Vbar + q.M_Wbar)));
    out.Line();
  }
}

void RenderConstants(const SectionInput& in, MarkdownOut& out) {
  const bounds::Quantities& q = in.data.quantities;
  out.Line(
      "Every quantity of `boundcheck bounds --json` (errata applied; \"—\" = undefined for this "
      "plant, see the notes).");
  out.Line();
  RenderConstantsTable(q, out);
  out.Line();
  out.Line(fmt::format("The printed (uncorrected) forms of L_1, L_2, N_1 and ln N_2: {}.",
                       SectionLink(kFindingsSection)));
  out.Line();
  if (!q.notes.empty()) {
    out.Line("Notes:");
    out.Line();
    for (const std::string& n : q.notes) out.Line("- " + n);
    out.Line();
  }
}

// For a plant that certifies itself (certify = true), the certificate in use;
// for hand-given constants, what boundcheck can prove beside them: the
// certificate at the given (k, Gamma_sb) and the certified alternative with the
// T_0, tau_0' that follow from it (docs/bmsb-certificate.md).
void RenderBmsbCertificate(const SectionInput& in, MarkdownOut& out) {
  const bounds::Quantities& q = in.data.quantities;
  const std::string checks_ref = SectionRef(kChecksSection);
  const bounds::Quantities* used = q.bmsb_selection ? &q : q.bmsb_certified.get();
  if (used == nullptr || !used->bmsb_selection) {
    out.Line(q.bmsb_certificate_refused.empty()
                 ? "No certificate: the plant gives no BMSB constants and does not ask for one."
                 : "No certificate for this plant: " + Cell(q.bmsb_certificate_refused) + ".");
    out.Line("");
    return;
  }
  const bounds::BmsbSelection& s = *used->bmsb_selection;
  const bounds::BmsbCertificate& c = s.certificate;
  if (q.bmsb_source == bounds::BmsbSource::kCertified) {
    out.Line(
        "The constants the plant uses are **certified** (`[bmsb] certify = true`): p is a "
        "rigorous lower bound of the infimum over directions ζ of the block small-ball "
        "probability of Z_t (docs/bmsb-certificate.md).");
  } else {
    out.Line(
        "The constants the plant uses are **given by hand** (not used below for anything but "
        "the comparison). boundcheck proves what it can for this plant with the certificate "
        "(docs/bmsb-certificate.md): first at the given (k, Γ_sb), then with (k, γ_x, γ_u) "
        "chosen by the certificate itself (the certified alternative, what `[bmsb] certify = "
        "true` would use).");
    out.Line("");
    if (q.bmsb_at_given) {
      const bounds::BmsbCertificate& g = q.bmsb_at_given->certificate;
      out.Line(fmt::format(
          "- At the given k = {} and {}: certified p ≥ {}; the given p = {} is **{}**.", g.k,
          q.bmsb_at_given->exact_form
              ? fmt::format("Γ_sb = diag({}² I_n, {}² I_m)", FormatNumber(g.gamma_x),
                            FormatNumber(g.gamma_u))
              : fmt::format("Γ_sb' = {} I ≥ Γ_sb (the given Γ_sb is not of the form diag(γ_x² I_n, "
                            "γ_u² I_m); a certificate for Γ_sb' holds for Γ_sb)",
                            FormatNumber(g.gamma_x * g.gamma_x)),
          FormatNumber(g.p), FormatNumber(*q.bmsb_p),
          q.bmsb_at_given->covers_given ? "proven" : "not proven by the certificate"));
      if (!q.bmsb_at_given->covers_given) {
        out.Line(
            "  (The certificate is a sufficient condition: a p above it is not refuted by it; "
            "the empirical check assump:bmsb in " +
            checks_ref + " tests the given constants.)");
      }
    }
  }
  out.Line("");
  out.Line("| certificate input / result | value |");
  out.Line("| --- | --- |");
  out.Line(fmt::format("| λ_min(Σ_W) (Gaussian W) | {} |", FormatNumber(c.lambda_min_Sigma_W)));
  out.Line(fmt::format("| V: uniform on the ball of radius C in R^m | C = {}, m = {} |",
                       FormatNumber(c.C), c.m));
  out.Line(fmt::format("| D = u_max − C, κ | {}, {} |", FormatNumber(c.D), c.kappa));
  out.Line(fmt::format("| form | shift factor f = {}, later terms with + b D: n_b = {} of k − 1 |",
                       FormatNumber(c.shift_factor), c.block_starts));
  out.Line(fmt::format("| k, γ_x, γ_u | {}, {}, {} |", c.k, FormatNumber(c.gamma_x),
                       FormatNumber(c.gamma_u)));
  out.Line(fmt::format("| Γ_sb = diag(γ_x² I_n, γ_u² I_m) | {} |", FormatMatrix(*used->Gamma_sb)));
  out.Line(fmt::format("| certified p ≤ p* ≤ p_upper | {} ≤ p* ≤ {} |", FormatNumber(c.p),
                       FormatNumber(c.p_upper)));
  out.Line(fmt::format("| minimising cell of b = \\|ζ_u\\| | [{}, {}] ({} cells, {}) |",
                       FormatNumber(c.b_lo), FormatNumber(c.b_hi), c.cells,
                       c.converged ? "converged" : "NOT converged: p still valid"));
  out.Line(fmt::format("| error given away in that cell (quadrature, rounding) | {} |",
                       FormatNumber(c.error_accounted)));
  out.Line(fmt::format(
      "| optimisation (NLopt, bounds/bmsb_select.h) | minimise {} = {}{}; {} certificates "
      "evaluated |",
      ToString(s.target), FormatNumber(s.target_value),
      s.fallback_note.empty() ? "" : " (" + Cell(s.fallback_note) + ")", s.search.evaluations));
  out.Line("");
  out.Line("Best candidate for each k (the search):");
  out.Line("");
  out.Line(fmt::format("| k | γ_x | γ_u | p | {} |", Cell(ToString(s.target))));
  out.Line("| --- | --- | --- | --- | --- |");
  for (const auto& row : s.search.per_k) {
    out.Line(fmt::format("| {}{} | {} | {} | {} | {} |", row.k, row.k == c.k ? " (chosen)" : "",
                         FormatNumber(row.gamma_x), FormatNumber(row.gamma_u), FormatNumber(row.p),
                         FormatNumber(row.target_value)));
  }
  out.Line("");
  if (q.bmsb_source == bounds::BmsbSource::kGiven) {
    const bounds::Quantities& a = *used;
    out.Line("What follows from each set of constants (everything else equal):");
    out.Line("");
    out.Line("| quantity | given constants (used in this report) | certified alternative |");
    out.Line("| --- | --- | --- |");
    out.Line(fmt::format("| k, p | {}, {} | {}, {} |", *q.bmsb_k, FormatNumber(*q.bmsb_p),
                         *a.bmsb_k, FormatNumber(*a.bmsb_p)));
    out.Line(fmt::format("| λ_min(Γ_sb) | {} | {} |",
                         FormatNumber(SymmetricEigenvalues(*q.Gamma_sb)(0)),
                         FormatNumber(SymmetricEigenvalues(*a.Gamma_sb)(0))));
    out.Line(fmt::format("| proven by boundcheck | {} | yes |",
                         q.bmsb_at_given ? (q.bmsb_at_given->covers_given ? "yes" : "no") : "no"));
    out.Line(fmt::format("| T_0(δ, x_0) (def:T_0) | {} | {} |", Opt(q.T0), Opt(a.T0)));
    out.Line(fmt::format("| T_0(δ/2, x_0) (def:T_0) | {} | {} |", Opt(q.T0_half_delta),
                         Opt(a.T0_half_delta)));
    out.Line(fmt::format("| τ_0'(ε, δ/2, x_0) (def:tau_0') | {} | {} |", Tau0Text(q), Tau0Text(a)));
    out.Line(fmt::format("| ln K(ε, δ/2, x_0) (theorem:stability-bound-all-epsilon) | {} | {} |",
                         Opt(q.log_K), Opt(a.log_K)));
    out.Line(
        fmt::format("| bound at τ = 0 (eqn:cor-stability-bound-all-epsilon-main-bound) | {} | {} |",
                    Opt(q.bound_sup), Opt(a.bound_sup)));
    out.Line("");
    out.Line("The empirical check of the certified alternative is `assump:bmsb/certificate` in " +
             checks_ref + ".");
  } else {
    out.Line(fmt::format(
        "What follows from it: T_0(δ, x_0) = {}, T_0(δ/2, x_0) = {}, τ_0'(ε, δ/2, x_0) = {} "
        "({}). The empirical check of the certificate is `assump:bmsb` in {}.",
        Opt(q.T0), Opt(q.T0_half_delta), Tau0Text(q), SectionRef(kConstantsSection), checks_ref));
  }
  out.Line("");
}
}  // namespace boundcheck::report
