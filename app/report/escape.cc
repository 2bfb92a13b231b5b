#include "app/report/escape.h"

#include "lib/shell_word.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <sstream>
#include <vector>

namespace boundcheck::report {

namespace {

bool IsControl(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u < 0x20 || u == 0x7f;
}

bool IsAsciiPunctuation(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u < 0x80 && std::ispunct(u) != 0;
}

bool IsAsciiAlnum(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u < 0x80 && std::isalnum(u) != 0;
}

// The code point of the UTF-8 sequence that starts at text[i] (U+FFFD when it is
// malformed); `length` is set to its byte count.
char32_t DecodeAt(std::string_view text, std::size_t i, std::size_t& length) {
  const auto u = static_cast<unsigned char>(text[i]);
  length = 1;
  if (u < 0x80) return u;
  int extra = u >= 0xF0 ? 3 : u >= 0xE0 ? 2 : u >= 0xC0 ? 1 : -1;
  if (extra < 0 || i + static_cast<std::size_t>(extra) >= text.size()) return 0xFFFD;
  char32_t cp = u & (0x3F >> extra);
  for (int k = 1; k <= extra; ++k) {
    const auto c = static_cast<unsigned char>(text[i + k]);
    if ((c & 0xC0) != 0x80) return 0xFFFD;
    cp = (cp << 6) | (c & 0x3F);
  }
  length = 1 + extra;
  return cp;
}

// The code point that ends just before text[i] (0 at the start).
char32_t DecodeBefore(std::string_view text, std::size_t i) {
  if (i == 0) return 0;
  std::size_t start = i - 1;
  while (start > 0 && i - start < 4 && (static_cast<unsigned char>(text[start]) & 0xC0) == 0x80) {
    --start;
  }
  std::size_t length = 0;
  const char32_t cp = DecodeAt(text, start, length);
  return start + length == i ? cp : 0xFFFD;
}

// A character of a word for GFM's emphasis rules: a letter, digit or mark.
// Unicode punctuation, symbols and spaces of the blocks the report can meet are
// not (a '_' beside them could open or close emphasis); ASCII by ctype.
bool IsWordCodePoint(char32_t cp) {
  if (cp == 0 || cp == 0xFFFD) return false;
  if (cp < 0x80) return std::isalnum(static_cast<int>(cp)) != 0;
  if (cp >= 0xA0 && cp <= 0xBF) return false;                   // Latin-1 punctuation, NBSP
  if (cp == 0xD7 || cp == 0xF7) return false;                   // × ÷
  if (cp >= 0x2000 && cp <= 0x2BFF) return false;               // punctuation .. arrows, math
  if (cp >= 0x2E00 && cp <= 0x2E7F) return false;               // supplemental punctuation
  if (cp >= 0x3000 && cp <= 0x303F) return false;               // CJK punctuation
  if (cp >= 0xFE30 && cp <= 0xFE4F) return false;               // CJK compatibility forms
  if (cp >= 0xFF00 && cp <= 0xFF0F) return false;               // fullwidth punctuation
  return true;
}

// True when text[i..] starts like an ordered list item: 1 to 9 digits, then '.' or ')'.
bool StartsOrderedListMarker(std::string_view text, std::size_t i) {
  std::size_t j = i;
  while (j < text.size() && j - i < 10 && std::isdigit(static_cast<unsigned char>(text[j]))) ++j;
  return j > i && j - i <= 9 && j < text.size() && (text[j] == '.' || text[j] == ')');
}

// The length of the run of backticks at text[i].
std::size_t BacktickRun(std::string_view text, std::size_t i) {
  std::size_t n = 0;
  while (i + n < text.size() && text[i + n] == '`') ++n;
  return n;
}

// Where the code span opened by the run of `run` backticks at text[i] closes (the
// index of its closing run: the next run of exactly as many), or npos.
std::size_t CodeSpanEnd(std::string_view text, std::size_t i, std::size_t run) {
  for (std::size_t j = i + run; j < text.size();) {
    if (text[j] != '`') {
      ++j;
      continue;
    }
    const std::size_t n = BacktickRun(text, j);
    if (n == run) return j;
    j += n;
  }
  return std::string_view::npos;
}

// The invisible Unicode format characters that reorder or hide text where a reader
// sees it (bidirectional embeddings, overrides and isolates, zero-width spaces and
// marks, the byte-order mark) written visibly as "\uXXXX": a file name with U+202E
// would otherwise display reversed in report.md and report.html.
std::string VisibleFormatCharacters(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto b = [&](std::size_t k) { return static_cast<unsigned char>(text[i + k]); };
    if (i + 2 < text.size()) {
      const unsigned cp = b(0) == 0xE2 || b(0) == 0xEF
                              ? ((b(0) & 0x0Fu) << 12) | ((b(1) & 0x3Fu) << 6) | (b(2) & 0x3Fu)
                              : 0;
      const bool hidden = (cp >= 0x200B && cp <= 0x200F) || (cp >= 0x202A && cp <= 0x202E) ||
                          (cp >= 0x2066 && cp <= 0x2069) || cp == 0xFEFF;
      if (hidden && (b(1) & 0xC0u) == 0x80 && (b(2) & 0xC0u) == 0x80) {
        out += fmt::format("\\u{:04X}", cp);
        i += 2;
        continue;
      }
    }
    out += text[i];
  }
  return out;
}

// MarkdownText and MarkdownTextWithCode.
std::string EscapeInline(std::string_view original, bool keep_code_spans) {
  const std::string visible = VisibleFormatCharacters(original);
  const std::string_view text = visible;
  std::size_t begin = 0;
  while (begin < text.size() && (text[begin] == ' ' || IsControl(text[begin]))) ++begin;
  std::string out(begin, ' ');  // leading blanks kept (as spaces): the text's own indentation
  out.reserve(text.size() + 8);
  for (std::size_t i = begin; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '`' && keep_code_spans) {
      const std::size_t run = BacktickRun(text, i);
      const std::size_t end = CodeSpanEnd(text, i, run);
      if (end != std::string_view::npos && !(i == begin && run >= 3)) {  // not a ``` fence
        for (std::size_t k = i; k < end + run; ++k) out += IsControl(text[k]) ? ' ' : text[k];
        i = end + run - 1;
        continue;
      }
      for (std::size_t k = 0; k < run; ++k) out += "\\`";
      i += run - 1;
      continue;
    }
    const char next = i + 1 < text.size() ? text[i + 1] : '\0';
    const auto next_u = static_cast<unsigned char>(next);
    if (IsControl(c)) {
      out += ' ';
      continue;
    }
    bool escape = false;
    if (i == begin) {
      // What would open a block at the start of a line.
      escape = c == '#' || c == '>' || c == '-' || c == '+' || c == '=' || c == '[';
      if (!escape && StartsOrderedListMarker(text, i)) {
        // "1." / "1)": the escape goes before the '.' or ')'.
        std::size_t j = i;
        while (std::isdigit(static_cast<unsigned char>(text[j]))) out += text[j++];
        out += '\\';
        out += text[j];
        i = j;
        continue;
      }
    }
    switch (c) {
      case '`':
      case '*':
      case '~':
        escape = true;
        break;
      case '\\':
        escape = next == '\0' || IsAsciiPunctuation(next);
        break;
      case '_': {
        std::size_t length = 0;
        const bool word_after = i + 1 < text.size() && IsWordCodePoint(DecodeAt(text, i + 1, length));
        const bool word_before = IsWordCodePoint(DecodeBefore(text, i));
        escape = !(word_before && word_after);
        break;
      }
      case '<':
        escape = (next_u < 0x80 && std::isalpha(next_u)) || next == '/' || next == '!' || next == '?';
        break;
      case '&':
        escape = IsAsciiAlnum(next) || next == '#';
        break;
      case ']':
        escape = next == '(' || next == '[' || next == ':';
        break;
      default:
        break;
    }
    if (escape) out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

std::string MarkdownText(std::string_view text) { return EscapeInline(text, false); }

std::string MarkdownTextWithCode(std::string_view text) { return EscapeInline(text, true); }

std::string MarkdownLinkText(std::string_view text) {
  const std::string escaped = MarkdownText(text);
  // Pair the brackets that are not escaped; escape the rest.
  std::vector<bool> unpaired(escaped.size(), false);
  std::vector<std::size_t> open;
  for (std::size_t i = 0; i < escaped.size(); ++i) {
    if (escaped[i] == '\\') {
      ++i;  // an escape: the next character is literal
    } else if (escaped[i] == '[') {
      open.push_back(i);
    } else if (escaped[i] == ']') {
      if (open.empty()) {
        unpaired[i] = true;
      } else {
        open.pop_back();
      }
    }
  }
  for (std::size_t i : open) unpaired[i] = true;
  std::string out;
  for (std::size_t i = 0; i < escaped.size(); ++i) {
    if (unpaired[i]) out += '\\';
    out += escaped[i];
  }
  return out;
}

std::string MarkdownLinkTarget(std::string_view path) {
  std::string out;
  for (const char c : path) {
    const auto u = static_cast<unsigned char>(c);
    if (IsAsciiAlnum(c) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      out += c;
    } else {
      out += fmt::format("%{:02X}", u);
    }
  }
  return out;
}

std::string CodeSpan(std::string_view text) {
  std::string content = VisibleFormatCharacters(text);
  std::size_t longest = 0, run = 0;
  for (char& c : content) {
    if (IsControl(c)) c = ' ';
    run = c == '`' ? run + 1 : 0;
    longest = std::max(longest, run);
  }
  if (content.empty()) return "` `";
  const std::string fence(longest + 1, '`');
  const bool pad = content.front() == '`' || content.back() == '`' || content.front() == ' ' ||
                   content.back() == ' ';
  const std::string space = pad ? " " : "";
  return fence + space + content + space + fence;
}

std::string Cell(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

namespace {

// A byte of a "word" for emphasis: ASCII alphanumeric or part of a non-ASCII
// character (the report's Greek letters and combining marks).
bool IsWordByte(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u >= 0x80 || std::isalnum(u);
}

// GfmEscape of one line.
std::string EscapeLine(const std::string& line) {
  if (line.rfind("<!--", 0) == 0) return line;
  std::string out;
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i < n) {
    const char c = line[i];
    if (c == '\\' && i + 1 < n) {  // an escape already made
      out += line.substr(i, 2);
      i += 2;
    } else if (c == '`') {  // a code span: up to the same run of backticks
      std::size_t run = 0;
      while (i + run < n && line[i + run] == '`') ++run;
      const std::string fence(run, '`');
      const std::size_t end = line.find(fence, i + run);
      const std::size_t stop = end == std::string::npos ? n : end + run;
      out += line.substr(i, stop - i);
      i = stop;
    } else if (c == ']' && i + 1 < n && line[i + 1] == '(') {  // a link target
      const std::size_t end = line.find(')', i);
      const std::size_t stop = end == std::string::npos ? n : end + 1;
      out += line.substr(i, stop - i);
      i = stop;
    } else if (c == '*') {
      std::size_t run = 0;
      while (i + run < n && line[i + run] == '*') ++run;
      if (run == 2) {
        out += "**";
      } else {
        for (std::size_t k = 0; k < run; ++k) out += "\\*";
      }
      i += run;
    } else if (c == '_' && i > 0 && i + 1 < n && IsWordByte(line[i - 1]) &&
               IsWordByte(line[i + 1])) {  // intraword (x_0, X̄_τ): never emphasis
      out += c;
      ++i;
    } else if (c == '_' || c == '~') {
      out += '\\';
      out += c;
      ++i;
    } else {
      out += c;
      ++i;
    }
  }
  return out;
}

}  // namespace

std::string GfmEscape(const std::string& markdown) {
  std::istringstream in(markdown);
  std::string line, out;
  while (std::getline(in, line)) out += EscapeLine(line) + "\n";
  return out;
}

// --- HTML ----------------------------------------------------------------------

namespace {

using Json = nlohmann::json;
using FigureLookup = std::function<std::optional<std::string>(const std::string&)>;

// A link destination that is a place in this document, a web page, or a file
// beside the report: "#x", "http://...", "https://...", or a relative path whose
// first segment holds no ':' (no scheme) and that does not start with "//" (a host).
bool IsSafeLinkTarget(const std::string& url) {
  if (url.empty()) return false;
  if (url[0] == '#') return true;
  std::string lower;
  for (char c : url) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower.rfind("http://", 0) == 0 || lower.rfind("https://", 0) == 0) return true;
  if (url.rfind("//", 0) == 0 || url[0] == '/' || url[0] == '\\') return false;
  for (char c : url) {
    if (IsControl(c) || c == '\\') return false;
  }
  const std::size_t end = url.find_first_of("/?#");
  return url.substr(0, end).find(':') == std::string::npos;
}

// The element types whose content starts with an Attr [id, [classes], [[k, v]...]]
// (pandoc-types 1.22 and 1.23), and where in "c" it is.
int AttrIndex(const std::string& type) {
  if (type == "Code" || type == "CodeBlock" || type == "Div" || type == "Span" ||
      type == "Link" || type == "Image" || type == "Table" || type == "Figure") {
    return 0;
  }
  if (type == "Header") return 1;
  return -1;
}

Json Sanitize(const Json& node, const FigureLookup& figure);

Json SanitizeArray(const Json& array, const FigureLookup& figure) {
  Json out = Json::array();
  for (const Json& e : array) {
    if (e.is_object() && e.contains("t") && e["t"].is_string()) {
      const std::string t = e["t"].get<std::string>();
      if (t == "RawBlock" || t == "RawInline") continue;  // no raw HTML passes
    }
    out.push_back(Sanitize(e, figure));
  }
  return out;
}

Json Sanitize(const Json& node, const FigureLookup& figure) {
  if (node.is_array()) return SanitizeArray(node, figure);
  if (!node.is_object()) return node;
  Json out = Json::object();
  for (auto it = node.begin(); it != node.end(); ++it) out[it.key()] = Sanitize(it.value(), figure);
  if (!out.contains("t") || !out["t"].is_string() || !out.contains("c")) return out;
  const std::string t = out["t"].get<std::string>();
  Json& c = out["c"];
  const int attr = AttrIndex(t);
  if (attr >= 0 && c.is_array() && c.size() > static_cast<std::size_t>(attr) &&
      c[attr].is_array() && c[attr].size() == 3) {
    c[attr][2] = Json::array();  // no key=value attributes
  }
  if ((t == "Image" || t == "Link") && c.is_array() && c.size() == 3 && c[2].is_array() &&
      !c[2].empty() && c[2][0].is_string()) {
    const std::string url = c[2][0].get<std::string>();
    std::optional<std::string> replacement;
    if (t == "Image") {
      replacement = figure ? figure(url) : std::nullopt;
    } else if (IsSafeLinkTarget(url)) {
      replacement = url;
    }
    if (replacement) {
      c[2][0] = *replacement;
    } else {  // its text, as a plain span
      return Json{{"t", "Span"}, {"c", Json::array({Json::array({"", Json::array(), Json::array()}), c[1]})}};
    }
  }
  return out;
}

}  // namespace

Json SafeHtmlDocument(const Json& ast, const std::string& title, const FigureLookup& figure) {
  Json out = ast.is_object() ? ast : Json::object();
  out["blocks"] = ast.is_object() && ast.contains("blocks") ? Sanitize(ast["blocks"], figure)
                                                              : Json::array();
  out["meta"] = Json{{"pagetitle", Json{{"t", "MetaString"}, {"c", title}}}};
  return out;
}

std::string Base64(std::string_view bytes) {
  static constexpr char kDigits[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (static_cast<unsigned char>(bytes[i]) << 16) |
                            (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                            static_cast<unsigned char>(bytes[i + 2]);
    out += kDigits[(v >> 18) & 63];
    out += kDigits[(v >> 12) & 63];
    out += kDigits[(v >> 6) & 63];
    out += kDigits[v & 63];
  }
  if (i < bytes.size()) {
    std::uint32_t v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kDigits[(v >> 18) & 63];
    out += kDigits[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kDigits[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// --- gnuplot ---------------------------------------------------------------------

std::string GnuplotString(std::string_view text) {
  std::string out = "'";
  for (char c : text) {
    if (IsControl(c)) {
      out += ' ';
    } else if (c == '\'' || c == '`') {
      out += "''";  // a quote inside a single-quoted gnuplot string is doubled
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string GnuplotCommentText(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (IsControl(c)) c = ' ';
  }
  // A comment whose last character is a backslash continues on the next line, in a
  // script as in a data file: that line would be swallowed.
  if (!out.empty() && out.back() == '\\') out += ' ';
  return out;
}

// --- POSIX shell -----------------------------------------------------------------

std::string ShellWord(std::string_view s) { return boundcheck::ShellWord(s); }

}  // namespace boundcheck::report
