#pragma once
// Shared by the simulator tests: bit-for-bit comparison of two Results and a set
// of bound curves that some trials violate.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <vector>

#include "lib/sim/simulator.h"

namespace boundcheck::sim::testing {

inline bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}
inline bool SameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(double)) == 0);
}

inline void RequireIdentical(const Result& a, const Result& b) {
  REQUIRE(a.trials_from == b.trials_from);
  REQUIRE(a.trials_to == b.trials_to);
  CHECK(a.t_grid == b.t_grid);
  CHECK(a.tau_grid == b.tau_grid);
  CHECK(SameBits(a.state_norm, b.state_norm));
  CHECK(SameBits(a.subsampled_norm, b.subsampled_norm));
  CHECK(SameBits(a.estimation_error, b.estimation_error));
  CHECK(SameBits(a.max_control_norm, b.max_control_norm));
  REQUIRE(a.violations.size() == b.violations.size());
  for (std::size_t c = 0; c < a.violations.size(); ++c) {
    CHECK(a.violations[c].first_violation == b.violations[c].first_violation);
    CHECK(a.violations[c].violating_trials == b.violations[c].violating_trials);
  }
}

inline std::vector<BoundCurve> SomeBounds() {
  return {BoundCurve::Constant("x<=3.5", BoundQuantity::kStateNorm, 5, 3.5),
          BoundCurve::FromFunction("xbar<=2+log", BoundQuantity::kSubsampledStateNorm, 2,
                                   [](std::int64_t tau) { return 2.0 + std::log(1.0 + tau); }),
          BoundCurve::FromFunction("theta<=2/sqrt(t)", BoundQuantity::kEstimationError, 3,
                                   [](std::int64_t t) { return 2.0 / std::sqrt(double(t)); })};
}

}  // namespace boundcheck::sim::testing
