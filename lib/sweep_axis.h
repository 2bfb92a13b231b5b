#pragma once
// The axes of `boundcheck sweep` (app/cli/sweep_command.cc): --set KEY=LO:STEP:HI or
// KEY=V1,V2,... parsed into the key and its values as TOML value texts, before any point
// is computed. Here in lib/ so that fuzz/set_fuzzer.cc reads every assignment the way
// sweep does.
//
// LO:STEP:HI: three integers in [-2^63, 2^64 - 1] give LO, LO + STEP, ... <= HI exactly
// (128-bit arithmetic); otherwise three finite numbers, the values lo + i step in double,
// HI included when within kRangeEndSlack STEP of a grid point, written with the
// decimals of the inputs (or 15 significant digits when one is written with an
// exponent). STEP > 0, HI >= LO, at most kMaxSweepPoints values. V1,V2,...: each value
// must parse as an override's value (OverrideValueJson). Anything else: InputError.

#include <cstddef>
#include <string>
#include <vector>

namespace boundcheck {

// At most this many points (a typo in a STEP should not start a week of work): per axis
// and for the grid.
inline constexpr std::size_t kMaxSweepPoints = 100000;
// A range LO:STEP:HI includes HI when it is within this fraction of STEP of a
// grid point (decimal steps such as 0.1 are not exact in binary).
inline constexpr double kRangeEndSlack = 1e-9;

// One swept key and its values (as TOML value texts).
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};

// Splits at the separator outside brackets and quotes ("[1, 2]:3" at ':' is two parts).
std::vector<std::string> SplitTopLevel(const std::string& s, char separator);

// The axis of one --set assignment (the rules above).
SweepAxis ParseSweepAxis(const std::string& assignment);

}  // namespace boundcheck
