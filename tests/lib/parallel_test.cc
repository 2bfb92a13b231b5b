// lib/parallel.h: the ranges tile [0, count) whatever the thread count, and an
// exception on any thread reaches the caller after every thread joined.
#include <catch2/catch.hpp>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "lib/errors.h"
#include "lib/parallel.h"

namespace parallel_test {
namespace {

using boundcheck::ParallelFor;

TEST_CASE("ParallelForTilesTheRangeOnceWhateverTheThreadCount", "[parallel]") {
  for (int threads : {1, 2, 3, 7, 64}) {
    for (std::int64_t count : {0, 1, 5, 1000}) {
      std::vector<int> hits(static_cast<std::size_t>(count), 0);
      ParallelFor(count, threads, [&](std::int64_t b, std::int64_t e) {
        REQUIRE(b < e);
        for (std::int64_t i = b; i < e; ++i) ++hits[static_cast<std::size_t>(i)];
      });
      for (int h : hits) CHECK(h == 1);
    }
  }
}

TEST_CASE("ParallelForCarriesAWorkersExceptionToTheCaller", "[parallel]") {
  std::atomic<int> finished{0};
  auto run = [&] {
    ParallelFor(400, 4, [&](std::int64_t b, std::int64_t) {
      if (b == 200) throw boundcheck::NumericalError("range at 200 failed", 1.0);
      ++finished;
    });
  };
  CHECK_THROWS_AS(run(), boundcheck::NumericalError);
  CHECK(finished == 3);  // every other range ran to its end before the rethrow
}

TEST_CASE("ParallelForRethrowsTheFirstRangesExceptionInRangeOrder", "[parallel]") {
  try {
    ParallelFor(4, 4, [](std::int64_t b, std::int64_t) {
      if (b >= 1) throw std::runtime_error(b == 1 ? "first" : "later");
    });
    FAIL("no exception");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()) == "first");
  }
}

TEST_CASE("RequireThreadCountRefusesCountsAboveTheLimitAndNegatives", "[parallel]") {
  CHECK_NOTHROW(boundcheck::RequireThreadCount("--threads", 0));
  CHECK_NOTHROW(boundcheck::RequireThreadCount("--threads", boundcheck::kMaxThreads));
  CHECK_THROWS_AS(boundcheck::RequireThreadCount("--threads", boundcheck::kMaxThreads + 1),
                  boundcheck::InputError);
  CHECK_THROWS_AS(boundcheck::RequireThreadCount("--threads", -1), boundcheck::InputError);
  CHECK_THROWS_AS(boundcheck::RequireThreadCount("--threads", 0, false), boundcheck::InputError);
  CHECK(boundcheck::ResolveThreads(0) == boundcheck::HardwareThreads());
  CHECK(boundcheck::ResolveThreads(3) == 3);
}

}  // namespace
}  // namespace parallel_test
