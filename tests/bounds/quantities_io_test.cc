// The quantity descriptors (bounds/quantities_io.h) and the design queries
// (bounds/design_queries.h).
#include <catch2/catch.hpp>

#include <regex>
#include <set>
#include <string>

#include "bounds/design_queries.h"
#include "bounds/noise.h"
#include "bounds/quantities_io.h"
#include "bounds/reachability.h"
#include "lib/plant_file.h"

namespace boundcheck::bounds {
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
}  // namespace boundcheck::bounds
