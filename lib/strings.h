#pragma once
// String helpers of every floor: Join (the parts with `sep` between them) and
// DecodeUtf8At (one UTF-8 sequence, validated).

#include <optional>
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

// One UTF-8 sequence at text[i]: its code point and its length in bytes, or
// nullopt when the bytes there are not well-formed UTF-8 (a stray continuation
// byte, a truncated or overlong sequence, a surrogate, beyond U+10FFFF).
// Expects text[i] >= 0x80 (an ASCII byte is its own code point).
struct Utf8Char {
  char32_t code = 0;
  std::size_t length = 0;
};
inline std::optional<Utf8Char> DecodeUtf8At(std::string_view text, std::size_t i) {
  const auto u = static_cast<unsigned char>(text[i]);
  const std::size_t length = u >= 0xF0 && u <= 0xF4   ? 4
                             : u >= 0xE0 && u <= 0xEF ? 3
                             : u >= 0xC2 && u < 0xE0  ? 2
                                                      : 0;
  if (length == 0 || i + length > text.size()) return std::nullopt;
  char32_t code = length == 4 ? u & 0x07u : length == 3 ? u & 0x0Fu : u & 0x1Fu;
  for (std::size_t k = 1; k < length; ++k) {
    const auto cont = static_cast<unsigned char>(text[i + k]);
    if ((cont & 0xC0) != 0x80) return std::nullopt;
    code = (code << 6) | (cont & 0x3Fu);
  }
  if ((length == 3 && (code < 0x800 || (code >= 0xD800 && code <= 0xDFFF))) ||
      (length == 4 && (code < 0x10000 || code > 0x10FFFF)))
    return std::nullopt;
  return Utf8Char{code, length};
}

}  // namespace boundcheck
