// checks/random.h: the portable generators of the checks.
#include <catch2/catch.hpp>

#include <array>
#include <cstdint>

#include "checks/random.h"
#include "lib/sim/philox.h"

namespace boundcheck::checks {
namespace random_test {
namespace {

TEST_CASE("PhiloxEngineIsPhiloxAtCounterBlockZeroZeroTag", "[random]") {
  const std::uint64_t seed = 0x0123'4567'89ab'cdefull;
  PhiloxEngine engine(seed);
  for (std::uint64_t block = 0; block < 3; ++block) {
    std::uint32_t out[4];
    sim::Philox4x32(static_cast<std::uint32_t>(block), 0u, 0u, 0x8000'0000u,
                    static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    out);
    CHECK(engine() == ((static_cast<std::uint64_t>(out[0]) << 32) | out[1]));
    CHECK(engine() == ((static_cast<std::uint64_t>(out[2]) << 32) | out[3]));
  }
}

TEST_CASE("PhiloxRngIsAFunctionOfItsSeed", "[random]") {
  PhiloxRng a(StreamSeed(7, "assump:bmsb", 3)), b(StreamSeed(7, "assump:bmsb", 3));
  PhiloxRng c(StreamSeed(7, "assump:bmsb/certificate", 3));
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const double x = a.Uniform01();
    CHECK(x == b.Uniform01());
    CHECK(x > 0.0);
    CHECK(x < 1.0);
    differs = differs || x != c.Uniform01();
  }
  CHECK(differs);  // another label, another stream
}

TEST_CASE("UniformIntCoversItsRangeEvenly", "[random]") {
  // 6000 draws on {1, ..., 3}: each count is Binomial(6000, 1/3), sd ~ 36.5; a band of
  // 6 sd fails by chance with probability ~1e-8 (and the draws are fixed by the seed).
  constexpr int kDraws = 6000;
  constexpr int kBand = 220;
  PhiloxRng rng(StreamSeed(1, "test", 0));
  std::array<int, 3> counts{};
  for (int i = 0; i < kDraws; ++i) {
    const std::int64_t v = rng.UniformInt(1, 3);
    REQUIRE(v >= 1);
    REQUIRE(v <= 3);
    ++counts[static_cast<std::size_t>(v - 1)];
  }
  for (int c : counts) CHECK(std::abs(c - kDraws / 3) < kBand);
  CHECK(rng.UniformInt(5, 5) == 5);
}

TEST_CASE("NormalDrawsHaveUnitVariance", "[random]") {
  // Mean and variance of 20000 draws: standard errors 0.007 and 0.01; bands of 5 of them.
  constexpr int kDraws = 20000;
  PhiloxRng rng(StreamSeed(2, "test", 1));
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < kDraws; ++i) {
    const double z = rng.Normal();
    sum += z;
    sum2 += z * z;
  }
  CHECK(std::abs(sum / kDraws) < 0.035);
  CHECK(std::abs(sum2 / kDraws - 1.0) < 0.05);
}

}  // namespace
}  // namespace random_test
}  // namespace boundcheck::checks
