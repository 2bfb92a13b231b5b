#pragma once
// The one string-join helper of every floor: the parts with `sep` between them.

#include <string>
#include <string_view>
#include <vector>

namespace boundcheck {

inline std::string Join(const std::vector<std::string>& parts, std::string_view sep) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) out += sep;
    out += parts[i];
  }
  return out;
}

}  // namespace boundcheck
