// The options of the checks defined once (app/report/check_run.h), the one run of the
// checks in turn, the one list of subcommands (app/cli/commands.h) and the option rules
// the parser holds (app/cli/options.h AddOptionRules): exit 2 with the reason, nothing
// written.
#include <catch2/catch.hpp>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/cli/commands.h"
#include "app/report/check_run.h"
#include "checks/claim_labels.h"
#include "lib/errors.h"
#include "lib/parallel.h"
#include "tests/test_support.h"

namespace check_run_test {
namespace {

using boundcheck::InputError;
using boundcheck::report::CheckContextOf;
using boundcheck::report::CheckOptions;
using boundcheck::report::ClaimList;
using boundcheck::report::OptionNames;
using boundcheck::testing::Run;
using boundcheck::testing::RunBoundcheck;
using boundcheck::testing::TempDir;
namespace checks = boundcheck::checks;

const std::string kPlant = std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/example.toml";

TEST_CASE("ClaimListRefusesAnEmptyListAndRunsALabelNamedTwiceOnce", "[cli][options]") {
  CHECK_THROWS_WITH(ClaimList({}, "check: --claims"),
                    "check: --claims is an empty list, but must name at least one claim");
  CHECK(ClaimList({"b", "a", "b"}, "w") == std::vector<std::string>{"b", "a"});
}

TEST_CASE("CheckContextOfHoldsTheRuleOfEverySharedOption", "[cli][options]") {
  CheckOptions o;
  SECTION("the defaults pass, and threads 0 is every hardware thread") {
    const checks::CheckContext ctx = CheckContextOf(o, "check");
    CHECK(ctx.alpha == 0.05);
    CHECK(ctx.size_scale == 1.0);
    CHECK(ctx.threads == boundcheck::HardwareThreads());
  }
  SECTION("alpha: the open interval (0, 0.5), its edges refused") {
    o.alpha = 0.5;
    CHECK_THROWS_WITH(CheckContextOf(o, "check"), "check: --alpha is 0.5, but must be in (0, 0.5)");
    o.alpha = 0.0;
    CHECK_THROWS_AS(CheckContextOf(o, "check"), InputError);
    o.alpha = 0.4999;
    CHECK(CheckContextOf(o, "check").alpha == 0.4999);
  }
  SECTION("Python names the keyword, the command line the option") {
    o.threads = 1025;
    CHECK_THROWS_WITH(CheckContextOf(o, "certify"), Catch::StartsWith("certify: --threads is 1025"));
    CHECK_THROWS_WITH(CheckContextOf(o, "check", OptionNames::kPython),
                      Catch::StartsWith("check: threads is 1025"));
  }
  SECTION("scale") {
    o.scale = 0.0;
    CHECK_THROWS_WITH(CheckContextOf(o, "check"), "check: --scale is 0, but must be finite and > 0");
  }
  SECTION("one message for a claim that is not registered") {
    o.claims = {"lemma:nope"};
    CHECK_THROWS_WITH(CheckContextOf(o, "check"),
                      Catch::StartsWith("check: --claims 'lemma:nope' is not a registered check "
                                        "(registered: ") &&
                          Catch::Contains(checks::kSatFuncLabel));
    CHECK_THROWS_WITH(CheckContextOf(o, "check", OptionNames::kPython),
                      Catch::StartsWith("check: claims 'lemma:nope' is not a registered check"));
  }
  SECTION("a perturbation of a claim that does not run") {
    o.claims = {checks::kSatFuncLabel};
    o.perturb = {std::string(checks::kUnitBallLabel) + "=0.5"};
    CHECK_THROWS_AS(CheckContextOf(o, "check"), InputError);
    o.perturb = {std::string(checks::kSatFuncLabel) + "=0.5"};
    CHECK(CheckContextOf(o, "check").perturb.at(checks::kSatFuncLabel) == 0.5);
  }
}

TEST_CASE("RunChecksInTurnEqualsOneRunChecksCall", "[cli][options]") {
  // Two matrix lemmas: they need no plant (seeded random instances).
  CheckOptions o;
  o.claims = {checks::kMatrixInverseLabel, checks::kSatFuncLabel};
  o.scale = 0.05;
  o.threads = 1;
  checks::CheckContext ctx = CheckContextOf(o, "check");
  ctx.seed = 7;
  std::vector<std::string> before;
  std::size_t after = 0;
  boundcheck::report::CheckTurnHooks hooks;
  hooks.before = [&](std::size_t i, std::size_t n, const std::string& label) {
    CHECK(n == 2);
    CHECK(i == before.size());
    before.push_back(label);
  };
  hooks.after = [&](const checks::CheckResult&) { ++after; };
  const checks::RunReport turn = boundcheck::report::RunChecksInTurn(ctx, o.claims, hooks);
  const checks::RunReport one = checks::RunChecks(ctx, o.claims);
  CHECK(after == 2);
  REQUIRE(turn.results.size() == one.results.size());
  for (std::size_t i = 0; i < one.results.size(); ++i) {
    INFO(one.results[i].claim);
    CHECK(before[i] == one.results[i].claim);  // registry order
    CHECK(turn.results[i].claim == one.results[i].claim);
    CHECK(turn.results[i].verdict == one.results[i].verdict);
    CHECK(turn.results[i].observed == one.results[i].observed);
    CHECK(turn.results[i].notes == one.results[i].notes);
    CHECK(turn.results[i].familywise == one.results[i].familywise);
  }
  CHECK(turn.familywise.family_size == one.familywise.family_size);
}

TEST_CASE("EverySubcommandIsInTheOneListAndOnlyTheMonteCarloOnesSplit", "[cli]") {
  CLI::App app;
  boundcheck::cli::Action action;
  boundcheck::cli::RegisterCommands(app, action);
  std::set<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    names.insert(sub->get_name());
  }
  CHECK(names == std::set<std::string>{"bounds", "plan", "simulate", "check", "certify", "summary",
                                       "merge", "sweep", "ledger"});
  for (const std::string& name : names) {
    INFO(name);
    CHECK(boundcheck::cli::SplitsOverRanks(name) ==
          (name == "simulate" || name == "check" || name == "certify"));
  }
}

TEST_CASE("OptionPairsAreRefusedByTheParserWithTheirReasonAndNothingWritten", "[cli][options]") {
  TempDir tmp;
  const std::string save = (tmp / "s.h5").string();
  const std::string out = " --out " + (tmp / "rep").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"check " + kPlant + " --shard 1/2",
       "check: --shard is given without --save (the part is only useful merged)"},
      {"check " + kPlant + " --save " + save,
       "check: --save is given without --shard (use --shard 1/1 for one part)"},
      {"certify " + kPlant + out + " --shard 1/2", "certify: --shard is given without --save"},
      {"certify " + kPlant + out + " --save " + save, "certify: --save is given without --shard"},
      {"simulate " + kPlant + " --shard 1/2", "simulate: --shard is given without --save"},
      {"simulate " + kPlant + " --trials-from 0 --shard 1/2 --save " + save,
       "simulate: --trials-from/--trials-to and --shard exclude each other"},
      {"simulate " + kPlant + " --uncontrolled --frozen",
       "simulate: --uncontrolled and --frozen exclude each other"},
      {"sweep " + kPlant + " --set controller.u_max=2.4,2.5 --csv --json",
       "sweep: --csv and --json exclude each other"},
      {"sweep " + kPlant + " --set controller.u_max=2.4,2.5 --plot a:b",
       "sweep: --plot is given without --out"},
      {"sweep " + kPlant + " --set controller.u_max=2.4,2.5 --out " + (tmp / "f.svg").string(),
       "sweep: --out is given without --plot"},
  };
  for (const auto& [args, expect] : cases) {
    INFO(args);
    const Run r = RunBoundcheck(args, "BOUNDCHECK_PROGRESS=off");
    INFO(r.out << r.err);
    CHECK(r.rc == 2);
    CHECK(r.err.find(expect) != std::string::npos);
    CHECK(r.out.empty());
    CHECK(std::filesystem::is_empty(tmp.path()));
  }
}

