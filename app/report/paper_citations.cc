#include "app/report/paper_citations.h"

#include <array>
#include <cctype>
#include <optional>

#include "lib/paper_numbers.h"

namespace boundcheck::report {
namespace {

constexpr std::array<std::string_view, 9> kLabelPrefixes = {
    "theorem:", "lemma:", "prop:", "assump:", "def:", "alg:", "sec:", "remark:", "fig:"};

bool LabelChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '-' || c == '_' || c == '\'';
}

// The length of the label starting at `at` ("prefix:name" with an optional
// "/variant"), or 0 when none starts there.
std::size_t LabelAt(std::string_view text, std::size_t at) {
  if (at > 0 && (LabelChar(text[at - 1]) || text[at - 1] == ':' || text[at - 1] == '/')) return 0;
  for (std::string_view prefix : kLabelPrefixes) {
    if (text.substr(at, prefix.size()) != prefix) continue;
    std::size_t end = at + prefix.size();
    while (end < text.size() && LabelChar(text[end])) ++end;
    if (end == at + prefix.size()) return 0;
    if (end + 1 < text.size() && text[end] == '/' && LabelChar(text[end + 1])) {
      ++end;
      while (end < text.size() && LabelChar(text[end])) ++end;
    }
    // A trailing quote is the text's, not the label's (def:tau_0' keeps its own).
    return end - at;
  }
  return 0;
}

bool EndsWith(std::string_view s, std::string_view tail) {
  return s.size() >= tail.size() && s.substr(s.size() - tail.size()) == tail;
}

}  // namespace

std::string NumberPaperLabels(std::string_view text) {
  std::string out;
  out.reserve(text.size() + text.size() / 8);
  bool in_code = false;         // inside `...`
  int link_target_depth = 0;    // inside the (...) of "](...)"
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '\n') in_code = false;  // a code span never crosses a line here
    if (c == '`') in_code = !in_code;
    if (link_target_depth > 0) {
      if (c == '(') ++link_target_depth;
      if (c == ')') --link_target_depth;
    } else if (!in_code && c == '(' && i > 0 && text[i - 1] == ']') {
      link_target_depth = 1;
    }
    const std::size_t length = in_code || link_target_depth > 0 ? 0 : LabelAt(text, i);
    if (length == 0) {
      out += c;
      ++i;
      continue;
    }
    const std::string_view label = text.substr(i, length);
    const std::optional<std::string> number = PaperNumberOf(label);
    const bool cited = number && (EndsWith(out, *number + " (") || EndsWith(out, *number + ", "));
    if (number && !cited) {
      out += *number + " (" + std::string(label) + ")";
    } else {
      out += label;
    }
    i += length;
  }
  return out;
}

}  // namespace boundcheck::report
