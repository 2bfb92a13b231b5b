// The quantity descriptors (bounds/quantities_io.h) and the design queries
// (bounds/design_queries.h).
#include <catch2/catch.hpp>

#include <regex>
#include <set>
#include <string>
#include <vector>

#include "bounds/design_queries.h"
#include "bounds/noise_constants.h"
#include "bounds/quantities_io.h"
#include "bounds/reachability.h"
#include "lib/plant_file.h"

namespace boundcheck::bounds {
namespace quantities_io_test {
namespace {

std::string PlantPath(const std::string& name) {
  return std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/" + name + ".toml";
}

// A root found by toms748 to kDesignRootBits; the margin there is ~1e-13 of its slope.
constexpr double kRootMarginTol = 1e-9;

TEST_CASE("EveryQuantityKeyHasOneDescriptorAndEveryDescriptorIsWritten", "[quantities]") {
  std::set<std::string> keys;
  for (const QuantityDescriptor& d : QuantityDescriptors()) {
    CHECK(keys.insert(std::string(d.key)).second);  // unique
    CHECK_FALSE(d.symbol.empty());
  }
  const Problem problem = LoadPlantFile(PlantPath("example"));
  const nlohmann::json j = ToJson(ComputeQuantities(problem), problem);
  std::set<std::string> written;
  for (auto it = j["quantities"].begin(); it != j["quantities"].end(); ++it) {
    written.insert(it.key());
  }
  CHECK(written == keys);
}

TEST_CASE("DescriptorLabelsArePaperLabelsWithErrata", "[quantities]") {
  // A label is one LaTeX label of the paper, optionally with errata or a context in
  // parentheses ("def:q_7 (E2)"); never a number ("Assumption 3") and never the two
  // non-labels a table once cited (def:q_3, def:q_4 do not exist in the paper).
  const std::regex shape(R"(^(assump|def|lemma|theorem|eqn|prop):[A-Za-z0-9_'\-]+( \(.*\))?$)");
  for (const QuantityDescriptor& d : QuantityDescriptors()) {
    INFO(d.key);
    const std::string label(d.label);
    CHECK(std::regex_match(label, shape));
    CHECK(label.rfind("def:q_3", 0) != 0);
    CHECK(label.rfind("def:q_4", 0) != 0);
  }
}

TEST_CASE("UndefinedValuesAreNullInJsonAndCarryAReason", "[quantities]") {
  const Problem problem = LoadPlantFile(PlantPath("paper-plant-1"));
  const Quantities q = ComputeQuantities(problem);
  int undefined = 0;
  for (const QuantityDescriptor& d : QuantityDescriptors()) {
    const QuantityValue v = d.value(q);
    if (!ToJson(v).is_null()) continue;
    ++undefined;
    INFO(d.key);
    CHECK_FALSE(d.when_null.empty());
  }
  CHECK(undefined > 0);  // paper plant 1 fails assump:large-sat-level: epsilon and more
  CHECK(ToJson(QuantityValue(std::numeric_limits<double>::infinity())).is_null());
  CHECK(ToJson(QuantityValue(std::uint64_t{1} << 60)).get<std::uint64_t>() ==
        (std::uint64_t{1} << 60));
}

TEST_CASE("SmallestUmaxAtFixedRatioIsARootOfTheMargin", "[assump:large-sat-level]") {
  const Problem problem = LoadPlantFile(PlantPath("paper-plant-2"));
  const Reachability r = ComputeReachability(problem.A, problem.B, problem.kappa);
  const NoiseConstants nc = ComputeNoiseConstants(problem, r.R);
  const double ratio = problem.C / problem.u_max;
  const UmaxAtFixedRatio q =
      SmallestUmaxAtFixedRatio(r.R, problem.m(), ratio, r.norm_R_pinv, nc.M_Wbar);
  REQUIRE(q.u_min.has_value());
  CHECK(q.converged);
  const auto margin = [&](double u) {
    return u * (1.0 - ratio) / r.norm_R_pinv -
           LogExpNormUniformBallImage(r.R, problem.m(), ratio * u).value - nc.M_Wbar;
  };
  CHECK(margin(*q.u_min) >= 0.0);
  CHECK(margin(*q.u_min) < kRootMarginTol);
  CHECK(margin(*q.u_min * (1.0 - 1e-6)) < 0.0);
  // The maximiser found is no worse than the points below it. On paper plant 2 the
  // margin still grows at the top of the searched range (where M_Vbar is computed), so
  // the maximiser is that end and points above it are outside the search: compare
  // only with points inside it.
  CHECK(q.sup_margin >= margin(0.9 * q.u_at_sup));
  CHECK(q.sup_margin >= margin(0.99 * q.u_at_sup));
  CHECK(q.sup_margin >= margin(*q.u_min));
}

TEST_CASE("SmallestUmaxAtFixedRatioSaysWhyNoneExists", "[assump:large-sat-level]") {
  const Problem problem = LoadPlantFile(PlantPath("paper-plant-1"));
  const Reachability r = ComputeReachability(problem.A, problem.B, problem.kappa);
  const NoiseConstants nc = ComputeNoiseConstants(problem, r.R);
  const UmaxAtFixedRatio q = SmallestUmaxAtFixedRatio(r.R, problem.m(), problem.C / problem.u_max,
                                                      r.norm_R_pinv, nc.M_Wbar);
  CHECK_FALSE(q.u_min.has_value());
  CHECK(q.sup_margin < 0.0);
  CHECK(q.note.rfind("none exists: the supremum of the margin", 0) == 0);
  const UmaxAtFixedRatio inf =
      SmallestUmaxAtFixedRatio(r.R, problem.m(), 0.4, r.norm_R_pinv,
                               std::numeric_limits<double>::infinity());
  CHECK(inf.note == "none exists: M_Wbar is infinite");
  CHECK_THROWS_WITH(SmallestUmaxAtFixedRatio(r.R, problem.m(), 1.0, r.norm_R_pinv, nc.M_Wbar),
                    "SmallestUmaxAtFixedRatio: ratio is 1, but must be in (0, 1) "
                    "(assump:large-sat-level)");
  CHECK(SmallestUmaxAtFixedC(0.4, 2.0, 0.5, 1.0) == 0.4 + 2.0 * 1.5);
  CHECK_FALSE(SmallestUmaxAtFixedC(0.4, 2.0, 0.5, std::numeric_limits<double>::infinity()));
}

}  // namespace
}  // namespace quantities_io_test
}  // namespace boundcheck::bounds

