// The assumption table (bounds/assumptions.h): its rows, the results that need them,
// and ComputeQuantities' statuses, which must be the table's rows in its order.
#include <catch2/catch.hpp>

#include <fmt/format.h>

#include <set>
#include <utility>
#include <string>
#include <vector>

#include "bounds/assumptions.h"
#include "bounds/quantities.h"
#include "lib/plant_file.h"

namespace boundcheck::bounds {
namespace assumptions_test {
namespace {

std::string PlantPath(const std::string& name) {
  return std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/" + name + ".toml";
}

std::string Number(double v) { return fmt::format("{:.6g}", v); }

// Plants that between them fail every row that can fail, and pass them all.
std::vector<Problem> VariedPlants() {
  std::vector<Problem> plants;
  for (const char* name : {"example", "example-certified", "paper-plant-1"}) {
    plants.push_back(LoadPlantFile(PlantPath(name)));
  }
  Problem student = plants[0];  // assump:disturbance fails
  student.w_law = DisturbanceLaw::kStudentT;
  student.w_dof = 5.0;
  plants.push_back(student);
  Problem unreachable = plants[0];  // m = 1 < n = 2: not 1-step reachable
  unreachable.kappa = 1;
  plants.push_back(unreachable);
  Problem singular = plants[0];  // F5 fails
  singular.A << 0.5, 0.0, 0.0, 0.0;
  singular.B << 1.0, 1.0;
  plants.push_back(singular);
  Problem absent = plants[0];  // no BMSB constants
  absent.bmsb = {};
  plants.push_back(absent);
  return plants;
}

TEST_CASE("AssumptionTableIdsAreUniqueAndEachRowNamesAResult", "[assumptions]") {
  std::set<std::string_view> ids;
  for (const Assumption& a : AssumptionTable()) {
    INFO(a.id);
    CHECK(ids.insert(a.id).second);
    CHECK_FALSE(a.statement.empty());
    CHECK_FALSE(a.needed_by.empty());
    CHECK((a.remedy != nullptr) != !a.remedy_text.empty());  // exactly one of them
    CHECK(FindAssumptionRow(a.id) == &a);
    // A margin compared against a scale has a convention to compare.
    if (a.scale != nullptr) CHECK_FALSE(a.margin.empty());
  }
  CHECK(FindAssumptionRow("assump:no-such-thing") == nullptr);
}

TEST_CASE("EveryAssumptionQuantitiesReportsIsATableRowInTableOrder", "[assumptions]") {
  for (const Problem& p : VariedPlants()) {
    const Quantities q = ComputeQuantities(p, {.design_queries = false});
    std::size_t next = 0;  // statuses follow the table, possibly stopping early
    const auto table = AssumptionTable();
    for (const AssumptionStatus& s : q.assumptions) {
      INFO(s.id);
      const Assumption* row = FindAssumptionRow(s.id);
      REQUIRE(row != nullptr);
      CHECK(s.title == row->statement);
      REQUIRE(next < table.size());
      CHECK(row == &table[next]);
      ++next;
    }
  }
}

TEST_CASE("TheResultsNeedTheAssumptionsTheirChecksDeclare", "[assumptions]") {
  const std::vector<std::string> all = {"assump:disturbance",    "assump:reachable/norm",
                                        "assump:reachable/rank", "assump:exciting-noise",
                                        "F5:nonsingular-A",      "assump:large-sat-level",
                                        "assump:bmsb"};
  CHECK(AssumptionsNeededBy(kTheoremResult) == all);
  CHECK(AssumptionsNeededBy("theorem:stability-bound-all-epsilon") == all);
  const std::vector<std::string> estimation = {"assump:disturbance", "assump:reachable/norm",
                                               "assump:reachable/rank", "assump:exciting-noise",
                                               "assump:bmsb"};
  for (const char* r : {"prop:estim-bound", "prop:estim-bound-all-time", "lemma:bound-time-stable"})
    CHECK(AssumptionsNeededBy(r) == estimation);
  CHECK(AssumptionsNeededBy("prop:stability-random-varying-param") ==
        std::vector<std::string>{"assump:disturbance", "assump:reachable/norm",
                                 "assump:reachable/rank", "assump:exciting-noise",
                                 "F5:nonsingular-A"});
  for (const char* r : {"lemma:stability-deterministic-param", "eqn:deterministic-param-bounds"}) {
    CHECK(AssumptionsNeededBy(r) ==
          std::vector<std::string>{"assump:disturbance", "assump:reachable/norm"});
  }
  CHECK(AssumptionsNeededBy("eqn:combined-main-result-2") ==
        std::vector<std::string>{"assump:reachable/norm", "assump:exciting-noise"});
  CHECK(AssumptionsNeededBy("lemma:control-error-simplified") ==
        std::vector<std::string>{"assump:reachable/norm", "assump:reachable/rank",
                                 "F5:nonsingular-A"});
  CHECK(AssumptionsNeededBy("lemma:control-error") ==
        std::vector<std::string>{"assump:reachable/rank", "F5:nonsingular-A"});
  // A result that needs none (the matrix lemmas) is in no row.
  CHECK(AssumptionsNeededBy("lemma:perturb-bound-matrix-product").empty());
}

TEST_CASE("MarginsAreComparedAgainstTheirRowsScale", "[assumptions]") {
  // The summary's "closest to failing" divides a margin by its row's scale: 1 − ‖A‖ by 1,
  // σ_min(R_κ) by ‖R_κ‖, σ_min(A) by ‖A‖, the assump:large-sat-level margin by M_V̄ + M_W̄;
  // assump:disturbance and assump:bmsb have no margin, assump:exciting-noise's is 0 by
  // construction: none of them is compared.
  const Quantities q = ComputeQuantities(LoadPlantFile(PlantPath("example")), {.design_queries = false});
  std::vector<std::pair<std::string, double>> scales;
  for (const Assumption& a : AssumptionTable()) {
    if (a.scale != nullptr) scales.emplace_back(a.id, a.scale(q));
  }
  const std::vector<std::pair<std::string, double>> want = {
      {"assump:reachable/norm", 1.0},
      {"assump:reachable/rank", q.norm_R},
      {"F5:nonsingular-A", q.norm_A},
      {"assump:large-sat-level", q.M_Vbar + q.M_Wbar}};
  CHECK(scales == want);
}

TEST_CASE("TheTheoremAppliesExactlyWhenNoEvaluatedRowItNeedsFails", "[assumptions]") {
  for (const Problem& p : VariedPlants()) {
    const Quantities q = ComputeQuantities(p, {.design_queries = false});
    bool any_fails = false;
    for (const AssumptionStatus& s : q.assumptions) any_fails = any_fails || !s.holds;
    CHECK(q.TheoremApplies() == !any_fails);
    CHECK(q.TheoremApplies() == FailingEvaluated(q, kTheoremResult).empty());
  }
}

TEST_CASE("AnUnreachablePlantLeavesTheLaterRowsUnevaluated", "[assumptions]") {
  Problem p = LoadPlantFile(PlantPath("example"));
  p.kappa = 1;
  const Quantities q = ComputeQuantities(p, {.design_queries = false});
  std::vector<std::string> failing, unevaluated;
  for (const FailingAssumption& f : FailingAssumptions(q, kTheoremResult)) {
    (f.status ? failing : unevaluated).emplace_back(f.row->id);
  }
  CHECK(failing == std::vector<std::string>{"assump:reachable/rank"});
  CHECK(unevaluated == std::vector<std::string>{"assump:large-sat-level", "assump:bmsb"});
  // What the theorem reports (the sentence, the report) is the evaluated ones only.
  REQUIRE(FailingEvaluated(q, kTheoremResult).size() == 1);
  CHECK(FailingEvaluated(q, kTheoremResult)[0]->id == "assump:reachable/rank");
  // The drift results do not need the rank: nothing of theirs fails.
  CHECK(FailingAssumptions(q, "lemma:stability-deterministic-param").empty());
}

TEST_CASE("APlantFailingOneAssumptionGetsThatRowsRemedyWithItsNumbers", "[assumptions]") {
  SECTION("assump:large-sat-level: the u_max that would satisfy it, for this plant") {
    const Problem p = LoadPlantFile(PlantPath("paper-plant-1"));
    const Quantities q = ComputeQuantities(p);
    const auto failing = FailingAssumptions(q, kTheoremResult);
    REQUIRE(failing.size() == 1);
    CHECK(failing[0].row->id == "assump:large-sat-level");
    REQUIRE(q.min_u_max_fixed_C.has_value());
    const std::string remedy = failing[0].row->Remedy(q, p, Number);
    CHECK(remedy.find(Number(*q.min_u_max_fixed_C)) != std::string::npos);
    CHECK(remedy.find(Number(p.u_max)) != std::string::npos);
  }
  SECTION("assump:reachable/norm: this plant's ||A||") {
    Problem p = LoadPlantFile(PlantPath("example"));
    p.A *= 1.5 / p.A.jacobiSvd().singularValues()(0);
    const Quantities q = ComputeQuantities(p, {.design_queries = false});
    const auto failing = FailingEvaluated(q, kTheoremResult);
    REQUIRE_FALSE(failing.empty());
    CHECK(failing[0]->id == "assump:reachable/norm");
    const std::string remedy = FindAssumptionRow(failing[0]->id)->Remedy(q, p, Number);
    CHECK(remedy.find(Number(q.norm_A)) != std::string::npos);
  }
  SECTION("rows without numbers: each its own remedy") {
    std::set<std::string> remedies;
    const Problem p = LoadPlantFile(PlantPath("example"));
    const Quantities q = ComputeQuantities(p, {.design_queries = false});
    for (const Assumption& a : AssumptionTable()) remedies.insert(a.Remedy(q, p, Number));
    CHECK(remedies.size() == AssumptionTable().size());
  }
}

}  // namespace
}  // namespace assumptions_test
}  // namespace boundcheck::bounds
