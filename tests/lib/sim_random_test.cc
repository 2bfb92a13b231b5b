// Random streams and variates of lib/sim: Philox against Random123, the
// elementary functions against libm, and the laws by Kolmogorov-Smirnov tests.
#include <catch2/catch.hpp>

#include <Random123/philox.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

#include "lib/sim/philox.h"
#include "lib/sim/random_stream.h"
#include "lib/sim/variates.h"

namespace boundcheck::sim {
namespace sim_random_test {
namespace {

// Asymptotic Kolmogorov-Smirnov critical value at alpha = 1e-3:
// sqrt(-ln(alpha/2)/2) / sqrt(N). Fixed seeds: the tests are deterministic, and
// a correct generator fails one with probability 1e-3 over the choice of seed.
constexpr double kKsCoefficientAlpha1e3 = 1.9495;
// LogPositive and SinCosAngle are accurate to a few ulp.
constexpr double kElementaryRelTol = 8e-16;

double KsStatistic(std::vector<double> x, const std::function<double(double)>& cdf) {
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double d = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double f = cdf(x[i]);
    d = std::max({d, (static_cast<double>(i) + 1.0) / n - f, f - static_cast<double>(i) / n});
  }
  return d;
}

TEST_CASE("PhiloxMatchesRandom123BitForBit", "[sim][random]") {
  r123::Philox4x32 reference;
  const std::uint32_t cases[4][6] = {{0, 0, 0, 0, 0, 0},
                                     {0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu},
                                     {0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u, 0xa4093822u, 0x299f31d0u},
                                     {17, 1u << 24, 5, 0, 1, 0}};
  for (const auto& c : cases) {
    r123::Philox4x32::ctr_type ctr = {{c[0], c[1], c[2], c[3]}};
    r123::Philox4x32::key_type key = {{c[4], c[5]}};
    const auto expected = reference(ctr, key);
    std::uint32_t out[4];
    Philox4x32(c[0], c[1], c[2], c[3], c[4], c[5], out);
    for (int r = 0; r < 4; ++r) CHECK(out[r] == expected.v[r]);
    // The lane form gives the same words in every lane.
    std::uint32_t lo[8], hi[8], lanes[4][8];
    for (int l = 0; l < 8; ++l) lo[l] = c[2] + static_cast<std::uint32_t>(l), hi[l] = c[3];
    PhiloxLanes<8>(c[0], c[1], lo, hi, c[4], c[5], lanes);
    for (int l = 0; l < 8; ++l) {
      std::uint32_t one[4];
      Philox4x32(c[0], c[1], lo[l], hi[l], c[4], c[5], one);
      for (int r = 0; r < 4; ++r) CHECK(lanes[r][l] == one[r]);
    }
  }
}

TEST_CASE("StreamDependsOnSeedTrialStepAndBlockOnly", "[sim][random]") {
  const TrialStream a(7, 3), b(7, 3), c(8, 3), d(7, 4);
  std::uint32_t wa[4], wb[4], wc[4], wd[4], we[4];
  a.Block(1000, 0, wa);
  b.Block(1000, 0, wb);
  c.Block(1000, 0, wc);
  d.Block(1000, 0, wd);
  a.Block(1000, 1, we);
  CHECK(std::equal(wa, wa + 4, wb));
  CHECK(!std::equal(wa, wa + 4, wc));
  CHECK(!std::equal(wa, wa + 4, wd));
  CHECK(!std::equal(wa, wa + 4, we));
}

TEST_CASE("LogPositiveAgreesWithStdLog", "[sim][random]") {
  const TrialStream s(11, 0);
  for (int k = 0; k < 20000; ++k) {
    std::uint32_t w[4];
    s.Block(k, 0, w);
    const double u = Uniform53(w[0], w[1]);
    const double x = std::ldexp(u, static_cast<int>(w[2] % 200) - 100);
    const double ref = std::log(x);
    CHECK(std::abs(LogPositive(x) - ref) <= kElementaryRelTol * std::max(1.0, std::abs(ref)));
  }
  CHECK(LogPositive(1.0) == 0.0);
  CHECK(LogPositive(0x1p-53) == Approx(-53.0 * std::log(2.0)).epsilon(1e-15));
}

TEST_CASE("SinCosAngleAgreesWithLibm", "[sim][random]") {
  const std::uint32_t special[] = {0u, 1u, 0x3fffffffu, 0x40000000u, 0x7fffffffu, 0x80000000u,
                                   0xbfffffffu, 0xc0000000u, 0xfffffffeu, 0xffffffffu};
  std::vector<std::uint32_t> ws(std::begin(special), std::end(special));
  const TrialStream s(12, 0);
  for (int k = 0; k < 20000; ++k) {
    std::uint32_t w[4];
    s.Block(k, 0, w);
    ws.push_back(w[0]);
  }
  for (std::uint32_t w : ws) {
    const double phi = 2.0 * M_PI * (static_cast<double>(w) + 0.5) * 0x1p-32;
    double c, sn;
    SinCosAngle(w, &c, &sn);
    // The angle itself is rounded (phi up to 2 pi): allow 4 ulp of 2 pi.
    CHECK(std::abs(c - std::cos(phi)) < 4.0 * 2.0 * M_PI * 2.3e-16);
    CHECK(std::abs(sn - std::sin(phi)) < 4.0 * 2.0 * M_PI * 2.3e-16);
  }
}

TEST_CASE("BoxMullerNormalsPassKolmogorovSmirnov", "[sim][random]") {
  const TrialStream s(2024, 5);
  std::vector<double> z0, z1;
  const int n = 50000;
  for (int k = 0; k < n; ++k) {
    std::uint32_t w[4];
    s.Block(k, 0, w);
    double a, b;
    BoxMuller(w[0], w[1], w[2], &a, &b);
    z0.push_back(a);
    z1.push_back(b);
  }
  const boost::math::normal_distribution<> N01;
  const auto cdf = [&](double x) { return boost::math::cdf(N01, x); };
  const double crit = kKsCoefficientAlpha1e3 / std::sqrt(static_cast<double>(n));
  CHECK(KsStatistic(z0, cdf) < crit);
  CHECK(KsStatistic(z1, cdf) < crit);
  // Independence of the pair: the sample correlation is O(1/sqrt(n)).
  double sxy = 0.0;
  for (int k = 0; k < n; ++k) sxy += z0[k] * z1[k];
  CHECK(std::abs(sxy / n) < 4.0 / std::sqrt(static_cast<double>(n)));
}

TEST_CASE("ExcitationIsUniformOnTheBall", "[sim][random][assump:exciting-noise]") {
  const double C = 0.4;
  const int n = 40000;
  const double crit = kKsCoefficientAlpha1e3 / std::sqrt(static_cast<double>(n));
  for (int m : {1, 2, 3}) {
    const StepLayout layout = StepLayout::For(2, m, true);
    const TrialStream s(99, static_cast<std::int64_t>(m));
    std::vector<double> radius, first;
    std::vector<std::uint32_t> words(4 * static_cast<std::size_t>(layout.blocks));
    for (int k = 0; k < n; ++k) {
      s.MainWords(k, layout.blocks, words.data());
      double v[3];
      ExcitationFromWords(words.data(), layout, C, v);
      double r2 = 0.0;
      for (int i = 0; i < m; ++i) r2 += v[i] * v[i];
      REQUIRE(std::sqrt(r2) <= C);
      radius.push_back(std::sqrt(r2));
      first.push_back(v[0]);
    }
    // |V| / C has cdf r^m on [0, 1].
    CHECK(KsStatistic(radius, [&](double r) { return std::pow(std::clamp(r / C, 0.0, 1.0), m); }) < crit);
    if (m == 1) {
      CHECK(KsStatistic(first, [&](double x) { return std::clamp((x + C) / (2 * C), 0.0, 1.0); }) < crit);
    }
  }
}

TEST_CASE("StudentTFactorGivesScaledStudentTMarginal", "[sim][random][assump:disturbance]") {
  // W = z sqrt((nu - 2)/Q): W sqrt(nu / (nu - 2)) ~ t_nu, Var W = 1.
  const double nu = 5.0;
  const TrialStream s(31, 2);
  const StepLayout layout = StepLayout::For(1, 1, false);
  const int n = 40000;
  std::vector<double> t;
  std::vector<std::uint32_t> words(4 * static_cast<std::size_t>(layout.blocks));
  for (int k = 0; k < n; ++k) {
    s.MainWords(k, layout.blocks, words.data());
    double z;
    StandardNormalsFromWords(words.data(), 1, &z);
    t.push_back(z * StudentTFactor(s, k, nu) * std::sqrt(nu / (nu - 2.0)));
  }
  const boost::math::students_t_distribution<> T(nu);
  CHECK(KsStatistic(t, [&](double x) { return boost::math::cdf(T, x); }) <
        kKsCoefficientAlpha1e3 / std::sqrt(static_cast<double>(n)));
}

}  // namespace
}  // namespace sim_random_test
}  // namespace boundcheck::sim
