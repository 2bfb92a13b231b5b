// `boundcheck check`: input errors (exit 2 with a useful message), JSON keys,
// the table, nothing on stderr when it is a pipe.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace check_command_test {
namespace {

using boundcheck::testing::Run;

// Runs `boundcheck check ARGS`; progress off unless `env` says otherwise (a loaded
// machine may take over the 2 s after which plain progress lines begin).
Run Execute(const std::string& args, const std::string& env = "BOUNDCHECK_PROGRESS=off") {
  return boundcheck::testing::RunBoundcheck("check " + args, env);
}

const std::string kPlant = std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/example.toml";
// Two cheap checks: a deterministic lemma and a per-tau probability claim.
const std::string kCheap = " --claims lemma:sat-func-bound,eqn:combined-main-result-2 --scale 0.05";

TEST_CASE("CheckRejectsAnUnknownClaimAndListsTheKnownOnes", "[checks][cli]") {
  const Run r = Execute(kPlant + " --claims lemma:nope");
  CHECK(r.rc == 2);
  CHECK(r.err.find("lemma:nope") != std::string::npos);
  CHECK(r.err.find("prop:estim-bound-all-time") != std::string::npos);
  CHECK(r.err.find("lemma:sat-func-bound") != std::string::npos);
  CHECK(r.out.empty());
}

TEST_CASE("CheckRejectsBadPerturbAlphaScaleAndPlant", "[checks][cli]") {
  CHECK(Execute(kPlant + kCheap + " --perturb eqn:combined-main-result-2").rc == 2);
  CHECK(Execute(kPlant + kCheap + " --perturb eqn:combined-main-result-2=abc").rc == 2);
  CHECK(Execute(kPlant + kCheap + " --perturb eqn:combined-main-result-2=-1").rc == 2);
  const Run unknown = Execute(kPlant + kCheap + " --perturb lemma:nope=0.5");
  CHECK(unknown.rc == 2);
  CHECK(unknown.err.find("lemma:nope") != std::string::npos);
  for (const char* alpha : {"0", "0.5", "0.7", "-0.1", "abc"}) {
    INFO(alpha);
    CHECK(Execute(kPlant + kCheap + " --alpha " + alpha).rc == 2);
  }
  CHECK(Execute(kPlant + kCheap + " --scale 0").rc == 2);
  CHECK(Execute(kPlant + kCheap + " --threads -1").rc == 2);
  const Run missing = Execute("/nonexistent/plant.toml" + kCheap);
  CHECK(missing.rc == 2);
  CHECK(!missing.err.empty());
  CHECK(Execute("").rc == 2);  // no plant file
}

TEST_CASE("CheckJsonHasOneObjectWithThePinnedKeysPerCheck", "[checks][cli][json]") {
  const Run r = Execute(kPlant + kCheap + " --json --threads 2");
  REQUIRE(r.rc == 0);
  CHECK(r.err.empty());  // nothing on stderr with the progress off
  const nlohmann::json j = nlohmann::json::parse(r.out);
  REQUIRE(j.contains("checks"));
  REQUIRE(j["checks"].size() == 2);
  CHECK(j["checks"][0]["claim"] == "lemma:sat-func-bound");  // registry order
  CHECK(j["checks"][1]["claim"] == "eqn:combined-main-result-2");
  for (const auto& c : j["checks"]) {
    for (const char* key : {"claim", "verdict", "bound", "observed", "trials", "violations",
                            "interval", "slack", "violation_trials"}) {
      INFO(key);
      CHECK(c.contains(key));
    }
    CHECK(c["verdict"] != "FAIL");
  }
  CHECK(j["checks"][1]["kind"] == "probability");
  CHECK(j["familywise"]["family_size"] == 1);
  CHECK(j["seed"] == 1);  // the plant's [simulation] seed
  CHECK(j["plant"] == "example");
}

TEST_CASE("CheckJsonIsReproducibleForAFixedSeedAndThreadCount", "[checks][cli][json]") {
  const std::string args = kPlant + " --claims eqn:combined-main-result-2 --scale 0.05 --json --seed 5";
  const nlohmann::json a = nlohmann::json::parse(Execute(args + " --threads 1").out);
  const nlohmann::json b = nlohmann::json::parse(Execute(args + " --threads 2").out);
  for (const char* key : {"verdict", "bound", "observed", "trials", "violations", "interval",
                          "slack", "p_fail", "p_pass"}) {
    INFO(key);
    CHECK(a["checks"][0][key] == b["checks"][0][key]);
  }
}

TEST_CASE("CheckTablePrintsOneRowPerClaimAndMarksPerturbations", "[checks][cli]") {
  const Run r = Execute(kPlant + kCheap + " --perturb eqn:combined-main-result-2=0.001");
  CHECK(r.rc == 1);
  CHECK(r.err.empty());
  CHECK(r.out.find("claim") != std::string::npos);
  CHECK(r.out.find("slack") != std::string::npos);
  CHECK(r.out.find("lemma:sat-func-bound") != std::string::npos);
  CHECK(r.out.find("FAIL") != std::string::npos);
  CHECK(r.out.find("perturbed: eqn:combined-main-result-2 bound x 0.001") != std::string::npos);
}

TEST_CASE("CheckProgressOffATerminalIsPlainLinesWithEachVerdict", "[checks][cli]") {
  const Run r = Execute(kPlant + " --claims lemma:sat-func-bound,prop:estim-bound --scale 0.05",
                        "BOUNDCHECK_PROGRESS_SECONDS=0");
  INFO(r.err);
  REQUIRE(r.rc == 0);
  CHECK(r.err.find("boundcheck check [1/2] lemma:sat-func-bound: PASS (") != std::string::npos);
  CHECK(r.err.find("boundcheck check [2/2] prop:estim-bound: ") != std::string::npos);
  CHECK(r.err.find('\r') == std::string::npos);  // plain lines, no terminal redraw
  CHECK(r.err.find("\033") == std::string::npos);
  CHECK(r.out.find("lemma:sat-func-bound") != std::string::npos);  // the table stays on stdout
}

}  // namespace
}  // namespace check_command_test
