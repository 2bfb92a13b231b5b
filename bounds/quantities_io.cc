#include "bounds/quantities_io.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/json_output.h"

namespace boundcheck::bounds {
namespace {

QuantityValue Real(double v) { return v; }
QuantityValue Real(const std::optional<double>& v) {
  return v ? QuantityValue(*v) : QuantityValue();
}
QuantityValue Count(const std::optional<std::uint64_t>& v) {
  return v ? QuantityValue(*v) : QuantityValue();
}
QuantityValue Integer(int v) { return static_cast<std::int64_t>(v); }
QuantityValue Flag(bool v) { return v; }
QuantityValue Flag(const std::optional<bool>& v) { return v ? QuantityValue(*v) : QuantityValue(); }
QuantityValue Text(const std::string& v) { return v; }

using F = QuantityFormat;
using G = QuantityGroup;

// Why a value is undefined (QuantityDescriptor::when_null), shared by several rows.
constexpr std::string_view kNoPerturbation =
    "(A, B) not κ-step reachable, or A singular (F5): lemma:control-error gives no constants";
constexpr std::string_view kNoEpsilon =
    "assump:large-sat-level fails or M_q is undefined: the theorem's ε does not exist";
constexpr std::string_view kNoEstimation =
    "no BMSB constants, or W without a sub-Gaussian variance proxy: T_0 is undefined";
constexpr std::string_view kNoBound =
    "ε or T_0 is undefined (see the assumptions)";
constexpr std::string_view kNoTau0 =
    "ε or T_0 is undefined, or τ_0' exceeds 2^64 − 1 (then tau0_prime_approx gives it)";
constexpr std::string_view kOutside =
    "only when the theorem's ε is undefined while m_q and T_0 are defined";
constexpr std::string_view kInfinite = "not finite (a heavy-tailed law has no exponential moment)";

// The one table (the order of `bounds` and of the report's constants table).
const QuantityDescriptor kDescriptors[] = {
    {"norm_A", "‖A‖", "assump:reachable", F::kReal, G::kConstant, "",
     [](const Quantities& q) { return Real(q.norm_A); }},
    {"spectral_radius_A", "ρ(A)", "assump:reachable", F::kReal, G::kConstant, "",
     [](const Quantities& q) { return Real(q.spectral_radius_A); }},
    {"controllability_index", "controllability index of (A, B)", "assump:reachable", F::kInteger,
     G::kConstant, "", [](const Quantities& q) { return Integer(q.controllability_index); }},
    {"rank_R", "rank R_κ(A, B)", "assump:reachable", F::kInteger, G::kConstant, "",
     [](const Quantities& q) { return Integer(q.rank_R); }},
    {"rank_tolerance", "SVD rank tolerance", "assump:reachable", F::kReal, G::kConstant, "",
     [](const Quantities& q) { return Real(q.rank_tolerance); }},
    {"norm_R", "‖R_*‖, R_* = R_κ(A, B)", "assump:reachable", F::kReal, G::kConstant, "",
     [](const Quantities& q) { return Real(q.norm_R); }},
    {"norm_R_pinv", "‖R_*^†‖", "assump:large-sat-level", F::kReal, G::kConstant,
     "R_* rank deficient", [](const Quantities& q) { return Real(q.norm_R_pinv); }},
    {"sigma_min_RRt", "σ_min(R_* R_*ᵀ)", "def:q_7 (E2)", F::kReal, G::kConstant, "",
     [](const Quantities& q) { return Real(q.sigma_min_RRt); }},
    {"sigma_min_g", "σ_min(g(A, B))", "def:q_1 (F5)", F::kReal, G::kConstant, "",
     [](const Quantities& q) { return Real(q.sigma_min_g); }},
    {"q3", "q_3", "def:q_1 (lemma:control-error)", F::kReal, G::kConstant, kNoPerturbation,
     [](const Quantities& q) { return Real(q.q3); }},
    {"q4", "q_4", "def:q_1 (lemma:control-error)", F::kReal, G::kConstant, kNoPerturbation,
     [](const Quantities& q) { return Real(q.q4); }},
    {"q1", "q_1", "def:q_1 (F4)", F::kReal, G::kConstant, kNoPerturbation,
     [](const Quantities& q) { return Real(q.q1); }},
    {"m_q", "m_q", "def:m_q (lemma:control-error-simplified, F1)", F::kReal, G::kConstant,
     kNoPerturbation, [](const Quantities& q) { return Real(q.m_q); }},
    {"M_q", "M_q", "def:M_q (lemma:control-error-simplified)", F::kReal, G::kConstant,
     kNoPerturbation, [](const Quantities& q) { return Real(q.M_q); }},
    {"M_Wbar", "M_W̄ = ln E e^{|W̄_τ|}", "eqn:closed-loop-system (E1)", F::kReal, G::kConstant,
     kInfinite, [](const Quantities& q) { return Real(q.M_Wbar); }},
    {"M_Wbar_method", "M_W̄: method", "eqn:closed-loop-system", F::kText, G::kConstant, "",
     [](const Quantities& q) { return Text(q.M_Wbar_method); }},
    {"M_Wbar_error", "M_W̄: error estimate", "eqn:closed-loop-system", F::kReal, G::kConstant,
     kInfinite, [](const Quantities& q) { return Real(q.M_Wbar_error); }},
    {"M_Vbar", "M_V̄ = ln E e^{|V̄_τ|}", "eqn:closed-loop-system (F10)", F::kReal, G::kConstant,
     kInfinite, [](const Quantities& q) { return Real(q.M_Vbar); }},
    {"M_Vbar_method", "M_V̄: method", "eqn:closed-loop-system", F::kText, G::kConstant, "",
     [](const Quantities& q) { return Text(q.M_Vbar_method); }},
    {"M_Vbar_error", "M_V̄: error estimate", "eqn:closed-loop-system", F::kReal, G::kConstant,
     kInfinite, [](const Quantities& q) { return Real(q.M_Vbar_error); }},
    {"tr_Sigma_V", "tr Σ_V", "def:e", F::kReal, G::kConstant, "",
     [](const Quantities& q) { return Real(q.tr_Sigma_V); }},
    {"tr_Sigma_W", "tr Σ_W", "def:e", F::kReal, G::kConstant, kInfinite,
     [](const Quantities& q) { return Real(q.tr_Sigma_W); }},
    {"subgaussian_proxy", "sub-Gaussian variance proxy σ² of W", "def:e (E4)", F::kReal,
     G::kConstant, "W is not sub-Gaussian (assump:disturbance fails)",
     [](const Quantities& q) { return Real(q.subgaussian_proxy); }},
    {"assumption3_margin", "D/‖R_*^†‖ − M_V̄ − M_W̄", "assump:large-sat-level", F::kReal,
     G::kConstant, "M_V̄ or M_W̄ is not finite",
     [](const Quantities& q) { return Real(q.assumption3_margin); }},
    {"epsilon", "ε", "theorem:stability-bound-all-epsilon", F::kReal, G::kConstant, kNoEpsilon,
     [](const Quantities& q) { return Real(q.epsilon); }},
    {"epsilon_defaulted", "ε defaulted (half of ε_max)", "theorem:stability-bound-all-epsilon",
     F::kFlag, G::kConstant, "", [](const Quantities& q) { return Flag(q.epsilon_defaulted); }},
    {"epsilon_max", "ε_max = min(m_q, (‖R_*‖ M_q D)^{-1}(D/‖R_*^†‖ − M_V̄ − M_W̄))",
     "theorem:stability-bound-all-epsilon", F::kReal, G::kConstant, kNoEpsilon,
     [](const Quantities& q) { return Real(q.epsilon_max); }},
    {"lambda", "λ(ε)", "def:lambda", F::kReal, G::kConstant, kNoEpsilon,
     [](const Quantities& q) { return Real(q.lambda); }},
    {"beta", "β(ε)", "def:beta", F::kReal, G::kConstant, kNoEpsilon,
     [](const Quantities& q) { return Real(q.beta); }},
    {"N3", "N_3 = β(ε)/(1 − λ(ε))", "theorem:simplified-bound-v3", F::kReal, G::kConstant,
     kNoEpsilon, [](const Quantities& q) { return Real(q.N3); }},
    {"log_N3", "ln N_3", "theorem:simplified-bound-v3", F::kReal, G::kConstant, kNoEpsilon,
     [](const Quantities& q) { return Real(q.log_N3); }},
    {"T0", "T_0(δ, x_0)", "def:T_0 (F3)", F::kInteger, G::kDownstream, kNoEstimation,
     [](const Quantities& q) { return Count(q.T0); }},
    {"T0_half_delta", "T_0(δ/2, x_0)", "def:T_0 (F3)", F::kInteger, G::kDownstream,
     kNoEstimation, [](const Quantities& q) { return Count(q.T0_half_delta); }},
    {"e_at_T0", "e(T_0, δ, x_0)", "def:e", F::kReal, G::kDownstream, kNoEstimation,
     [](const Quantities& q) { return Real(q.e_at_T0); }},
    {"tau0_prime", "τ_0'(ε, δ/2, x_0)", "def:tau_0' (F3)", F::kInteger, G::kDownstream, kNoTau0,
     [](const Quantities& q) { return Count(q.tau0_prime); }},
    {"tau0_prime_decimal", "τ_0' (exact, decimal)", "def:tau_0'", F::kText, G::kDownstream,
     kNoTau0,
     [](const Quantities& q) {
       return q.tau0_prime ? Text(std::to_string(*q.tau0_prime)) : QuantityValue();
     }},
    {"tau0_prime_approx", "τ_0' (as a double)", "def:tau_0'", F::kReal, G::kDownstream, kNoBound,
     [](const Quantities& q) { return Real(q.tau0_prime_approx); }},
    {"tau0_prime_outside_eps", "ε = m_q/2 used outside the theorem (its ε is undefined)",
     "def:tau_0'", F::kReal, G::kDownstream, kOutside,
     [](const Quantities& q) { return Real(q.tau0_prime_outside_eps); }},
    {"tau0_prime_outside", "τ_0'(m_q/2, δ/2, x_0), outside the theorem", "def:tau_0'",
     F::kInteger, G::kDownstream, kOutside,
     [](const Quantities& q) { return Count(q.tau0_prime_outside); }},
    {"tau0_prime_outside_approx", "τ_0'(m_q/2, δ/2, x_0) (as a double)", "def:tau_0'", F::kReal,
     G::kDownstream, kOutside,
     [](const Quantities& q) { return Real(q.tau0_prime_outside_approx); }},
    {"log_K", "ln K(ε, δ/2, x_0)", "theorem:stability-bound-all-epsilon (E6)", F::kReal,
     G::kDownstream, kNoBound, [](const Quantities& q) { return Real(q.log_K); }},
    {"bound_sup", "bound at τ = 0 (its supremum)",
     "eqn:cor-stability-bound-all-epsilon-main-bound", F::kReal, G::kDownstream, kNoBound,
     [](const Quantities& q) { return Real(q.bound_sup); }},
    {"bound_limit", "bound as τ → ∞: ln(2/δ) + ln N_3",
     "eqn:cor-stability-bound-all-epsilon-main-bound", F::kReal, G::kDownstream, kNoBound,
     [](const Quantities& q) { return Real(q.bound_limit); }},
    {"L1", "L_1", "lemma:bound-time-stable (E5, F2, F3)", F::kReal, G::kConstant, kNoBound,
     [](const Quantities& q) { return Real(q.L1); }},
    {"L2", "L_2", "lemma:bound-time-stable (E5, F2, F3)", F::kReal, G::kConstant, kNoBound,
     [](const Quantities& q) { return Real(q.L2); }},
    {"lemma_bound_time_stable_holds", "τ_0' ≤ L_2 + L_1 ln(2/δ)", "lemma:bound-time-stable",
     F::kFlag, G::kConstant, kNoBound,
     [](const Quantities& q) { return Flag(q.lemma_bound_time_stable_holds); }},
    {"N1", "N_1", "theorem:simplified-bound-v3", F::kReal, G::kConstant, kNoBound,
     [](const Quantities& q) { return Real(q.N1); }},
    {"log_N2", "ln N_2(x_0)", "theorem:simplified-bound-v3", F::kReal, G::kConstant, kNoBound,
     [](const Quantities& q) { return Real(q.log_N2); }},
    {"min_u_max_fixed_C", "smallest u_max for assump:large-sat-level, C fixed",
     "assump:large-sat-level", F::kReal, G::kDesignQuery, "M_V̄ or M_W̄ is not finite",
     [](const Quantities& q) { return Real(q.min_u_max_fixed_C); }},
    {"min_u_max_fixed_ratio", "smallest u_max for assump:large-sat-level, C/u_max fixed",
     "assump:large-sat-level", F::kReal, G::kDesignQuery, "none exists (see the design queries)",
     [](const Quantities& q) { return Real(q.min_u_max_fixed_ratio); }},
    {"epsilon_min_sup_bound", "ε minimising the bound's supremum",
     "theorem:stability-bound-all-epsilon", F::kReal, G::kDesignQuery, kNoBound,
     [](const Quantities& q) { return Real(q.epsilon_min_sup_bound); }},
};

// The paper's printed forms (before errata E5, F2, F3): `printed` of ToJson.
struct PrintedRow {
  std::string_view key;
  std::string_view symbol;
  QuantityValue (*value)(const Quantities&);
};
const PrintedRow kPrinted[] = {
    {"L1", "L_1", [](const Quantities& q) { return Real(q.L1_printed); }},
    {"L2", "L_2", [](const Quantities& q) { return Real(q.L2_printed); }},
    {"N1", "N_1", [](const Quantities& q) { return Real(q.N1_printed); }},
    {"log_N2", "ln N_2(x_0)", [](const Quantities& q) { return Real(q.log_N2_printed); }},
    {"lemma_bound_time_stable_holds", "τ_0' ≤ L_2 + L_1 ln(2/δ)",
     [](const Quantities& q) { return Flag(q.lemma_bound_time_stable_printed_holds); }},
};

// The values each entry of Quantities::not_computed leaves null: JSON pointers into
// ToJson, and why.
struct NotComputedPart {
  std::string_view part;  // an entry of Quantities::not_computed
  std::string_view pointers[2];
  std::string_view why;
};
const NotComputedPart kNotComputed[] = {
    {"design_queries",
     {"/quantities/min_u_max_fixed_ratio", "/quantities/epsilon_min_sup_bound"},
     "design query not asked for (QuantitiesOptions::design_queries; `boundcheck bounds "
     "--design`)"},
    {"certified_alternative",
     {"/bmsb/certified_alternative", ""},
     "certified BMSB alternative not asked for (QuantitiesOptions::certified_alternative; "
     "`boundcheck bounds --certified-alternative`)"},
};

bool Skipped(const Quantities& q, std::string_view part) {
  return std::find(q.not_computed.begin(), q.not_computed.end(), part) != q.not_computed.end();
}

// Why the value at JSON pointer `pointer` was not computed; empty when it was.
std::string_view NotComputedWhy(const Quantities& q, std::string_view pointer) {
  for (const NotComputedPart& n : kNotComputed) {
    if (!Skipped(q, n.part)) continue;
    for (std::string_view p : n.pointers) {
      if (p == pointer) return n.why;
    }
  }
  return {};
}

nlohmann::json Num(double v) { return ToJson(QuantityValue(v)); }
nlohmann::json Num(const std::optional<double>& v) { return ToJson(Real(v)); }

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
  // Which state directions the certificate used ([bmsb] directions; docs/bmsb-certificate.md):
  // "noise", or "propagated" with sigma_B, its lower bound of sigma_n(B) (0 for "noise").
  b["directions"] = kBmsbDirectionsNames.Name(c.directions);
  b["sigma_B"] = Num(c.sigma_B);
}

// The descriptors of `group` of q, into out.
void WriteGroup(nlohmann::json& out, const Quantities& q, std::optional<QuantityGroup> group) {
  for (const QuantityDescriptor& d : kDescriptors) {
    if (!group || d.group == *group) out[std::string(d.key)] = ToJson(d.value(q));
  }
}

void WriteSelection(nlohmann::json& b, const BmsbSelection& s) {
  WriteCertificate(b, s.certificate);
  b["target"] = ToString(s.target);
  b["target_value"] = Num(s.target_value);
  b["requested_target"] = ToString(s.requested);
  b["target_fallback"] =
      s.fallback_note.empty() ? nlohmann::json() : nlohmann::json(s.fallback_note);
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

// Text of a value: reals to 8 significant digits (±inf kept), "—" when undefined.
std::string Render(const QuantityValue& v) {
  struct Visitor {
    std::string operator()(std::monostate) const { return "—"; }
    std::string operator()(double x) const {
      if (std::isinf(x)) return x > 0 ? "+inf" : "-inf";
      if (std::isnan(x)) return "—";
      return fmt::format("{:.8g}", x);
    }
    std::string operator()(std::int64_t x) const { return fmt::format("{}", x); }
    std::string operator()(std::uint64_t x) const { return fmt::format("{}", x); }
    std::string operator()(bool x) const { return x ? "yes" : "no"; }
    std::string operator()(const std::string& x) const { return x; }
  };
  return std::visit(Visitor{}, v);
}
std::string Fmt(const std::optional<double>& v) { return Render(Real(v)); }
std::string Fmt(double v) { return Render(Real(v)); }
std::string FmtCount(const std::optional<std::uint64_t>& exact,
                     const std::optional<double>& approx) {
  if (exact) return Render(Count(exact));
  return approx ? "~" + Fmt(approx) : "—";
}

}  // namespace

std::span<const QuantityDescriptor> QuantityDescriptors() { return kDescriptors; }
const QuantityDescriptor* FindQuantityDescriptor(std::string_view key) {
  for (const QuantityDescriptor& d : kDescriptors) {
    if (d.key == key) return &d;
  }
  return nullptr;
}

nlohmann::json ToJson(const QuantityValue& value) {
  struct Visitor {
    nlohmann::json operator()(std::monostate) const { return nullptr; }
    nlohmann::json operator()(double x) const {
      return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json();
    }
    nlohmann::json operator()(std::int64_t x) const { return x; }
    nlohmann::json operator()(std::uint64_t x) const { return x; }
    nlohmann::json operator()(bool x) const { return x; }
    nlohmann::json operator()(const std::string& x) const { return x; }
  };
  return std::visit(Visitor{}, value);
}

nlohmann::json ToJson(const Quantities& q, const Problem& problem) {
  nlohmann::json j;
  j["name"] = problem.name;
  j["n"] = q.n;
  j["m"] = q.m;
  j["kappa"] = q.kappa;
  j["delta"] = problem.delta;
  WriteGroup(j["quantities"], q, std::nullopt);
  auto& P = j["printed"];
  for (const PrintedRow& row : kPrinted) P[std::string(row.key)] = ToJson(row.value(q));
  j["bmsb"] = nlohmann::json::object();
  j["bmsb"]["source"] = ToString(q.bmsb_source);
  if (q.bmsb_k) {
    j["bmsb"]["k"] = *q.bmsb_k;
    j["bmsb"]["p"] = Num(q.bmsb_p);
    j["bmsb"]["Gamma_sb"] = MatrixToJson(*q.Gamma_sb);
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
    c["Gamma_sb"] = MatrixToJson(*a.Gamma_sb);
    WriteGroup(c, a, QuantityGroup::kDownstream);
  }
  if (!q.bmsb_certificate_refused.empty()) {
    j["bmsb"]["certificate_refused"] = q.bmsb_certificate_refused;
  }
  // What was not asked for: its keys stay, null, each named here with why (only when
  // something was skipped, so that a full computation's JSON is as before).
  if (Skipped(q, "certified_alternative")) j["bmsb"]["certified_alternative"] = nullptr;
  nlohmann::json not_computed = nlohmann::json::object();
  for (const NotComputedPart& n : kNotComputed) {
    if (!Skipped(q, n.part)) continue;
    for (std::string_view p : n.pointers) {
      if (!p.empty()) not_computed[std::string(p)] = n.why;
    }
  }
  if (!not_computed.empty()) j["not_computed"] = std::move(not_computed);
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
  for (const auto& e : q.errata) {
    j["errata_detail"].push_back({{"id", e.id}, {"summary", e.summary}});
  }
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
  auto row = [&out](std::string_view name, std::string_view label, const std::string& value) {
    out += fmt::format("  {:<34} {:<46} {}\n", name, label, value);
  };
  auto descriptors = [&](QuantityGroup group) {
    for (const QuantityDescriptor& d : kDescriptors) {
      if (d.group != group) continue;
      const QuantityValue v = d.value(q);
      std::string text = Render(v);
      const std::string_view skipped = NotComputedWhy(q, "/quantities/" + std::string(d.key));
      if (ToJson(v).is_null() && !skipped.empty()) {
        text += fmt::format(" ({})", skipped);
      } else if (ToJson(v).is_null() && !d.when_null.empty()) {
        text += fmt::format(" ({})", d.when_null);
      }
      row(d.symbol, d.label, text);
    }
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
  descriptors(QuantityGroup::kConstant);
  row("BMSB (k, p)", fmt::format("assump:bmsb ({})", ToString(q.bmsb_source)),
      q.bmsb_k ? fmt::format("k = {}, p = {}", *q.bmsb_k, Fmt(q.bmsb_p)) : "—");
  if (q.bmsb_selection) {
    const BmsbSelection& s = *q.bmsb_selection;
    row("BMSB γ_x, γ_u", "assump:bmsb (certified)",
        fmt::format("{}, {} (p <= p* <= {})", Fmt(s.certificate.gamma_x),
                    Fmt(s.certificate.gamma_u), Fmt(s.certificate.p_upper)));
    row("BMSB target", "bounds/bmsb_select.h",
        fmt::format("{} = {}", ToString(s.target), Fmt(s.target_value)));
  }
  out += "\nFollowing from the BMSB constants\n";
  descriptors(QuantityGroup::kDownstream);
  out += "\nAs printed in the paper (before errata E5, F2, F3)\n";
  for (const PrintedRow& p : kPrinted) row(p.symbol, "printed", Render(p.value(q)));
  if (q.bmsb_at_given || q.bmsb_certified || !q.bmsb_certificate_refused.empty()) {
    out += "\nBMSB certificate (assump:bmsb; the constants above are the given ones)\n";
    if (q.bmsb_at_given) {
      const BmsbCertificate& c = q.bmsb_at_given->certificate;
      row("at the given k, Γ_sb", "docs/bmsb-certificate.md",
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
      row("  T_0(δ, x_0)", "def:T_0 (F3)", FmtCount(a.T0, std::nullopt));
      row("  T_0(δ/2, x_0)", "def:T_0 (F3)", FmtCount(a.T0_half_delta, std::nullopt));
      row("  τ_0'(ε, δ/2, x_0)", "def:tau_0' (F3)", FmtCount(a.tau0_prime, a.tau0_prime_approx));
      row("  ln K(ε, δ/2, x_0)", "theorem:stability-bound-all-epsilon (E6)", Fmt(a.log_K));
    }
    if (Skipped(q, "certified_alternative")) {
      row("certified alternative", "assump:bmsb (certify = true)",
          "— (" + std::string(NotComputedWhy(q, "/bmsb/certified_alternative")) + ")");
    }
    if (!q.bmsb_certificate_refused.empty()) {
      row("refused", "bounds/bmsb.h", q.bmsb_certificate_refused);
    }
  }
  out += "\nDesign queries (bounds/design_queries.h)\n";
  descriptors(QuantityGroup::kDesignQuery);
  if (!q.min_u_max_fixed_ratio_note.empty()) {
    row("  C/u_max fixed", "assump:large-sat-level", q.min_u_max_fixed_ratio_note);
  }
  out += "\nErrata applied: ";
  for (std::size_t i = 0; i < q.errata.size(); ++i) out += (i ? ", " : "") + q.errata[i].id;
  out += "\n";
  for (const auto& note : q.notes) out += "Note: " + note + "\n";
  return out;
}

}  // namespace boundcheck::bounds
