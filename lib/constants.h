// Named floating-point constants, one definition for every layer. Files that
// the build compiles together (the fuzzer's unity batches, docs/build-notes.md,
// "Build time") must not each define their own at namespace scope.
#pragma once

#include <limits>
#include <numbers>

namespace boundcheck {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kEps = std::numeric_limits<double>::epsilon();  // ulp of 1
inline constexpr double kPi = std::numbers::pi;

}  // namespace boundcheck
