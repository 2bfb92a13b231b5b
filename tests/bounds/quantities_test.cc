// ComputeQuantities / ToJson: the contract of `boundcheck bounds --json`.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "bounds/quantities_io.h"
#include "lib/plant_file.h"

namespace boundcheck::bounds {
namespace quantities_test {
namespace {

std::string PlantPath(const std::string& name) {
  return std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/" + name + ".toml";
}

// The margins quoted in ../shared/paper/ERRATA.md are given to 2 decimals.
constexpr double kQuotedMarginTol = 0.005;

TEST_CASE("PaperPlantsFailAssumption4WithTheQuotedMargins", "[assump:large-sat-level]") {
  const std::pair<const char*, double> cases[] = {
      {"paper-plant-1", -2.27}, {"paper-plant-2", -2.12}, {"paper-plant-3", -2.01}};
  for (const auto& [name, margin] : cases) {
    const Problem problem = LoadPlantFile(PlantPath(name));
    const Quantities q = ComputeQuantities(problem);
    CHECK(q.assumption3_margin == Approx(margin).margin(kQuotedMarginTol));
    CHECK_FALSE(q.TheoremApplies());
    // Undefined quantities are null, with the reason recorded.
    CHECK_FALSE(q.epsilon.has_value());
    CHECK_FALSE(q.log_K.has_value());
    CHECK_FALSE(q.notes.empty());
    const nlohmann::json j = ToJson(q, problem);
    CHECK(j["quantities"]["epsilon"].is_null());
    CHECK(j["quantities"]["tau0_prime"].is_null());
    // T_0 needs only the BMSB constants, which these files give.
    CHECK(j["quantities"]["T0"].is_number_unsigned());
  }
}

TEST_CASE("WithCOverUmaxFixedOnlyPlant2CanSatisfyAssumption4", "[assump:large-sat-level]") {
  // ERRATA, findings: with C/U_max = 0.4 fixed it never holds for plants 1 and 3;
  // for plant 2 it holds for U_max > 16.3.
  const QuantitiesOptions design{.design_queries = true};  // the searches are asked for
  const Quantities q1 = ComputeQuantities(LoadPlantFile(PlantPath("paper-plant-1")), design);
  const Quantities q2 = ComputeQuantities(LoadPlantFile(PlantPath("paper-plant-2")), design);
  const Quantities q3 = ComputeQuantities(LoadPlantFile(PlantPath("paper-plant-3")), design);
  // Without asking, they are absent: the default of every layer (bounds, Python).
  CHECK_FALSE(ComputeQuantities(LoadPlantFile(PlantPath("paper-plant-2"))).min_u_max_fixed_ratio);
  CHECK_FALSE(q1.min_u_max_fixed_ratio.has_value());
  CHECK_FALSE(q3.min_u_max_fixed_ratio.has_value());
  REQUIRE(q2.min_u_max_fixed_ratio.has_value());
  CHECK(*q2.min_u_max_fixed_ratio == Approx(16.3).margin(0.05));
  // With C fixed there is always a threshold: C + ||R^dagger|| (M_Vbar + M_Wbar).
  REQUIRE(q1.min_u_max_fixed_C.has_value());
  CHECK(*q1.min_u_max_fixed_C ==
        Approx(0.4 + q1.norm_R_pinv * (q1.M_Vbar + q1.M_Wbar)).epsilon(1e-12));
}

TEST_CASE("SmallestUmaxWithCFixedMakesTheMarginVanish", "[assump:large-sat-level]") {
  Problem problem = LoadPlantFile(PlantPath("paper-plant-3"));
  const Quantities before = ComputeQuantities(problem);
  problem.u_max = *before.min_u_max_fixed_C * (1.0 + 1e-9);
  const Quantities after = ComputeQuantities(problem);
  CHECK(after.assumption3_margin > 0.0);
  CHECK(after.assumption3_margin < 1e-8);
}

TEST_CASE("BoundsJsonHasEveryContractKey", "[bounds-json]") {
  const Problem problem = LoadPlantFile(PlantPath("example"));
  const Quantities q = ComputeQuantities(problem);
  REQUIRE(q.TheoremApplies());
  const nlohmann::json j = ToJson(q, problem);
  for (const char* key :
       {"norm_R", "norm_R_pinv", "sigma_min_RRt", "sigma_min_g", "q3", "q4", "q1", "m_q", "M_q",
        "M_Wbar", "M_Vbar", "assumption3_margin", "epsilon", "epsilon_max", "lambda", "beta",
        "N3", "T0", "T0_half_delta", "tau0_prime", "log_K", "bound_limit", "L1", "L2", "N1",
        "log_N2"}) {
    INFO(key);
    REQUIRE(j["quantities"].contains(key));
    CHECK_FALSE(j["quantities"][key].is_null());
  }
  for (const char* key : {"L1", "L2", "N1", "log_N2"}) {
    INFO(key);
    CHECK(j["printed"][key].is_number());
  }
  // Integers are JSON integers; tau_0' exceeds 2^53 and is also given exactly as a string.
  CHECK(j["quantities"]["T0"].is_number_unsigned());
  CHECK(j["quantities"]["T0_half_delta"].is_number_unsigned());
  CHECK(j["quantities"]["tau0_prime"].is_number_unsigned());
  CHECK(j["quantities"]["tau0_prime_decimal"].get<std::string>() ==
        std::to_string(j["quantities"]["tau0_prime"].get<std::uint64_t>()));
  for (const auto& a : j["assumptions"]) {
    CHECK(a.contains("id"));
    CHECK(a["holds"].is_boolean());
    CHECK(a.contains("margin"));
  }
  CHECK(j["errata"].size() >= 6);
  // epsilon absent from the file would default to half of epsilon_max; here it is given.
  CHECK(j["quantities"]["epsilon"].get<double>() == 5.98e-5);
}

TEST_CASE("EpsilonDefaultsToHalfTheAdmissibleUpperEnd", "[theorem:stability-bound-all-epsilon]") {
  Problem problem = LoadPlantFile(PlantPath("example"));
  problem.epsilon.reset();
  const Quantities q = ComputeQuantities(problem);
  REQUIRE(q.epsilon_max.has_value());
  CHECK(q.epsilon_defaulted);
  CHECK(*q.epsilon == 0.5 * *q.epsilon_max);
}

TEST_CASE("AnEpsilonAboveItsMaximumNamesTheKeyOrTheField", "[theorem:stability-bound-all-epsilon]") {
  Problem problem = LoadPlantFile(PlantPath("example"));
  const double eps_max = *ComputeQuantities(problem, {.design_queries = false}).epsilon_max;
  problem.epsilon = 2.0 * eps_max;
  const std::string rule = fmt::format(
      " is {:.6g}, but must be < epsilon_max = {:.6g} (theorem:stability-bound-all-epsilon)",
      2.0 * eps_max, eps_max);
  // From a plant file: the plant reader's shape, naming the file and the key.
  CHECK_THROWS_WITH(ComputeQuantities(problem, {.design_queries = false}),
                    problem.source_path + ": key 'bound.epsilon'" + rule);
  // Built in code: lib/require.h's shape, naming the function and the field.
  problem.source_path.clear();
  CHECK_THROWS_WITH(ComputeQuantities(problem, {.design_queries = false}),
                    "ComputeQuantities: problem.epsilon" + rule);
}

TEST_CASE("TheBmsbSourceAndTargetAreNamedByOneTableEach", "[assump:bmsb]") {
  // The names are contracts: bounds --json "bmsb"."source" and the plant file's [bmsb] target.
  for (const auto& [source, name] : std::vector<std::pair<BmsbSource, std::string>>{
           {BmsbSource::kNotEvaluated, ""},
           {BmsbSource::kGiven, "given"},
           {BmsbSource::kCertified, "certified"},
           {BmsbSource::kAbsent, "absent"}}) {
    CHECK(ToString(source) == name);
    CHECK(BmsbSourceFromString(name) == source);
  }
  CHECK_FALSE(BmsbSourceFromString("hand-given").has_value());
  CHECK(kBmsbTargetNames.Names() == std::vector<std::string_view>{"T0", "tau0_prime", "bound"});
  for (const BmsbTarget t : {BmsbTarget::kT0, BmsbTarget::kTau0Prime, BmsbTarget::kBound}) {
    CHECK(BmsbTargetFromString(ToString(t)) == t);
  }
  // What each kind of plant reports.
  Problem absent = LoadPlantFile(PlantPath("example"));
  absent.bmsb = {};
  CHECK(ComputeQuantities(absent, {.design_queries = false}).bmsb_source == BmsbSource::kAbsent);
  absent.kappa = 1;  // not 1-step reachable: ComputeQuantities stops before the BMSB part
  CHECK(ComputeQuantities(absent, {.design_queries = false}).bmsb_source ==
        BmsbSource::kNotEvaluated);
}

TEST_CASE("TheoremBoundDecreasesToItsLimit", "[eqn:cor-stability-bound-all-epsilon-main-bound]") {
  const Problem problem = LoadPlantFile(PlantPath("example"));
  const Quantities q = ComputeQuantities(problem);
  const double at0 = *TheoremBoundAt(q, problem.delta, 0.0);
  CHECK(at0 == Approx(*q.bound_sup).epsilon(1e-12));
  // ln K ~ 4.6e17 and lambda < 1: vacuous until tau ~ ln K / |ln lambda|.
  CHECK(at0 > 1e17);
  const double far = *TheoremBoundAt(q, problem.delta, 1e30);
  CHECK(far == Approx(*q.bound_limit).epsilon(1e-12));
  CHECK(std::isfinite(far));
}

TEST_CASE("StudentTDisturbanceIsOutsideAssumption1", "[assump:disturbance]") {
  Problem problem = LoadPlantFile(PlantPath("example"));
  problem.w_law = DisturbanceLaw::kStudentT;
  problem.w_dof = 5.0;
  const Quantities q = ComputeQuantities(problem);
  CHECK_FALSE(q.TheoremApplies());
  CHECK(std::isinf(q.M_Wbar));
  const nlohmann::json j = ToJson(q, problem);
  CHECK(j["quantities"]["M_Wbar"].is_null());
  CHECK(j["quantities"]["T0"].is_null());
  CHECK_FALSE(j["assumptions"][0]["holds"].get<bool>());
}

TEST_CASE("SingularAIsReportedNotCrashedOn", "[F5]") {
  Problem problem = LoadPlantFile(PlantPath("example"));
  problem.A << 0.5, 0.0, 0.0, 0.0;
  problem.B << 1.0, 1.0;
  const Quantities q = ComputeQuantities(problem);
  CHECK(q.A_singular);
  CHECK_FALSE(q.M_q.has_value());
  CHECK_FALSE(q.TheoremApplies());
}

}  // namespace
}  // namespace quantities_test
}  // namespace boundcheck::bounds
