// theorem:stability-bound-all-epsilon on the informative corner
// (reports/plants/informative-corner.toml, docs/bmsb-certificate.md section 13): the first
// plant on which the check reaches block times where the bound is within 1 of its limit.
#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include "checks/claim_labels.h"
#include "checks/registry.h"
#include "lib/plant_file.h"
#include "tests/test_support.h"

namespace boundcheck::checks {
namespace bmsb_corner_test {
namespace {

TEST_CASE("TheTheoremIsCheckedPastTheFirstInformativeTauOnTheCorner",
          "[theorem:stability-bound-all-epsilon][assump:bmsb]") {
  Problem problem = LoadPlantFile(testing::CommittedPlant("informative-corner.toml"));
  // A shorter horizon than the plant's 10^6 steps that still reaches past tau_inf = 2.2e5
  // (the grid's 316228 and the horizon 400000): the test costs 0.4 of the plant's run.
  problem.simulation.horizon = 400000;
  CheckContext ctx;
  ctx.problem = &problem;
  ctx.seed = 1;
  ctx.threads = 1;
  const CheckResult r = RunCheck(ctx, kStabilityAllEpsilonLabel);
  INFO(r.notes);
  CHECK(r.verdict == Verdict::kPass);
  // The reported (smallest-slack) tau is one past tau_inf: the bound there is within 1
  // of its limit ln(2/delta) + ln N3 = 5.34, and it is about 11 times the simulated
  // (1 - delta)-quantile of |Xbar_tau| (about 0.48).
  CHECK(r.bound < 6.35);
  CHECK(r.bound > 5.3);
  CHECK(r.slack > 5.0);
  CHECK(r.slack < 20.0);
  const auto at = r.notes.find("informative regime: the bound is within 1 of its limit 5.34");
  REQUIRE(at != std::string::npos);
  CHECK(r.notes.find("2 block times past it, bound / (1-delta)-quantile >= ", at) !=
        std::string::npos);
  CHECK(r.notes.find("tau = 400000: bound 5.34", at) != std::string::npos);

  // The negative control: a factor that puts the bound below the simulated quantile at
  // those block times FAILs there.
  ctx.perturb[kStabilityAllEpsilonLabel] = 0.05;
  const CheckResult low = RunCheck(ctx, kStabilityAllEpsilonLabel);
  CHECK(low.verdict == Verdict::kFail);
}

}  // namespace
}  // namespace bmsb_corner_test
}  // namespace boundcheck::checks
