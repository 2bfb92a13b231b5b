#include "lib/sweep_axis.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <regex>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/plant_source.h"

namespace boundcheck {

// Splits at the separator outside brackets and quotes.
std::vector<std::string> SplitTopLevel(const std::string& s, char separator) {
  std::vector<std::string> parts(1);
  int depth = 0;
  char quote = 0;
  for (char c : s) {
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if (c == ']' || c == '}') {
      --depth;
    } else if (c == separator && depth == 0) {
      parts.emplace_back();
      continue;
    }
    parts.back() += c;
  }
  return parts;
}

namespace {

bool ParseDouble(const std::string& text, double& v) {
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  return r.ec == std::errc() && r.ptr == text.data() + text.size() && std::isfinite(v);
}

// Digits after the decimal point of a number as written ("0.25" -> 2).
int Decimals(const std::string& text) {
  const auto dot = text.find('.');
  return dot == std::string::npos ? 0 : static_cast<int>(text.size() - dot - 1);
}

// Wide enough for any difference of two 64-bit integers (GCC's; __extension__: not ISO C++).
__extension__ typedef __int128 Int128;

// An integer as written ("-12", "18446744073709551615") in [-2^63, 2^64 - 1], exactly
// (a seed or a trial count past 2^53 is not a double).
bool ParseInteger(const std::string& text, Int128& v) {
  static const std::regex integer("-?[0-9]{1,20}");
  if (!std::regex_match(text, integer)) return false;
  const bool negative = text[0] == '-';
  Int128 x = 0;
  for (std::size_t i = negative ? 1 : 0; i < text.size(); ++i) x = 10 * x + (text[i] - '0');
  v = negative ? -x : x;
  const Int128 lowest = -(static_cast<Int128>(1) << 63);
  const Int128 highest = (static_cast<Int128>(1) << 64) - 1;
  return v >= lowest && v <= highest;
}

std::string IntegerText(Int128 v) {
  if (v < 0) return "-" + IntegerText(-v);
  std::string digits;
  do {
    digits.insert(digits.begin(), static_cast<char>('0' + static_cast<int>(v % 10)));
    v /= 10;
  } while (v > 0);
  return digits;
}

std::vector<std::string> RangeValues(const std::string& assignment, const std::string& lo_text,
                                     const std::string& step_text, const std::string& hi_text) {
  const auto fail = [&](const std::string& why) -> std::vector<std::string> {
    throw InputError(fmt::format("sweep: --set '{}': {}", assignment, why));
  };
  // Integers: exact arithmetic, whatever their size (the key's reader checks its range).
  Int128 ilo = 0, istep = 0, ihi = 0;
  if (ParseInteger(lo_text, ilo) && ParseInteger(step_text, istep) && ParseInteger(hi_text, ihi)) {
    if (istep <= 0) return fail(fmt::format("STEP is {}, but must be > 0", step_text));
    if (ihi < ilo) return fail(fmt::format("HI = {} is below LO = {}", hi_text, lo_text));
    const Int128 count = (ihi - ilo) / istep + 1;
    if (count > static_cast<Int128>(kMaxSweepPoints))
      return fail(fmt::format("{} values, but at most {} are allowed", IntegerText(count), kMaxSweepPoints));
    std::vector<std::string> values;
    for (Int128 i = 0; i < count; ++i) values.push_back(IntegerText(ilo + i * istep));
    return values;
  }
  double lo = 0, step = 0, hi = 0;
  if (!ParseDouble(lo_text, lo) || !ParseDouble(step_text, step) || !ParseDouble(hi_text, hi))
    return fail("LO:STEP:HI must be three finite numbers");
  if (step <= 0) return fail(fmt::format("STEP is {}, but must be > 0", step_text));
  if (hi < lo) return fail(fmt::format("HI = {} is below LO = {}", hi_text, lo_text));
  const double count = std::floor((hi - lo) / step + kRangeEndSlack) + 1;
  if (count > static_cast<double>(kMaxSweepPoints))
    return fail(fmt::format("{:.0f} values, but at most {} are allowed", count, kMaxSweepPoints));
  static const std::regex integer("-?[0-9]+");
  // Integers written past [-2^63, 2^64 - 1]: as doubles, rounded.
  const bool integers = std::regex_match(lo_text, integer) && std::regex_match(step_text, integer) &&
                        std::regex_match(hi_text, integer);
  const bool exponent = (lo_text + step_text).find_first_of("eE") != std::string::npos;
  const int decimals = std::max({Decimals(lo_text), Decimals(step_text), 1});
  std::vector<std::string> values;
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(count); ++i) {
    const double v = lo + static_cast<double>(i) * step;
    if (integers) {
      values.push_back(fmt::format("{}", static_cast<std::int64_t>(std::llround(v))));
    } else if (exponent) {
      std::string t = fmt::format("{:.15g}", v);
      if (t.find_first_of(".eE") == std::string::npos) t += ".0";
      values.push_back(t);
    } else {
      values.push_back(fmt::format("{:.{}f}", v, decimals));
    }
  }
  return values;
}

}  // namespace

SweepAxis ParseSweepAxis(const std::string& assignment) {
  const auto [key, spec] = SplitOverride(assignment);
  SweepAxis axis{key, {}};
  const std::vector<std::string> range = SplitTopLevel(spec, ':');
  if (range.size() == 3) {
    axis.values = RangeValues(assignment, range[0], range[1], range[2]);
  } else if (range.size() == 1) {
    for (const std::string& v : SplitTopLevel(spec, ',')) {
      if (v.empty()) throw InputError(fmt::format("sweep: --set '{}': an empty value", assignment));
      OverrideValueJson(v);  // a malformed value is an error before any work
      axis.values.push_back(v);
    }
  } else {
    throw InputError(fmt::format("sweep: --set '{}': must be KEY=LO:STEP:HI or KEY=V1,V2,...",
                                 assignment));
  }
  return axis;
}

}  // namespace boundcheck
