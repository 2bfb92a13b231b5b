// Tests of the fast evaluation of the BMSB certificate search (issue 29, item 3;
// bounds/detail/bmsb_fast.h): the error bounds it relies on, the enclosure of the exact
// certificate's p, and that OptimiseBmsb with target_monotone_in_p finds the same
// certificates as without it, also when the fallback is taken. Cost: ~1 s.

#include <cmath>
#include <limits>
#include <random>
#include <tuple>

#include <boost/math/special_functions/erf.hpp>
#include <catch2/catch.hpp>

#include "bounds/bmsb.h"
#include "bounds/detail/bmsb_fast.h"

namespace boundcheck::bounds {
namespace bmsb_fast_test {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// plant3x2 (bench/plants/): lambda_min(Sigma_W) = 0.01, m = 2, C = 0.4, D = 2.6, kappa = 2.
const BmsbPlant kPlant{0.01, 2, 0.4, 2.6, 2};

// Every number of a certificate, for a bit-for-bit comparison.
auto NumbersOf(const BmsbCertificate& c) {
  return std::make_tuple(c.k, c.gamma_x, c.gamma_u, c.p, c.p_upper, c.error_accounted,
                         c.max_error_accounted, c.cells, c.b_lo, c.b_hi, c.min_cell_width);
}
void RequireSameCertificate(const BmsbCertificate& a, const BmsbCertificate& b) {
  CHECK(NumbersOf(a) == NumbersOf(b));
}

void RequireSameOptimum(const BmsbOptimum& fast, const BmsbOptimum& exact) {
  CHECK(fast.target == exact.target);
  RequireSameCertificate(fast.best, exact.best);
  REQUIRE(fast.best_per_k.size() == exact.best_per_k.size());
  for (std::size_t i = 0; i < fast.best_per_k.size(); ++i) {
    RequireSameCertificate(fast.best_per_k[i], exact.best_per_k[i]);
    CHECK(fast.target_per_k[i] == exact.target_per_k[i]);
  }
  // The same search: the same points in the same order, with the same targets.
  REQUIRE(fast.log.size() == exact.log.size());
  for (std::size_t i = 0; i < fast.log.size(); ++i) {
    CHECK(fast.log[i].gamma_x == exact.log[i].gamma_x);
    CHECK(fast.log[i].gamma_u == exact.log[i].gamma_u);
    CHECK(fast.log[i].target == exact.log[i].target);
    CHECK(fast.log[i].p <= exact.log[i].p);  // a fast step logs the lower end
  }
}

// A T_0-shaped target (non-increasing in p, reading k, gammas and p only), rounded up
// to an integer as T_0 is.
double T0Like(const BmsbCertificate& c) {
  if (!(c.p > 0.0)) return std::numeric_limits<double>::infinity();
  const double log_det_inv = -6.0 * std::log(c.gamma_x) - 4.0 * std::log(c.gamma_u);
  return std::ceil(10.0 * c.k / (c.p * c.p) *
                   (std::log(20.0) + 10.0 * std::log(10.0 / c.p) + log_det_inv));
}

}  // namespace

TEST_CASE("TheFastErfcEnclosesBoostsValue", "[assump:bmsb]") {
  // PhicForTest: Phic as CertifyBmsb computes it (Boost, long double) inside the fast
  // enclosure; the distance of std::erfc to Boost is measured and must stay well inside
  // the stated bound (32 ulp): at most 8 ulp here (4 measured on glibc 2.36).
  double worst_ulps = 0.0;
  for (int i = 0; i <= 200000; ++i) {
    const double x = -12.0 + 52.0 * i / 200000.0;
    const detail::PhicBounds b = detail::PhicForTest(x);
    INFO("x = " << x);
    REQUIRE(b.lo <= b.exact);
    REQUIRE(b.exact <= b.hi);
    const double z = x / std::sqrt(2.0);
    if (b.exact > 1e-300 && z < 26.5 && z > -6.0) {
      worst_ulps = std::max(worst_ulps, std::abs(std::erfc(z) - 2.0 * b.exact) / (2.0 * b.exact * kEps));
    }
  }
  CHECK(worst_ulps <= 8.0);
  // The exact shortcuts: Boost's erfc is exactly 0 from z = 27.3 on and exactly 2 up to
  // z = -6.
  for (int i = 0; i <= 2000; ++i) {
    CHECK(boost::math::erfc(27.3 + 0.01 * i) == 0.0);
    CHECK(boost::math::erfc(-6.0 - 0.01 * i) == 2.0);
  }
}

TEST_CASE("TheClosedFormBallTailEnclosesBoostsIbeta", "[assump:bmsb]") {
  for (int m = 2; m <= 8; ++m) {
    double worst = 0.0;
    for (int i = 1; i < 20000; ++i) {
      double rho = i / 20000.0;
      if (i > 19000) rho = 1.0 - std::pow(10.0, -4.0 - 12.0 * (i - 19000) / 1000.0);
      const detail::PhicBounds b = detail::BallTailForTest(rho, m);
      INFO("m = " << m << ", rho = " << rho);
      REQUIRE(b.lo <= b.exact);
      REQUIRE(b.exact <= b.hi);
      worst = std::max(worst, std::abs(0.5 * (b.lo + b.hi) - b.exact));
    }
    // Measured: <= 3.3 eps; the enclosure's half width is 8 (m + 2) eps + 8 eps P.
    CHECK(worst <= 4.0 * kEps);
  }
}

TEST_CASE("TheFastEnclosureHoldsTheExactP", "[assump:bmsb]") {
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int followed = 0;
  for (int t = 0; t < 24; ++t) {
    const int k = 2 + t % 6, m = t % 3 == 0 ? 3 : 2;
    const double gamma_x = 0.1 * std::exp(-8.0 * unit(rng));
    const double gamma_u = 0.4 * (0.02 + 0.9 * unit(rng));
    BmsbCertifyOptions options;
    options.count_block_starts = t % 4 == 1;
    options.unimodal_shift = t % 5 == 2;
    const BmsbCertificate exact = CertifyBmsb(k, gamma_x, gamma_u, 0.01, m, 0.4, 2.6, 2, options);
    const detail::PEnclosure fast =
        detail::CertifiedPEnclosure(k, gamma_x, gamma_u, 0.01, m, 0.4, 2.6, 2, options);
    INFO("k = " << k << ", gamma_x = " << gamma_x << ", gamma_u = " << gamma_u << ", m = " << m);
    CHECK(fast.lo <= exact.p);
    CHECK(exact.p <= fast.hi);
    if (fast.followed) {
      ++followed;
      // Followed: the enclosure is narrow (the T_0 plateau of ~1e-5 is what it must resolve).
      CHECK(fast.hi - fast.lo <= 1e-12);
    } else {
      CHECK(fast.lo == 0.0);
      CHECK(exact.p <= fast.hi);
    }
  }
  CHECK(followed >= 18);
}

TEST_CASE("TheFastSearchFindsTheSameCertificates", "[assump:bmsb]") {
  BmsbOptimiseOptions options;
  options.max_evaluations_per_k = 30;
  const BmsbOptimum exact = OptimiseBmsb(T0Like, kPlant, 2, 3, options);
  options.target_monotone_in_p = true;
  const BmsbOptimum fast = OptimiseBmsb(T0Like, kPlant, 2, 3, options);
  RequireSameOptimum(fast, exact);
  CHECK(exact.fast_evaluations == 0);
  CHECK(fast.fast_evaluations > static_cast<int>(fast.log.size()) / 2);
  // The exact certificates the fast search computes: its best per k, and fallbacks.
  CHECK(fast.exact_evaluations >= 2);
  CHECK(fast.exact_evaluations < static_cast<int>(fast.log.size()) / 4);
}

TEST_CASE("TheFastSearchFindsTheSameCertificatesForOtherForms", "[assump:bmsb]") {
  // m = 3 and the sharper forms (n_b = ceil((k-1)/kappa): two tails per cell; f = 1).
  BmsbOptimiseOptions options;
  options.max_evaluations_per_k = 10;
  options.certify.count_block_starts = true;
  options.certify.unimodal_shift = true;
  const BmsbPlant plant{0.01, 3, 0.4, 2.6, 2};
  const BmsbOptimum exact = OptimiseBmsb(T0Like, plant, 3, 4, options);
  options.target_monotone_in_p = true;
  const BmsbOptimum fast = OptimiseBmsb(T0Like, plant, 3, 4, options);
  RequireSameOptimum(fast, exact);
  CHECK(fast.fast_evaluations > static_cast<int>(fast.log.size()) / 2);
}

TEST_CASE("TheFastSearchFallsBackAtTheTargetsSteps", "[assump:bmsb]") {
  // A target that steps exactly at the p of the first point of the search: its fast
  // enclosure [lo, hi] straddles the step (target(lo) != target(hi)), so that point is
  // evaluated exactly; the search stays the same.
  BmsbOptimiseOptions options;
  options.max_evaluations_per_k = 9;
  const double sigma = std::sqrt(kPlant.lambda_min_Sigma_W);
  const double gamma_x = std::exp(std::log(0.3 * sigma));
  const double gamma_u = kPlant.C / (1.0 + std::exp(-std::log(0.3 / (1.0 - 0.3))));
  const double step = CertifyBmsb(2, gamma_x, gamma_u, kPlant.lambda_min_Sigma_W, kPlant.m,
                                  kPlant.C, kPlant.D, kPlant.kappa)
                          .p;
  const detail::PEnclosure around = detail::CertifiedPEnclosure(
      2, gamma_x, gamma_u, kPlant.lambda_min_Sigma_W, kPlant.m, kPlant.C, kPlant.D, kPlant.kappa);
  REQUIRE(around.followed);
  REQUIRE(around.lo < step);  // the enclosure has width: the step is inside it
  auto stepped = [&](const BmsbCertificate& c) { return (c.p >= step ? 1.0 : 2.0) + T0Like(c); };
  const BmsbOptimum exact = OptimiseBmsb(stepped, kPlant, 2, 2, options);
  options.target_monotone_in_p = true;
  const BmsbOptimum fast = OptimiseBmsb(stepped, kPlant, 2, 2, options);
  RequireSameOptimum(fast, exact);
  REQUIRE_FALSE(fast.log.empty());
  CHECK(fast.log.front().p == step);  // the first point was evaluated exactly
  CHECK(fast.exact_evaluations >= 2);  // that fallback and the best certificate
  CHECK(fast.fast_evaluations + fast.exact_evaluations >= static_cast<int>(fast.log.size()));
}

}  // namespace bmsb_fast_test
}  // namespace boundcheck::bounds
