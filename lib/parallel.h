#pragma once
// The one way boundcheck runs work on threads, and the one limit on --threads.
//
// ParallelFor cuts [0, count) into contiguous ranges, one per thread, runs them
// and joins every thread before it returns. An exception thrown by any range
// (InputError, NumericalError, std::bad_alloc, ...) is carried to the calling
// thread and rethrown there, after all threads have joined: a throw on a worker
// never ends the process (std::terminate), it reaches the command boundary and
// becomes an exit code (lib/errors.h). The other ranges run to their end.
//
// ParallelForWithPoll runs the same ranges while the calling thread watches them
// (Simulate's progress callback). The ranges depend only on (count, threads), never on timing, and per-index
// work is seeded by the index (lib/sim, checks/random.h), so results do not
// depend on the thread count.

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "lib/errors.h"

namespace boundcheck {

// The largest thread count any command or the Python module accepts (--threads):
// far above any machine this runs on, far below what exhausts the process's
// thread or memory limits (each thread reserves a stack).
inline constexpr long long kMaxThreads = 1024;

inline int MaxThreads() { return static_cast<int>(kMaxThreads); }

// The hardware threads of this machine (at least 1).
inline int HardwareThreads() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// Throws InputError("<option> is <n>, but must be in [1, 1024] (or 0: all hardware threads)")
// unless 0 <= n <= kMaxThreads; `allow_zero` false refuses 0 too.
inline void RequireThreadCount(const std::string& option, long long n, bool allow_zero = true) {
  if (n > kMaxThreads || n < (allow_zero ? 0 : 1)) {
    throw InputError(fmt::format("{} is {}, but must be in [1, {}]{}", option, n, kMaxThreads,
                                 allow_zero ? " (or 0: all hardware threads)" : ""));
  }
}

// `requested` (0: all hardware threads) as a count in [1, kMaxThreads]; the caller
// has validated it with RequireThreadCount.
inline int ResolveThreads(long long requested) {
  if (requested <= 0) return HardwareThreads();
  return static_cast<int>(std::min(requested, kMaxThreads));
}

namespace detail {

// The one pool behind ParallelFor and ParallelForWithPoll. No range starts before every
// thread has started: a thread that cannot start (std::system_error: the process's
// limits) ends the call with a NumericalError after the started ones joined, having run
// nothing, never std::terminate. With `poll`, every range runs on a worker and the
// calling thread polls; without, range 0 runs on the calling thread.
inline void RunRanges(std::int64_t count, int threads,
                      const std::function<void(std::int64_t, std::int64_t)>& fn,
                      const std::function<void()>* poll, std::chrono::milliseconds period) {
  if (count <= 0) return;
  const std::int64_t t =
      std::clamp<std::int64_t>(threads, 1, std::min<std::int64_t>(count, kMaxThreads));
  if (t == 1 && poll == nullptr) {
    fn(0, count);
    return;
  }
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(t));
  std::mutex mutex;
  std::condition_variable changed;  // the gate opened, or a range ended
  enum class Gate { kClosed, kOpen, kAborted } gate = Gate::kClosed;
  std::int64_t finished = 0;
  auto body = [&](std::int64_t k) {
    {
      std::unique_lock<std::mutex> lock(mutex);
      changed.wait(lock, [&] { return gate != Gate::kClosed; });
      if (gate == Gate::kAborted) return;
    }
    try {
      fn(count * k / t, count * (k + 1) / t);
    } catch (...) {
      errors[static_cast<std::size_t>(k)] = std::current_exception();
    }
    {
      const std::lock_guard<std::mutex> lock(mutex);
      ++finished;
    }
    changed.notify_all();
  };
  const auto open = [&](Gate to) {
    {
      const std::lock_guard<std::mutex> lock(mutex);
      gate = to;
    }
    changed.notify_all();
  };
  const std::int64_t first_worker = poll != nullptr ? 0 : 1;
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(t));
  try {
    for (std::int64_t k = first_worker; k < t; ++k) pool.emplace_back(body, k);
  } catch (...) {
    open(Gate::kAborted);
    for (std::thread& th : pool) th.join();
    throw NumericalError(fmt::format("cannot start {} threads (resources exhausted); "
                                     "give a smaller --threads",
                                     t),
                         static_cast<double>(pool.size() + static_cast<std::size_t>(first_worker)));
  }
  open(Gate::kOpen);
  std::exception_ptr poll_error;
  if (poll != nullptr) {
    std::unique_lock<std::mutex> lock(mutex);
    while (finished < t) {
      changed.wait_for(lock, period);
      if (poll_error) continue;
      lock.unlock();
      try {
        (*poll)();
      } catch (...) {
        poll_error = std::current_exception();
      }
      lock.lock();
    }
  } else {
    body(0);
  }
  for (std::thread& th : pool) th.join();
  if (poll_error) std::rethrow_exception(poll_error);
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace detail

// Runs fn(begin, end) over `threads` contiguous ranges tiling [0, count) (fewer when
// count is small: never an empty range; one range runs on the calling thread).
// Range k of t is [count*k/t, count*(k+1)/t). Rethrows the first exception (in range
// order) after every thread has joined. `threads` <= 0 means 1.
inline void ParallelFor(std::int64_t count, int threads,
                        const std::function<void(std::int64_t, std::int64_t)>& fn) {
  detail::RunRanges(count, threads, fn, nullptr, {});
}

// The same ranges, each on a worker thread, while the calling thread watches them
// (a progress display): it calls poll() each time a range ends and at the latest every
// `period`, until the last range has ended (the call after that is the last; poll may
// not be called at all when every range ends before the first look). An exception from
// poll stops the polling (not the ranges: fn must look at a flag poll sets to stop
// early) and is rethrown after every thread joined, before any range's exception.
inline void ParallelForWithPoll(std::int64_t count, int threads,
                                const std::function<void(std::int64_t, std::int64_t)>& fn,
                                const std::function<void()>& poll,
                                std::chrono::milliseconds period) {
  detail::RunRanges(count, threads, fn, &poll, period);
}

// The same over single indices: fn(i) for every i in [0, count), contiguous ranges.
inline void ParallelForEach(std::int64_t count, int threads,
                            const std::function<void(std::int64_t)>& fn) {
  ParallelFor(count, threads, [&fn](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) fn(i);
  });
}

}  // namespace boundcheck
