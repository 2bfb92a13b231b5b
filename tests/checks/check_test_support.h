#pragma once
// Helpers shared by the check tests (tests/checks/): the plants they run the
// checks on and the context that sets each test file's seed and effort.
#include <cstdint>
#include <string>

#include <Eigen/Dense>

#include "checks/check.h"
#include "lib/plant_file.h"
#include "lib/problem.h"

namespace boundcheck::testing {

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

}  // namespace boundcheck::testing
