#pragma once
// The assumptions of the paper's results, one row each: the one table that says
// what an assumption is (its id, statement, margin convention and remedy) and which
// results need it. bounds::ComputeQuantities evaluates every row for a plant (one
// AssumptionStatus each, in table order, with the numbers behind it), the checks
// ask it which assumptions a claim needs (AssumptionsNeededBy), and the report
// takes the statement, the remedy and the margin's scale from it.
//
// Adding an assumption: a row in kRows (bounds/assumptions.cc) and the code that
// computes its status in bounds/quantities.cc (RowStatus(id, holds, margin, detail)).
// docs/architecture.md has the worked example.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace boundcheck {
struct Problem;
}  // namespace boundcheck

namespace boundcheck::bounds {

struct Quantities;

// One row evaluated for a plant (Quantities::assumptions).
struct AssumptionStatus {
  std::string id;      // the paper's label, e.g. "assump:large-sat-level" (Assumption::id)
  std::string title;   // what is assumed, in words (Assumption::statement)
  bool holds = false;
  std::optional<double> margin;  // > 0 when it holds strictly (Assumption::margin)
  std::string detail;            // the numbers behind it / why it fails / what would fix it
  // Which results need it: its row's (FindAssumptionRow(id), Needs).
};

// The theorem whose hypotheses decide whether a plant is certified
// (Quantities::TheoremApplies); theorem:stability-bound-all-epsilon needs the same rows.
inline constexpr std::string_view kTheoremResult = "theorem:simplified-bound-v3";

// Formats a number inside a remedy text (the report passes report::FormatNumber).
using NumberText = std::string (*)(double);

struct Assumption {
  std::string_view id;         // the paper's label: "assump:reachable/norm", "F5:nonsingular-A"
  std::string_view statement;  // what is assumed, in words: "‖A‖ ≤ 1"
  // The results that need it (paper labels, as the checks' claims are named):
  // "theorem:simplified-bound-v3", "prop:estim-bound", "lemma:stability-deterministic-param".
  std::span<const std::string_view> needed_by;
  // The convention of AssumptionStatus::margin ("1 − ‖A‖"); "" when it has none.
  std::string_view margin = "";
  // What the margin is measured against (the summary's "closest to failing" compares
  // margin / scale(q)), and that in words; nullptr: the margin is not compared.
  double (*scale)(const Quantities& q) = nullptr;
  std::string_view scale_text = "";
  // What would make it hold, in words (Remedy): remedy_text, or when the words need the
  // numbers of q and the plant, remedy.
  std::string_view remedy_text = "";
  std::string (*remedy)(const Quantities& q, const Problem& problem, NumberText number) = nullptr;

  std::string Remedy(const Quantities& q, const Problem& problem, NumberText number) const;
};

// Every row, in the order ComputeQuantities reports them.
std::span<const Assumption> AssumptionTable();
// The row with `id`; nullptr when the table has none.
const Assumption* FindAssumptionRow(std::string_view id);
// Whether `result` (a paper label) needs `a`.
bool Needs(const Assumption& a, std::string_view result);
// The ids of the assumptions `result` needs, in table order (empty for a result the
// table does not name: one that needs none of them).
std::vector<std::string> AssumptionsNeededBy(std::string_view result);

// The status ComputeQuantities reports for row `id` (which must be in the table):
// the statement from the row, the rest as given.
AssumptionStatus RowStatus(std::string_view id, bool holds, std::optional<double> margin,
                           std::string detail);

// One assumption `result` needs that fails for q: its row and its status in q; status is
// nullptr when q did not evaluate it (ComputeQuantities stops after an (A, B) that is not
// kappa-step reachable: no assump:large-sat-level, no assump:bmsb).
struct FailingAssumption {
  const Assumption* row = nullptr;
  const AssumptionStatus* status = nullptr;
};
// In table order.
std::vector<FailingAssumption> FailingAssumptions(const Quantities& q, std::string_view result);
// The evaluated statuses of q among them (those with a status).
std::vector<const AssumptionStatus*> FailingEvaluated(const Quantities& q, std::string_view result);

}  // namespace boundcheck::bounds
