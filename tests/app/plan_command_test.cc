// `boundcheck plan`: the table and the JSON of the probability claims' designs and their
// operating characteristic (against docs/schema/plan.schema.json, with python3's
// jsonschema), the figure, --out, and the bad inputs (exit 2, nothing written).
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace plan_command_test {
namespace {

namespace fs = std::filesystem;
using namespace boundcheck::testing;  // tests/test_support.h

Run Plan(const std::string& args) { return boundcheck::testing::RunBoundcheck("plan " + args); }

const std::string kPlant = std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/example.toml";
const std::string kSchema = std::string(BOUNDCHECK_SOURCE_DIR) + "/docs/schema/plan.schema.json";
// One per-tau claim and one claim with its own budget (1000 trials); a deterministic one
// and an expectation claim count in m or not, as in check.
const std::string kTwo = " --claims eqn:combined-main-result-2,prop:estim-bound-all-time";

int ValidateWithPython(const fs::path& document) {
  return boundcheck::testing::ValidateWithJsonSchema(kSchema, document);
}

TEST_CASE("PlanPrintsEachProbabilityClaimsDesignAndItsOperatingPoints", "[plan][cli]") {
  const Run r = Plan(kPlant + kTwo);
  REQUIRE(r.rc == 0);
  CHECK(r.err.empty());
  CHECK(r.out.rfind("boundcheck plan: plant ", 0) == 0);
  CHECK(r.out.find("m = 2 statistical claims") != std::string::npos);
  for (const char* claim : {"eqn:combined-main-result-2", "prop:estim-bound-all-time"}) {
    INFO(claim);
    CHECK(r.out.find(std::string("\n") + claim + "\n") != std::string::npos);
  }
  for (const char* column : {"P(PASS)", "P(FAIL)", "P(INCONCLUSIVE)", "E[trials]", "90% trials"}) {
    CHECK(r.out.find(column) != std::string::npos);
  }
  for (const char* rate : {"δ/10 = ", "δ/2 = ", "2δ = "}) CHECK(r.out.find(rate) != std::string::npos);
  CHECK(r.out.find("budget 1000 trials in batches of 32") != std::string::npos);
}

TEST_CASE("PlanJsonMatchesItsSchemaAndItsNumbersAreAnOperatingCharacteristic",
          "[plan][cli][json]") {
  TempDir tmp;
  const Run r = Plan(kPlant + kTwo + " --json --batch-size 25");
  REQUIRE(r.rc == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  CHECK(j["format"] == "boundcheck.plan");
  CHECK(j["version"] == 1);
  CHECK(j["family_size"] == 2);
  CHECK(j["alpha_stop"].get<double>() == Approx(0.025));
  CHECK(j["batch_size"] == 25);
  REQUIRE(j["claims"].size() == 2);
  for (const nlohmann::json& c : j["claims"]) {
    INFO(c["claim"]);
    REQUIRE(c["points"].size() == 5);
    const double delta = c["delta"].get<double>();
    const std::int64_t budget = c["budget"].get<std::int64_t>();
    double p_pass_before = 2.0, p_fail_before = -1.0;
    for (const nlohmann::json& p : c["points"]) {
      const double sum = p["p_pass"].get<double>() + p["p_fail"].get<double>() +
                         p["p_inconclusive"].get<double>();
      CHECK(sum == Approx(1.0).epsilon(1e-9));
      CHECK(p["rate"].get<double>() == Approx(p["rate_over_delta"].get<double>() * delta));
      // Trials: at least one batch, at most the budget; the 90th percentile a stop.
      CHECK(p["expected_trials"].get<double>() >= 25.0 * (1 - 1e-12));
      CHECK(p["expected_trials"].get<double>() <= budget * (1 + 1e-12));
      const std::int64_t q90 = p["trials_q90"].get<std::int64_t>();
      CHECK((q90 % 25 == 0 || q90 == budget));
      // A higher true rate passes less often and fails more often.
      CHECK(p["p_pass"].get<double>() <= p_pass_before + 1e-12);
      CHECK(p["p_fail"].get<double>() >= p_fail_before - 1e-12);
      p_pass_before = p["p_pass"].get<double>();
      p_fail_before = p["p_fail"].get<double>();
    }
    // The size: at p = delta a false PASS has probability at most alpha_stop (Ville).
    CHECK(c["points"][3]["p_pass"].get<double>() <= c["alpha_stop"].get<double>());
  }
  // prop:estim-bound-all-time, 1000 trials, delta 0.05: at rate 0 it passes early (the
  // issue's ~120 trials at this level), never at the budget.
  const nlohmann::json& all_time = j["claims"][0];  // registry order
  REQUIRE(all_time["claim"] == "prop:estim-bound-all-time");
  CHECK(all_time["points"][0]["p_pass"].get<double>() == 1.0);
  CHECK(all_time["points"][0]["expected_trials"].get<double>() < 250.0);
  WriteFile(tmp / "plan.json", r.out);
  CHECK(ValidateWithPython(tmp / "plan.json") == 0);
  // Negative control: the schema refuses a probability above 1 and a missing key.
  nlohmann::json broken = j;
  broken["claims"][0]["points"][0]["p_pass"] = 1.5;
  WriteFile(tmp / "broken.json", broken.dump());
  CHECK(ValidateWithPython(tmp / "broken.json") != 0);
  broken = j;
  broken["claims"][0].erase("budget");
  WriteFile(tmp / "broken.json", broken.dump());
  CHECK(ValidateWithPython(tmp / "broken.json") != 0);
}

TEST_CASE("PlanWritesTheFigureAndTheOutputFile", "[plan][cli][figure]") {
  TempDir tmp;
  const Run r = Plan(kPlant + kTwo + " --out " + (tmp / "plan.txt").string() + " --figure " +
                     (tmp / "oc.svg").string());
  REQUIRE(r.rc == 0);
  CHECK(r.out.empty());
  CHECK(Slurp(tmp / "plan.txt").rfind("boundcheck plan: plant ", 0) == 0);
  const std::string svg = Slurp(tmp / "oc.svg");
  CHECK(svg.find("</svg>") != std::string::npos);
  CHECK(svg.find("P(INCONCLUSIVE)") != std::string::npos);
  CHECK(fs::exists(tmp / "oc.dat"));
  CHECK(fs::exists(tmp / "oc.gp"));
  // Its own outputs are replaced without --force; a file of the user's is not.
  CHECK(Plan(kPlant + kTwo + " --json --out " + (tmp / "plan.txt").string()).rc == 0);
  CHECK(Plan(kPlant + kTwo + " --out " + (tmp / "plan.txt").string()).rc == 0);
  WriteFile(tmp / "mine.txt", "my notes\n");
  const Run refused = Plan(kPlant + kTwo + " --out " + (tmp / "mine.txt").string());
  CHECK(refused.rc == 2);
  CHECK(Slurp(tmp / "mine.txt") == "my notes\n");
  CHECK(Plan(kPlant + kTwo + " --force --out " + (tmp / "mine.txt").string()).rc == 0);
  // Never the plant file, and never one file for two outputs.
  CHECK(Plan(kPlant + kTwo + " --force --out " + kPlant).rc == 2);
  const Run same = Plan(kPlant + kTwo + " --out " + (tmp / "x.svg").string() + " --figure " +
                        (tmp / "x.svg").string());
  CHECK(same.rc == 2);
  CHECK(!fs::exists(tmp / "x.svg"));
}

TEST_CASE("PlanRefusesBadInputWithExit2AndWritesNothing", "[plan][cli]") {
  TempDir tmp;
  const std::string out = " --out " + (tmp / "plan.txt").string();
  const auto refused = [&](const std::string& args, const std::string& says) {
    INFO(args);
    const Run r = Plan(args + out);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(says) != std::string::npos);
    CHECK(!fs::exists(tmp / "plan.txt"));
  };
  refused(kPlant + " --claims lemma:nope", "lemma:nope");
  refused(kPlant + " --claims lemma:sat-func-bound", "names no probability claim");
  for (const char* alpha : {"0", "0.5", "0.7", "-0.1", "abc", "nan"}) {
    refused(kPlant + kTwo + " --alpha " + alpha, "--alpha");
  }
  for (const char* n : {"0", "-1", "abc", "1e3", "1.5", "99999999999"}) {
    refused(kPlant + kTwo + " --trials " + n, "--trials");
  }
  for (const char* b : {"0", "-5", "x", "2.5"}) refused(kPlant + kTwo + " --batch-size " + b, "--batch-size");
  refused(kPlant + kTwo + " --trials 100 --batch-size 101", "--batch-size is 101, but must be in [1, 100]");
  refused(kPlant + kTwo + " --scale 0", "--scale");
  refused(kPlant + kTwo + " --stopping fixed", "--stopping");
  refused(kPlant + kTwo + " --stopping sometimes", "--stopping");
  // What the planner's programme can do in seconds: budgets and batches capped.
  refused(kPlant + kTwo + " --scale 1000 --trials 1000000", "but must be at most 1000000 to plan");
  refused(kPlant + " --claims prop:estim-bound-all-time --scale 200 --batch-size 1",
          "but must have at most 100000 to plan");
  refused(kPlant + kTwo + " --perturb eqn:combined-main-result-2=0.5", "--perturb");
  refused(kPlant + kTwo + " --seed 3", "--seed");
  refused(kPlant + kTwo + " --figure " + (tmp / "oc.png").string(), "must name an .svg file");
  refused(kPlant + kTwo + " --set simulation.trials=0", "simulation.trials");
  refused("/nonexistent/plant.toml" + kTwo, "/nonexistent/plant.toml");
  CHECK(Plan("").rc == 2);
}

}  // namespace
}  // namespace plan_command_test
