#include "bounds/assumptions.h"

#include <algorithm>
#include <array>

#include <fmt/format.h>

#include "bounds/quantities.h"
#include "lib/errors.h"
#include "lib/problem.h"

namespace boundcheck::bounds {
namespace {

// Which results need which rows: every result that needs any assumption is named
// here. The checks of those results register with AssumptionsNeededBy(label).
constexpr std::string_view kAllEpsilon = "theorem:stability-bound-all-epsilon";
// prop:estim-bound as applied (Simchowitz et al. 2018), and lemma:bound-time-stable,
// which is about T_0 and tau_0' of the estimation bound.
constexpr std::string_view kEstim = "prop:estim-bound";
constexpr std::string_view kEstimAllTime = "prop:estim-bound-all-time";
constexpr std::string_view kBoundTime = "lemma:bound-time-stable";
constexpr std::string_view kVaryingParam = "prop:stability-random-varying-param";
// The drift of the deterministic-parameter system: W sub-Gaussian and ||A|| <= 1, not
// assump:large-sat-level (lambda(eps) > 1 is allowed there).
constexpr std::string_view kDrift = "lemma:stability-deterministic-param";
constexpr std::string_view kMultiStepDrift = "eqn:deterministic-param-bounds";
constexpr std::string_view kCombined = "eqn:combined-main-result-2";
// The certainty-equivalent control error: R_kappa of full rank and A nonsingular (q_7,
// q_8 and m_q need g(A, B) and A^{-1}); the simplified form also ||A|| <= 1.
constexpr std::string_view kControlErrorSimplified = "lemma:control-error-simplified";
constexpr std::string_view kControlError = "lemma:control-error";

constexpr std::string_view kNeedDisturbance[] = {kTheoremResult, kAllEpsilon,  kEstim,
                                                 kEstimAllTime,  kBoundTime,   kVaryingParam,
                                                 kDrift,         kMultiStepDrift};
constexpr std::string_view kNeedNorm[] = {
    kTheoremResult, kAllEpsilon, kEstim,    kEstimAllTime,          kBoundTime, kVaryingParam,
    kDrift,         kMultiStepDrift, kCombined, kControlErrorSimplified};
constexpr std::string_view kNeedRank[] = {kTheoremResult, kAllEpsilon,   kEstim,
                                          kEstimAllTime,  kBoundTime,    kVaryingParam,
                                          kControlErrorSimplified, kControlError};
constexpr std::string_view kNeedExciting[] = {kTheoremResult, kAllEpsilon,   kEstim,   kEstimAllTime,
                                              kBoundTime,     kVaryingParam, kCombined};
constexpr std::string_view kNeedNonsingular[] = {kTheoremResult, kAllEpsilon, kVaryingParam,
                                                 kControlErrorSimplified, kControlError};
constexpr std::string_view kNeedLargeSat[] = {kTheoremResult, kAllEpsilon};
constexpr std::string_view kNeedBmsb[] = {kTheoremResult, kAllEpsilon, kEstim, kEstimAllTime,
                                          kBoundTime};

std::string LargeSatRemedy(const Quantities& q, const Problem& p, NumberText number) {
  std::string s = fmt::format("D/‖R_*^†‖ must exceed M_V̄ + M_W̄ = {}. ", number(q.M_Vbar + q.M_Wbar));
  if (q.min_u_max_fixed_C) {
    s += fmt::format("With C = {} fixed it holds for u_max > {} (this plant: u_max = {}). ",
                     number(p.C), number(*q.min_u_max_fixed_C), number(p.u_max));
  }
  if (q.min_u_max_fixed_ratio) {
    s += fmt::format("With C/u_max = {} fixed it holds for u_max > {}.", number(p.C / p.u_max),
                     number(*q.min_u_max_fixed_ratio));
  } else if (!q.min_u_max_fixed_ratio_note.empty()) {
    s += fmt::format("With C/u_max = {} fixed: {}.", number(p.C / p.u_max),
                     q.min_u_max_fixed_ratio_note);
  }
  return s;
}

const std::array<Assumption, 7> kRows = {{
    {.id = "assump:disturbance",
     .statement = "W_t i.i.d., unbounded support, mean-zero, sub-Gaussian",
     .needed_by = kNeedDisturbance, .remedy_text = "W must be sub-Gaussian, e.g. law = \"gaussian\""},
    {.id = "assump:reachable/norm", .statement = "‖A‖ ≤ 1", .needed_by = kNeedNorm,
     .margin = "1 − ‖A‖", .scale = [](const Quantities&) { return 1.0; },
     .scale_text = "of the bound 1 on ‖A‖",
     .remedy = [](const Quantities& q, const Problem&, NumberText number) {
       return fmt::format(
           "the theorem needs ‖A‖ ≤ 1 (here ‖A‖ = {}); no setting of Algorithm 1 changes this",
           number(q.norm_A));
     }},
    {.id = "assump:reachable/rank", .statement = "(A, B) κ-step reachable, κ ≤ n",
     .needed_by = kNeedRank, .margin = "σ_min(R_κ)",
     .scale = [](const Quantities& q) { return q.norm_R; }, .scale_text = "of ‖R_κ‖",
     .remedy = [](const Quantities& q, const Problem&, NumberText) {
       return fmt::format(
           "R_κ(A, B) must have rank n = {}: choose κ ≥ the controllability index ({}), or a "
           "controllable (A, B)",
           q.n, q.controllability_index);
     }},
    // Holds by construction (V is drawn on the ball of radius C): margin 0, not compared.
    {.id = "assump:exciting-noise", .statement = "V_t i.i.d., |V_t| ≤ C, independent of W",
     .needed_by = kNeedExciting, .margin = "0 (sup |V| = C by construction)",
     .remedy_text = "see the numbers above"},
    {.id = "F5:nonsingular-A", .statement = "A nonsingular (hidden assumption, ERRATA F5)",
     .needed_by = kNeedNonsingular, .margin = "σ_min(A)",
     .scale = [](const Quantities& q) { return q.norm_A; }, .scale_text = "of ‖A‖",
     .remedy_text = "A must be nonsingular (ERRATA F5)"},
    {.id = "assump:large-sat-level", .statement = "D/‖R_*^†‖ > M_V̄ + M_W̄",
     .needed_by = kNeedLargeSat, .margin = "D/‖R_*^†‖ − M_V̄ − M_W̄",
     .scale = [](const Quantities& q) { return q.M_Vbar + q.M_Wbar; },
     .scale_text = "of M_V̄ + M_W̄", .remedy = LargeSatRemedy},
    {.id = "assump:bmsb", .statement = "(k, Γ_sb, p)-BMSB of Z_t", .needed_by = kNeedBmsb,
     .remedy_text = "give the BMSB constants ([bmsb] k, gamma_sb, p) or set [bmsb] certify = true"},
}};

}  // namespace

std::string Assumption::Remedy(const Quantities& q, const Problem& problem,
                               NumberText number) const {
  return remedy != nullptr ? remedy(q, problem, number) : std::string(remedy_text);
}

std::span<const Assumption> AssumptionTable() { return kRows; }

const Assumption* FindAssumptionRow(std::string_view id) {
  for (const Assumption& a : kRows) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

bool Needs(const Assumption& a, std::string_view result) {
  return std::find(a.needed_by.begin(), a.needed_by.end(), result) != a.needed_by.end();
}

std::vector<std::string> AssumptionsNeededBy(std::string_view result) {
  std::vector<std::string> ids;
  for (const Assumption& a : kRows) {
    if (Needs(a, result)) ids.emplace_back(a.id);
  }
  return ids;
}

AssumptionStatus RowStatus(std::string_view id, bool holds, std::optional<double> margin,
                           std::string detail) {
  const Assumption* row = FindAssumptionRow(id);
  BOUNDCHECK_ASSERT(row != nullptr, "RowStatus: the id is not in the assumption table");
  return {std::string(row->id), std::string(row->statement), holds, margin, std::move(detail)};
}

std::vector<FailingAssumption> FailingAssumptions(const Quantities& q, std::string_view result) {
  std::vector<FailingAssumption> failing;
  for (const Assumption& a : kRows) {
    if (!Needs(a, result)) continue;
    const auto it = std::find_if(q.assumptions.begin(), q.assumptions.end(),
                                 [&](const AssumptionStatus& s) { return s.id == a.id; });
    if (it == q.assumptions.end()) {
      failing.push_back({&a, nullptr});
    } else if (!it->holds) {
      failing.push_back({&a, &*it});
    }
  }
  return failing;
}

std::vector<const AssumptionStatus*> FailingEvaluated(const Quantities& q,
                                                      std::string_view result) {
  std::vector<const AssumptionStatus*> out;
  for (const FailingAssumption& f : FailingAssumptions(q, result)) {
    if (f.status != nullptr) out.push_back(f.status);
  }
  return out;
}

}  // namespace boundcheck::bounds