namespace boundcheck::bounds {
namespace quantities_io_test {
namespace {

// What QuantitiesOptions leaves out (the design queries that are searches, the certified
// alternative) is null, named in not_computed; nothing else changes by a bit.
TEST_CASE("OptInPartsAreNullNamedInNotComputedAndTheRestIsTheSameBits", "[quantities]") {
  for (const char* name : {"example", "paper-plant-2", "example-certified"}) {
    INFO(name);
    const Problem problem = LoadPlantFile(PlantPath(name));
    const Quantities full =
        ComputeQuantities(problem, {.certified_alternative = true, .design_queries = true});
    const Quantities lean =
        ComputeQuantities(problem, {.certified_alternative = false, .design_queries = false});
    CHECK(full.not_computed.empty());
    const bool given = problem.bmsb.given() && !problem.bmsb.certify;
    CHECK(lean.not_computed ==
          (given ? std::vector<std::string>{"design_queries", "certified_alternative"}
                 : std::vector<std::string>{"design_queries"}));
    CHECK_FALSE(lean.min_u_max_fixed_ratio.has_value());
    CHECK_FALSE(lean.epsilon_min_sup_bound.has_value());
    CHECK(lean.bmsb_certified == nullptr);
    CHECK(lean.min_u_max_fixed_C == full.min_u_max_fixed_C);  // a closed form: always

    nlohmann::json jl = ToJson(lean, problem), jf = ToJson(full, problem);
    CHECK_FALSE(jf.contains("not_computed"));
    REQUIRE(jl.contains("not_computed"));
    CHECK(jl["not_computed"].contains("/quantities/min_u_max_fixed_ratio"));
    CHECK(jl["not_computed"].contains("/quantities/epsilon_min_sup_bound"));
    CHECK(jl["not_computed"].contains("/bmsb/certified_alternative") == given);
    CHECK(jl["quantities"]["min_u_max_fixed_ratio"].is_null());
    CHECK(jl["quantities"]["epsilon_min_sup_bound"].is_null());
    if (given) {
      CHECK(jl["bmsb"].contains("certified_alternative"));
      CHECK(jl["bmsb"]["certified_alternative"].is_null());
      CHECK(jf["bmsb"]["certified_alternative"].is_object());
    }
    // The rest: the same JSON.
    for (nlohmann::json* j : {&jl, &jf}) {
      j->erase("not_computed");
      (*j)["quantities"].erase("min_u_max_fixed_ratio");
      (*j)["quantities"].erase("epsilon_min_sup_bound");
      (*j)["bmsb"].erase("certified_alternative");
      nlohmann::json notes = nlohmann::json::array();
      for (const auto& n : (*j)["notes"]) {
        if (n.get<std::string>().find("not computed") == std::string::npos) notes.push_back(n);
      }
      (*j)["notes"] = notes;
      for (auto& a : (*j)["assumptions"]) {
        const std::string d = a["detail"].get<std::string>();
        a["detail"] = d.substr(0, d.find("; with C/u_max"));
      }
    }
    CHECK(jl.dump() == jf.dump());

    // Each part alone equals the full computation's.
    const Quantities design = ComputeQuantities(problem, {.design_queries = true});
    CHECK(design.min_u_max_fixed_ratio == full.min_u_max_fixed_ratio);
    CHECK(design.epsilon_min_sup_bound == full.epsilon_min_sup_bound);
    if (given) {
      const Quantities alt =
          ComputeQuantities(problem, {.certified_alternative = true, .design_queries = false});
      REQUIRE(alt.bmsb_certified != nullptr);
      const nlohmann::json a = ToJson(alt, problem)["bmsb"]["certified_alternative"];
      CHECK(a.dump() == ToJson(full, problem)["bmsb"]["certified_alternative"].dump());
    }
    const std::string table = ToTable(lean, problem);
    CHECK(table.find("not asked for") != std::string::npos);
  }
}

}  // namespace
}  // namespace quantities_io_test
}  // namespace boundcheck::bounds
