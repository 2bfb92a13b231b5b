#pragma once
// Helpers shared by the check tests (tests/checks/): the plants they run the
// checks on, the context that sets each test file's seed and effort, the rows
// of their tables of checks, what a deterministic check's verdict must say and
// that a check's result does not depend on the number of threads.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>

#include <Eigen/Dense>

#include "checks/check.h"
#include "checks/matrix_lemma_checks.h"
#include "lib/plant_file.h"
#include "lib/problem.h"

namespace boundcheck::testing {

// A statistical (kProbability) result with the given verdict and p-values, for the
// family-wise control and verdict tests.
inline checks::CheckResult StatisticalResult(const std::string& claim, checks::Verdict verdict,
                                             double p_fail, double p_pass) {
  checks::CheckResult r;
  r.claim = claim;
  r.kind = checks::ClaimKind::kProbability;
  r.verdict = verdict;
  r.p_fail = p_fail;
  r.p_pass = p_pass;
  return r;
}

// The project's example plant, reports/plants/example.toml, as committed.
inline Problem ExamplePlantFile() {
  return LoadPlantFile(std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/example.toml");
}

// A scalar plant on which the theorem's assumptions can hold: A = 0.9, B = 1,
// W ~ N(0, 0.01), u_max = 1, C = 0.4, kappa = 1 (given), (Abar_0, Bbar_0) = (0.5, 0.5).
// No BMSB constants and the default delta: a test that needs them sets them.
inline Problem ScalarTestPlant() {
  Problem p;
  p.name = "scalar";
  p.A = Eigen::MatrixXd::Constant(1, 1, 0.9);
  p.B = Eigen::MatrixXd::Constant(1, 1, 1.0);
  p.x0 = Eigen::VectorXd::Constant(1, 1.0);
  p.Sigma_W = Eigen::MatrixXd::Constant(1, 1, 0.01);
  p.u_max = 1.0;
  p.C = 0.4;
  p.kappa = 1;
  p.kappa_given = true;
  p.A0 = Eigen::MatrixXd::Constant(1, 1, 0.5);
  p.B0 = Eigen::MatrixXd::Constant(1, 1, 0.5);
  return p;
}

// The context a check test runs in: PROBLEM, a seed of the test file's own and
// SIZE_SCALE times the default trial counts and search budgets, one thread.
inline checks::CheckContext TestContext(const Problem* problem, std::uint64_t seed,
                                        double size_scale) {
  checks::CheckContext ctx;
  ctx.problem = problem;
  ctx.seed = seed;
  ctx.size_scale = size_scale;
  return ctx;
}

// A check as the test tables hold it (the registry's checks/registry.h keeps a
// std::function; the tests name the check functions themselves).
using CheckFn = checks::CheckResult (*)(const checks::CheckContext&);

// A row of a test's table of checks: the paper label a check reports as its
// claim, and the check.
struct LabelledCheck {
  const char* label;
  CheckFn run;
};

// Runs RUN in CTX and again with THREADS threads: the result does not depend on
// the number of threads (the same JSON). Returns the first result.
inline checks::CheckResult CheckSameResultOnThreads(CheckFn run, checks::CheckContext ctx,
                                                    int threads) {
  const checks::CheckResult first = run(ctx);
  ctx.threads = threads;
  CHECK(ToJson(first) == ToJson(run(ctx)));
  return first;
}

// The verdict of a deterministic (adversarial-search) check that found no
// violation: PASS under LABEL, with no violating point, after more than 1000
// evaluations. Several bounds are attained: slack 1 up to rounding.
inline void CheckDeterministicPass(const checks::CheckResult& r, const std::string& label) {
  CHECK(r.claim == label);
  CHECK(r.kind == checks::ClaimKind::kDeterministic);
  CHECK(r.verdict == checks::Verdict::kPass);
  CHECK(r.violations == 0);
  CHECK(r.slack >= 1.0 - checks::kDeterministicRelativeTolerance);
  CHECK(r.trials > 1000);
  CHECK(!r.violating_point.has_value());
}

// The verdict of a deterministic check whose bound was scaled by FACTOR below
// the worst case its search finds: FAIL, with the violating point, its note and
// the violating trials.
inline void CheckDeterministicFailure(const checks::CheckResult& r, double factor) {
  CHECK(r.verdict == checks::Verdict::kFail);
  CHECK(r.violations > 0);
  CHECK(r.perturb_factor == factor);
  CHECK(r.slack < 1.0);
  CHECK(r.observed > r.bound);
  REQUIRE(r.violating_point.has_value());
  CHECK(!r.violating_point_note.empty());
  CHECK(!r.violation_trials.empty());
}

}  // namespace boundcheck::testing