TEST_CASE("ClaimsAreReadOneWayByCheckAndCertify", "[cli][options]") {
  TempDir tmp;
  const std::string out = " --out " + (tmp / "rep").string();
  // One message for an unregistered claim.
  for (const std::string& command : {"check " + kPlant, "certify " + kPlant + out}) {
    const std::string name = command.substr(0, command.find(' '));
    const Run r = RunBoundcheck(command + " --claims lemma:nope", "BOUNDCHECK_PROGRESS=off");
    CHECK(r.rc == 2);
    CHECK(r.err.find(name + ": --claims 'lemma:nope' is not a registered check (registered: ") !=
          std::string::npos);
    // An empty list is refused rather than read as "every claim".
    const Run empty = RunBoundcheck(command + " --claims ''", "BOUNDCHECK_PROGRESS=off");
    CHECK(empty.rc == 2);
    CHECK(empty.err.find("--claims is an empty list") != std::string::npos);
  }
  CHECK(!std::filesystem::exists(tmp / "rep"));
  // Spaces after the commas are dropped, and a claim named twice runs once.
  const Run r = RunBoundcheck("check " + kPlant + " --claims '" + checks::kSatFuncLabel + ", " +
                                  checks::kSatFuncLabel + "' --scale 0.05 --threads 1 --json",
                              "BOUNDCHECK_PROGRESS=off");
  REQUIRE(r.rc == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  REQUIRE(j.at("checks").size() == 1);
  CHECK(j["checks"][0]["claim"] == checks::kSatFuncLabel);
}

}  // namespace
}  // namespace check_run_test
