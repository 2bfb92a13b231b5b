#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Dense>

#include "checks/adversarial_search.h"
#include "checks/random.h"

namespace boundcheck::checks {
namespace adversarial_search_test {
namespace {

// A concave objective on [-1, 1]^2 with its maximum 1 inside the box, at (0.3, -0.6).
double Bump(const Eigen::VectorXd& z) {
  return 1.0 - (z(0) - 0.3) * (z(0) - 0.3) - 2.0 * (z(1) + 0.6) * (z(1) + 0.6);
}

TEST_CASE("BestUniformSamplesKeepsTheLargestValuesLargestFirst", "[adversarial-search]") {
  std::vector<double> seen;
  const SearchObjective f = [&](const Eigen::VectorXd& z) {
    const double v = Bump(z);
    seen.push_back(v);
    return v;
  };
  PortableRng rng(7);
  const std::vector<SearchPoint> best = BestUniformSamples(f, 2, rng, 500, 4);
  REQUIRE(seen.size() == 500);
  REQUIRE(best.size() == 4);
  std::vector<double> sorted = seen;
  std::sort(sorted.begin(), sorted.end(), std::greater<>());
  for (int i = 0; i < 4; ++i) {
    CHECK(best[i].value == sorted[i]);
    CHECK(Bump(best[i].z) == best[i].value);
    CHECK(best[i].z.cwiseAbs().maxCoeff() <= 1.0);
  }
  // The same seed draws the same points.
  PortableRng again(7);
  const std::vector<SearchPoint> repeat = BestUniformSamples(Bump, 2, again, 500, 4);
  for (int i = 0; i < 4; ++i) CHECK(repeat[i].z == best[i].z);
  // Fewer samples than kept points: all of them, largest first.
  PortableRng few(7);
  const std::vector<SearchPoint> three = BestUniformSamples(Bump, 2, few, 3, 4);
  REQUIRE(three.size() == 3);
  CHECK(three[0].value >= three[1].value);
  CHECK(three[1].value >= three[2].value);
}

TEST_CASE("RefineFromStartsReachesTheMaximumInTheBoxAndTheMinimumUnbounded",
          "[adversarial-search]") {
  double best = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd arg;
  std::int64_t evaluations = 0;
  const SearchObjective tracked = [&](const Eigen::VectorXd& z) {
    ++evaluations;
    const double v = Bump(z);
    if (v > best) {
      best = v;
      arg = z;
    }
    return v;
  };
  LocalSearchOptions o;
  o.method = LocalSearchOptions::Method::kSubplex;
  o.max_evaluations = 400;
  o.xtol_rel = 1e-12;
  o.ftol_rel = 1e-15;
  o.initial_step = 0.1;
  RefineFromStarts(tracked, {Eigen::Vector2d(-0.9, 0.9), Eigen::Vector2d(0.9, 0.9)}, o);
  CHECK(evaluations <= 800);
  CHECK(best == Approx(1.0).margin(1e-9));
  CHECK(arg(0) == Approx(0.3).margin(1e-4));
  CHECK(arg(1) == Approx(-0.6).margin(1e-4));

  // The box binds: the maximum of z_0 + z_1 over [-1, 1]^2 is at the corner (1, 1).
  double corner = -1.0;
  RefineFromStarts(
      [&](const Eigen::VectorXd& z) {
        corner = std::max(corner, z.sum());
        return z.sum();
      },
      {Eigen::Vector2d(0.0, 0.0)}, o);
  CHECK(corner == Approx(2.0).margin(1e-6));
  CHECK(corner <= 2.0);

  // Unbounded minimisation with Nelder-Mead finds a minimum outside [-1, 1].
  LocalSearchOptions nm;
  nm.method = LocalSearchOptions::Method::kNelderMead;
  nm.max_evaluations = 2000;
  nm.xtol_rel = 1e-10;
  nm.initial_step = 0.5;
  nm.unit_box = false;
  nm.maximise = false;
  double low = std::numeric_limits<double>::infinity();
  Eigen::VectorXd at;
  RefineFromStarts(
      [&](const Eigen::VectorXd& z) {
        const double v = (z - Eigen::Vector2d(3.0, -4.0)).squaredNorm();
        if (v < low) {
          low = v;
          at = z;
        }
        return v;
      },
      {Eigen::Vector2d(0.0, 0.0)}, nm);
  CHECK(low < 1e-8);
  CHECK(at(0) == Approx(3.0).margin(1e-3));
}

TEST_CASE("RefineFromStartsGivesNloptTheStatedValueForANonFiniteObjective",
          "[adversarial-search]") {
  // Maximise z_0 over the box, with the objective NaN for z_0 > 0.5. Told that a
  // non-finite value is poor (-1e300), Subplex climbs to the edge of the finite
  // region and stays there; told that it is huge (+1e300), it heads into the NaN
  // region and spends more of its evaluations there.
  LocalSearchOptions o;
  o.max_evaluations = 300;
  o.xtol_rel = 1e-12;
  o.initial_step = 0.1;
  const auto run = [&o](double non_finite, double* best_finite) {
    o.non_finite_value = non_finite;
    std::int64_t nan_calls = 0;
    *best_finite = -std::numeric_limits<double>::infinity();
    RefineFromStarts(
        [&](const Eigen::VectorXd& z) {
          if (z(0) > 0.5) {
            ++nan_calls;
            return std::numeric_limits<double>::quiet_NaN();
          }
          *best_finite = std::max(*best_finite, z(0));
          return z(0);
        },
        {Eigen::Vector2d(0.0, 0.0)}, o);
    return nan_calls;
  };
  double best_poor = 0.0, best_huge = 0.0;
  const std::int64_t nan_poor = run(-1e300, &best_poor);
  const std::int64_t nan_huge = run(1e300, &best_huge);
  CHECK(best_poor <= 0.5);
  CHECK(best_poor > 0.45);
  CHECK(nan_huge > nan_poor);
}

}  // namespace
}  // namespace adversarial_search_test
}  // namespace boundcheck::checks
