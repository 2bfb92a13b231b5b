#include "lib/untrusted_json.h"

#include <fmt/format.h>

#include <cmath>
#include <set>
#include <vector>

#include "lib/errors.h"
#include "lib/plant_file.h"

namespace boundcheck {

namespace {

// The deepest nesting of [ and { outside strings (a pre-scan: the parser is
// never handed text deeper than the limit).
void RequireDepth(std::string_view text, const std::string& where) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) {
        throw InputError(fmt::format("{}: the JSON text is nested more than {} deep, but must be "
                                     "at most {} deep",
                                     where, kMaxJsonDepth, kMaxJsonDepth));
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

}  // namespace

void RequireNoNulByte(std::string_view text, const std::string& where) {
  if (const std::size_t at = text.find('\0'); at != std::string_view::npos) {
    throw InputError(fmt::format("{}: the JSON text holds a NUL byte at offset {}, but must hold "
                                 "none (JSON writes one in a string as \\u0000)",
                                 where, at));
  }
}

nlohmann::json ParseUntrustedJson(std::string_view text, const std::string& where,
                                  std::size_t max_bytes) {
  if (text.size() > max_bytes) {
    throw InputError(fmt::format("{}: the JSON text is {} bytes, but must be at most {}", where,
                                 text.size(), max_bytes));
  }
  RequireNoNulByte(text, where);
  RequireDepth(text, where);
  // The keys seen in each open object, innermost last.
  std::vector<std::set<std::string>> keys;
  const nlohmann::json::parser_callback_t check = [&](int, nlohmann::json::parse_event_t event,
                                                      nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    switch (event) {
      case E::object_start:
        keys.emplace_back();
        break;
      case E::object_end:
        if (!keys.empty()) keys.pop_back();
        break;
      case E::key: {
        const std::string& key = parsed.get_ref<const std::string&>();
        if (!keys.empty() && !keys.back().insert(key).second) {
          throw InputError(fmt::format("{}: key \"{}\" is given twice in one object, but must "
                                       "be given once",
                                       where, PrintableText(key, 80)));
        }
        break;
      }
      case E::value:
        if (parsed.is_number_float() && !std::isfinite(parsed.get<double>())) {
          throw InputError(
              fmt::format("{}: a number is {}, but must be finite", where, parsed.get<double>()));
        }
        break;
      default:
        break;
    }
    return true;
  };
  try {
    return nlohmann::json::parse(text.begin(), text.end(), check);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: the text is not valid JSON ({})", where,
                                 PrintableText(e.what(), 160)));
  }
}

}  // namespace boundcheck
