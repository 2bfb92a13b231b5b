// lib/parallel.h: the ranges tile [0, count) whatever the thread count, and an
// exception on any thread reaches the caller after every thread joined.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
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

// Simulate's progress mode: the same ranges as ParallelFor, every one on a worker,
// while the calling thread polls; a poll that throws is rethrown first, after the join.
TEST_CASE("ParallelForWithPollRunsTheSameRangesOnWorkersWhileTheCallerPolls", "[parallel]") {
  using boundcheck::ParallelForWithPoll;
  for (int threads : {1, 3}) {
    std::mutex mutex;
    std::vector<std::pair<std::int64_t, std::int64_t>> plain, polled;
    ParallelFor(100, threads, [&](std::int64_t b, std::int64_t e) {
      const std::lock_guard<std::mutex> lock(mutex);
      plain.emplace_back(b, e);
    });
    const std::thread::id caller = std::this_thread::get_id();
    std::atomic<bool> on_caller{false};
    std::atomic<int> polls{0};
    ParallelForWithPoll(
        100, threads,
        [&](std::int64_t b, std::int64_t e) {
          if (std::this_thread::get_id() == caller) on_caller = true;
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          const std::lock_guard<std::mutex> lock(mutex);
          polled.emplace_back(b, e);
        },
        [&] { ++polls; }, std::chrono::milliseconds(1));
    std::sort(plain.begin(), plain.end());
    std::sort(polled.begin(), polled.end());
    CHECK(plain == polled);
    CHECK_FALSE(on_caller.load());
    CHECK(polls.load() >= 1);
  }
}

TEST_CASE("ParallelForWithPollRethrowsThePollsExceptionBeforeARangesAfterTheJoin", "[parallel]") {
  std::atomic<int> finished{0};
  std::atomic<bool> stop{false};
  auto run = [&] {
    boundcheck::ParallelForWithPoll(
        4, 4,
        [&](std::int64_t b, std::int64_t) {
          while (!stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
          ++finished;
          if (b == 3) throw boundcheck::NumericalError("range failed", 0.0);
        },
        [&] {
          stop = true;
          throw std::runtime_error("poll failed");
        },
        std::chrono::milliseconds(1));
  };
  try {
    run();
    FAIL("no exception");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()) == "poll failed");
  }
  CHECK(finished == 4);  // every range ended (at the flag the poll set) before the rethrow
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
