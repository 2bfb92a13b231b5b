// Front-ends of the plant-file reader (lib/plant_source.h): JSON text and
// objects, and --set overrides, each turned into the TOML table that
// ParsePlantTable validates.
#include "lib/plant_source.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_table.h"
#include "lib/strings.h"
#include "lib/untrusted_json.h"

namespace boundcheck {
namespace {

[[noreturn]] void FailKey(const std::string& source, const std::string& key,
                          const std::string& found, const std::string& expected) {
  throw InputError(fmt::format("{}: key '{}' is {}, but must be {}", source, key, found, expected));
}

// A value of a JSON plant file where no double holds it: 1e400 (the parser's
// overflow) or 1e-400 (a nonzero number that strtod rounds to 0).
[[noreturn]] void FailNumberRange(const std::string& source, const std::string& key,
                                  const std::string& text) {
  FailKey(source, key, PrintableText(text, 40),
          fmt::format("0 or of magnitude in [{}, {}] (it is beyond the range of a double; "
                      "docs/plant-file.md)",
                      kMinMagnitude, kMaxMagnitude));
}

[[noreturn]] void FailTooDeep(const std::string& source, const std::string& key, int depth) {
  FailKey(source, key, fmt::format("nested {} deep", depth),
          fmt::format("nested at most {} deep (docs/plant-file.md, \"Limits\")", kMaxPlantNesting));
}

// The JSON plant reader: nlohmann's SAX parser (iterative, so no input can
// overflow the stack) building the TOML table directly, with the limits checked
// at each event, before the node is made: depth (kMaxPlantNesting), duplicate
// keys, null, integers beyond 2^63, numbers beyond a double. The text's size is
// checked before parsing.
class JsonPlantSax final : public nlohmann::json_sax<nlohmann::json> {
 public:
  JsonPlantSax(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  toml::table Take() { return std::move(root_); }

  bool null() override {
    FailKey(source_, ValueKey(), "null", "a value (leave the key out instead)");
  }
  bool boolean(bool v) override { return Insert(toml::value<bool>(v)); }
  bool number_integer(number_integer_t v) override {
    return Insert(toml::value<std::int64_t>(static_cast<std::int64_t>(v)));
  }
  bool number_unsigned(number_unsigned_t u) override {
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      FailKey(source_, ValueKey(), fmt::format("the integer {}", u), "an integer below 2^63");
    return Insert(toml::value<std::int64_t>(static_cast<std::int64_t>(u)));
  }
  bool number_float(number_float_t v, const string_t& text) override {
    const std::string mantissa = text.substr(0, text.find_first_of("eE"));
    if (!std::isfinite(v) || (v == 0.0 && mantissa.find_first_of("123456789") != std::string::npos))
      FailNumberRange(source_, ValueKey(), text);
    return Insert(toml::value<double>(v));
  }
  bool string(string_t& v) override { return Insert(toml::value<std::string>(std::move(v))); }
  bool binary(binary_t&) override {
    FailKey(source_, ValueKey(), "a binary value", "a plant-file value");
  }
  bool start_object(std::size_t) override {
    if (open_.empty()) {
      open_.push_back(Open{&root_, "", ""});
      return true;
    }
    return Push(toml::table{});
  }
  bool key(string_t& name) override {
    Open& o = open_.back();
    const std::string key = o.path.empty() ? name : o.path + "." + name;
    if (o.node->as_table()->contains(name))
      FailKey(source_, PrintableText(key), "given twice",
              "given once (a key of a JSON object is unique in a plant file)");
    o.key = std::move(name);
    return true;
  }
  bool end_object() override {
    open_.pop_back();
    return true;
  }
  bool start_array(std::size_t) override {
    if (open_.empty()) NotAnObject();
    return Push(toml::array{});
  }
  bool end_array() override {
    open_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& e) override {
    // 406: a number beyond a double (the parser's own check, before number_float).
    if (e.id == 406 && !open_.empty()) {
      std::string number = e.what();
      if (const auto q = number.find('\''); q != std::string::npos)
        number = number.substr(q + 1, number.rfind('\'') > q ? number.rfind('\'') - q - 1 : 0);
      FailNumberRange(source_, ValueKey(), number);
    }
    // position: 1-based offset of the character at which parsing failed.
    const std::size_t at = std::min<std::size_t>(position > 0 ? position - 1 : 0, text_.size());
    const auto line =
        1 + std::count(text_.begin(), text_.begin() + static_cast<std::ptrdiff_t>(at), '\n');
    const std::size_t last_newline = text_.rfind('\n', at == 0 ? 0 : at - 1);
    const std::size_t column =
        last_newline == std::string::npos || at == 0 ? at + 1 : at - last_newline;
    std::string reason = e.what();
    if (const auto colon = reason.find(": "); colon != std::string::npos)
      reason = reason.substr(colon + 2);
    throw InputError(fmt::format("{}: malformed JSON at line {}, column {}: {}", source_, line,
                                 column, PrintableText(reason, 300)));
  }

 private:
  struct Open {
    toml::node* node;  // a table or an array
    std::string path;  // its dotted key ('' for the root)
    std::string key;   // a table's key awaiting its value
  };

  [[noreturn]] void NotAnObject() const {
    throw InputError(source_ + ": the JSON plant file is not an object, but must be one with the "
                               "tables plant, disturbance, controller, bmsb and bound");
  }

  // The dotted key of the value about to be inserted ('plant.A[1][0]').
  std::string ValueKey() const {
    if (open_.empty()) return "";
    const Open& o = open_.back();
    if (o.node->is_array()) return fmt::format("{}[{}]", o.path, o.node->as_array()->size());
    return PrintableText(o.path.empty() ? o.key : o.path + "." + o.key);
  }

  template <typename Node>
  toml::node* InsertNode(Node&& node) {
    Open& o = open_.back();
    if (toml::array* a = o.node->as_array()) {
      a->push_back(std::forward<Node>(node));
      return &a->back();
    }
    // key() refused a duplicate, so this inserts.
    return &o.node->as_table()->insert(o.key, std::forward<Node>(node)).first->second;
  }

  template <typename Value>
  bool Insert(Value&& v) {
    if (open_.empty()) NotAnObject();
    InsertNode(std::forward<Value>(v));
    return true;
  }

  template <typename Container>
  bool Push(Container&& c) {
    const int depth = static_cast<int>(open_.size()) + 1;
    const std::string key = ValueKey();
    if (depth > kMaxPlantNesting) FailTooDeep(source_, key, depth);
    toml::node* node = InsertNode(std::forward<Container>(c));
    open_.push_back(Open{node, key, ""});
    return true;
  }

  const std::string& text_;
  const std::string& source_;
  toml::table root_;
  std::vector<Open> open_;
};

toml::array ToTomlArray(const nlohmann::ordered_json& j, const std::string& key,
                        const std::string& source, int depth);

// One JSON value as a TOML node of the same kind, inserted by `insert`; `depth`
// is the nesting of the value (the root object is 1).
template <typename Insert>
void InsertValue(const nlohmann::ordered_json& v, const std::string& key, const std::string& source,
                 int depth, Insert&& insert);

toml::table ToTomlTable(const nlohmann::ordered_json& j, const std::string& path,
                        const std::string& source, int depth) {
  if (depth > kMaxPlantNesting) FailTooDeep(source, path, depth);
  toml::table t;
  for (const auto& [name, value] : j.items()) {
    const std::string key = path.empty() ? name : path + "." + name;
    // A named copy: clang before 16 cannot capture a structured binding (the fuzzer's build).
    const std::string& entry = name;
    InsertValue(value, key, source, depth + 1,
                [&](auto&& node) { t.insert_or_assign(entry, std::move(node)); });
  }
  return t;
}

toml::array ToTomlArray(const nlohmann::ordered_json& j, const std::string& key,
                        const std::string& source, int depth) {
  if (depth > kMaxPlantNesting) FailTooDeep(source, key, depth);
  toml::array a;
  for (std::size_t i = 0; i < j.size(); ++i) {
    InsertValue(j[i], fmt::format("{}[{}]", key, i), source, depth + 1,
                [&](auto&& node) { a.push_back(std::move(node)); });
  }
  return a;
}

template <typename Insert>
void InsertValue(const nlohmann::ordered_json& v, const std::string& key, const std::string& source,
                 int depth, Insert&& insert) {
  switch (v.type()) {
    case nlohmann::ordered_json::value_t::object:
      insert(ToTomlTable(v, key, source, depth));
      return;
    case nlohmann::ordered_json::value_t::array:
      insert(ToTomlArray(v, key, source, depth));
      return;
    case nlohmann::ordered_json::value_t::string: insert(v.get<std::string>()); return;
    case nlohmann::ordered_json::value_t::boolean: insert(v.get<bool>()); return;
    case nlohmann::ordered_json::value_t::number_integer: insert(v.get<std::int64_t>()); return;
    case nlohmann::ordered_json::value_t::number_unsigned: {
      const std::uint64_t u = v.get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        FailKey(source, key, fmt::format("the integer {}", u), "an integer below 2^63");
      insert(static_cast<std::int64_t>(u));
      return;
    }
    case nlohmann::ordered_json::value_t::number_float: {
      const double d = v.get<double>();
      if (!std::isfinite(d)) FailKey(source, key, fmt::format("{}", d), "finite");
      insert(d);
      return;
    }
    case nlohmann::ordered_json::value_t::null:
      FailKey(source, key, "null", "a value (leave the key out instead)");
    case nlohmann::ordered_json::value_t::binary:
    case nlohmann::ordered_json::value_t::discarded: break;
  }
  FailKey(source, key, "an unknown JSON value", "a plant-file value");
}

toml::table TableFromJson(const nlohmann::ordered_json& j, const std::string& source) {
  if (!j.is_object())
    throw InputError(source + ": the JSON plant file is not an object, but must be one with the "
                              "tables plant, disturbance, controller, bmsb and bound");
  return ToTomlTable(j, "", source, 1);
}

toml::table TableFromJsonText(const std::string& text, const std::string& source) {
  RequirePlantTextSize(text, source);
  RequireNoNulByte(text, source);
  JsonPlantSax sax(text, source);
  // strict: nothing but whitespace after the value. nlohmann skips one leading
  // UTF-8 byte-order mark, the rule of TOML files too (WithoutByteOrderMark).
  nlohmann::json::sax_parse(text, &sax, nlohmann::json::input_format_t::json, true);
  return sax.Take();
}

bool IsKeyWord(const std::string& word) {
  return !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

// {value = VALUE} for the value text of an override of `key` (a bare word is a
// string). VALUE is one TOML value on one line: no control character (a newline
// would end it and start a key or a [table] of the plant as used, issue 26 class
// 6), no comment, within the limits of a plant file (RequireTomlWithinLimits:
// depth, numbers beyond a double, named as the key).
toml::table ParseValue(const std::string& key, const std::string& value_text,
                       const std::string& assignment) {
  const std::string where = fmt::format("--set '{}'", PrintableText(assignment));
  const auto refuse = [&](const std::string& what) {
    throw InputError(fmt::format("{}: the value '{}' is {}, but must be one TOML value (a number, "
                                 "true/false, a quoted string, an array or an inline table) on "
                                 "one line, without a comment",
                                 where, PrintableText(value_text), what));
  };
  for (const char c : value_text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7F) refuse(fmt::format("text with the control character \\x{:02x}", u));
  }
  toml::table parsed;
  bool is_toml = false;
  std::string text;  // as toml++ sees it: ASCII (lib/plant_table.h)
  try {
    text = AsciiTomlText(key + " = " + value_text, where);
  } catch (const InputError&) {  // not TOML (non-ASCII outside a string): the rule below
  }
  if (!text.empty()) {
    if (RequireTomlWithinLimits(text, where)) refuse("text with a comment ('#' outside a string)");
    try {
      parsed = ParseAsciiToml(text, "");
      is_toml = true;
    } catch (const toml::parse_error&) {  // not TOML: the rule below
    }
  }
  toml::table out;
  if (is_toml) {
    toml::node* node = &parsed;
    std::stringstream in(key);
    for (std::string part; node && std::getline(in, part, '.');)
      node = node->is_table() ? node->as_table()->get(part) : nullptr;
    if (!node) refuse("no value of this key");  // cannot happen for a dotted key of words
    out.insert_or_assign("value", std::move(*node));
    return out;
  }
  // A bare word (gaussian, student-t) is a string; anything else is malformed.
  const bool bare = !value_text.empty() &&
                    value_text.find_first_of("[]{}\"'=#\n") == std::string::npos;
  if (!bare)
    throw InputError(fmt::format("{}: the value '{}' is not a TOML value (a number, "
                                 "true/false, a quoted string or an array)",
                                 where, PrintableText(value_text)));
  out.insert_or_assign("value", value_text);
  return out;
}

nlohmann::json NodeJson(const toml::node& node) {
  if (const auto* t = node.as_table()) {
    nlohmann::json out = nlohmann::json::object();
    for (auto&& [k, v] : *t) out[std::string(k.str())] = NodeJson(v);
    return out;
  }
  if (const auto* a = node.as_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (const toml::node& v : *a) out.push_back(NodeJson(v));
    return out;
  }
  if (const auto* i = node.as_integer()) return i->get();
  if (const auto* f = node.as_floating_point()) return f->get();
  if (const auto* b = node.as_boolean()) return b->get();
  if (const auto* s = node.as_string()) return s->get();
  std::ostringstream text;  // dates and times: as TOML writes them
  node.visit([&text](auto&& v) { text << v; });
  return text.str();
}

// Sets table[name] = value; an inline table given for a table already there is
// merged into it key by key (`--set bound={delta=0.05}` keeps bound.epsilon;
// docs/plant-file.md).
void Assign(toml::table& table, const std::string& name, toml::node&& value) {
  toml::node* existing = table.get(name);
  if (existing && existing->is_table() && value.is_table()) {
    toml::table& target = *existing->as_table();
    for (auto&& [k, v] : *value.as_table()) Assign(target, std::string(k.str()), std::move(v));
    return;
  }
  table.insert_or_assign(name, std::move(value));
}

// The dotted keys that an override of `key` with `value` sets: the key itself,
// or for an inline table every key inside it.
void SetKeys(const std::string& key, const toml::node& value, std::vector<std::string>& out) {
  const toml::table* t = value.as_table();
  if (!t || t->empty()) {
    out.push_back(key);
    return;
  }
  for (auto&& [k, v] : *t) SetKeys(key + "." + std::string(k.str()), v, out);
}

// The same key, or one a table of the other.
bool KeysOverlap(const std::string& a, const std::string& b) {
  const auto inside = [](const std::string& outer, const std::string& inner) {
    return inner.size() > outer.size() && inner.compare(0, outer.size(), outer) == 0 &&
           inner[outer.size()] == '.';
  };
  return a == b || inside(a, b) || inside(b, a);
}

// Throws when a key of `keys` (set by `assignment`) overlaps one of `earlier`.
void RequireNewKeys(const std::vector<std::string>& keys, const std::string& assignment,
                    std::vector<std::pair<std::string, std::string>>& earlier) {
  for (const std::string& k : keys) {
    for (const auto& [other, other_assignment] : earlier) {
      if (KeysOverlap(k, other))
        throw InputError(fmt::format(
            "--set '{}': key '{}' is set a second time (first by --set '{}'), but must be set "
            "at most once",
            PrintableText(assignment), PrintableText(k), PrintableText(other_assignment)));
    }
  }
  for (const std::string& k : keys) earlier.emplace_back(k, assignment);
}

// Applies one "TABLE.KEY=VALUE" to `root`.
void ApplyOverride(toml::table& root, const std::string& key, toml::table&& parsed,
                   const std::string& assignment, const std::string& source) {
  std::vector<std::string> parts;
  std::stringstream in(key);
  for (std::string part; std::getline(in, part, '.');) parts.push_back(part);
  toml::table* table = &root;
  std::string path;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    path += (i ? "." : "") + parts[i];
    toml::node* node = table->get(parts[i]);
    if (!node) {
      table->insert_or_assign(parts[i], toml::table{});
      node = table->get(parts[i]);
    }
    if (!node->is_table())
      FailKey(source, path, "not a table",
              fmt::format("a table for --set '{}'", PrintableText(assignment)));
    table = node->as_table();
  }
  Assign(*table, parts.back(), std::move(*parsed.get("value")));
}

// Applies the overrides in order; refuses one that sets a key set before.
void ApplyOverrides(toml::table& root, const std::vector<std::string>& overrides,
                    const std::string& source) {
  std::vector<std::pair<std::string, std::string>> set;  // key, its assignment
  for (const std::string& o : overrides) {
    const auto [key, value_text] = SplitOverride(o);
    toml::table parsed = ParseValue(key, value_text, o);
    std::vector<std::string> keys;
    SetKeys(key, *parsed.get("value"), keys);
    RequireNewKeys(keys, o, set);
    ApplyOverride(root, key, std::move(parsed), o, source);
  }
}

Problem Validate(const toml::table& root, const std::string& source,
                 const std::vector<std::string>& overrides) {
  Problem p = ParsePlantTable(root, source);
  p.overrides = overrides;
  return p;
}

// The TOML writer of TomlText. It is ours rather than toml++'s `operator<<`:
// toml++ 3's formatter converts log10 of a float below 0.1 in magnitude to size_t
// when it measures an array (toml_formatter.inl, toml_formatter_count_inline_columns),
// which is undefined behaviour (the sanitized tests stop there), and the layout it
// chooses then depends on the compiler. Arrays are written inline, tables as
// [dotted.headers] after their keys' values, keys in toml++'s (sorted) order.
std::string TomlKey(std::string_view key) {
  const bool bare = !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-';
  });
  return bare ? std::string(key) : TomlString(key);
}

void WriteTomlValue(std::ostream& out, const toml::node& node) {
  if (const auto* a = node.as_array()) {
    out << "[";
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (i > 0) out << ", ";
      WriteTomlValue(out, *a->get(i));
    }
    out << "]";
  } else if (const auto* t = node.as_table()) {
    out << "{";
    bool first = true;
    for (const auto& [k, v] : *t) {
      out << (first ? " " : ", ") << TomlKey(k.str()) << " = ";
      WriteTomlValue(out, v);
      first = false;
    }
    out << (first ? "}" : " }");
  } else if (const auto* str = node.as_string()) {
    out << TomlString(str->get());
  } else if (const auto* i = node.as_integer()) {
    out << i->get();
  } else if (const auto* d = node.as_floating_point()) {
    // The shortest text that reads back as the same double, kept a float for TOML
    // ("3" would read back as an integer).
    const double v = d->get();
    std::string text = std::isnan(v)   ? std::string("nan")
                       : std::isinf(v) ? std::string(v < 0 ? "-inf" : "inf")
                                       : fmt::format("{}", v);
    if (text.find_first_of(".eni") == std::string::npos) text += ".0";
    out << text;
  } else if (const auto* b = node.as_boolean()) {
    out << (b->get() ? "true" : "false");
  } else if (const auto* date = node.as_date()) {
    out << date->get();
  } else if (const auto* time = node.as_time()) {
    out << time->get();
  } else if (const auto* date_time = node.as_date_time()) {
    out << date_time->get();
  }
}

void WriteTomlTable(std::ostream& out, const toml::table& table, const std::string& header) {
  for (const auto& [k, v] : table) {
    if (v.is_table()) continue;
    out << TomlKey(k.str()) << " = ";
    WriteTomlValue(out, v);
    out << "\n";
  }
  for (const auto& [k, v] : table) {
    if (!v.is_table()) continue;
    const std::string name = header.empty() ? TomlKey(k.str()) : header + "." + TomlKey(k.str());
    out << "\n[" << name << "]\n";
    WriteTomlTable(out, *v.as_table(), name);
  }
}

std::string TomlText(const toml::table& root, const std::string& path,
                     const std::vector<std::string>& overrides) {
  // The header is one comment line whatever the file name and the --set values hold:
  // a newline there ended the comment and injected a table (issue 26, class 6), and
  // TOML allows no other control character in a comment. Those and every non-ASCII
  // byte (a file name need not be UTF-8) are written as \xNN.
  // PrintableText (lib/plant_file.h), whole.
  const auto comment_text = [](std::string_view text) {
    return PrintableText(text, std::string::npos);
  };
  std::ostringstream out;
  out << "# The plant file " << comment_text(std::filesystem::path(path).filename().string())
      << " as used";
  if (!overrides.empty()) {
    out << ", with";
    for (const std::string& o : overrides) out << " --set " << comment_text(o);
  }
  out << "\n";
  // A plant without a name key took its name from the file name: written out, so
  // that this file read back is the plant that ran, name included.
  if (!root.contains("name")) out << "name = " << TomlString(DefaultPlantName(path)) << "\n";
  WriteTomlTable(out, root, "");
  return out.str();
}

}  // namespace

std::string TomlString(std::string_view text) {
  std::string out = "\"";
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7F) {
      out += fmt::format("\\u{:04X}", u);
    } else if (u < 0x80) {
      out += c;
    } else {
      // Non-ASCII: the code point of one well-formed UTF-8 sequence as its escape,
      // so that the file is ASCII; a byte of no such sequence (which no TOML or JSON
      // reader lets through) as U+FFFD.
      const std::optional<Utf8Char> ch = DecodeUtf8At(text, i);
      out += TomlEscapeOf(ch ? ch->code : 0xFFFD);
      if (ch) i += ch->length - 1;
    }
  }
  return out + "\"";
}

bool IsJsonPlantName(const std::string& path) {
  return std::filesystem::path(path).extension() == ".json";
}

std::pair<std::string, std::string> SplitOverride(const std::string& assignment) {
  const auto fail = [&]() -> std::pair<std::string, std::string> {
    throw InputError(fmt::format("--set '{}': must be TABLE.KEY=VALUE with a plant-file key "
                                 "(e.g. controller.u_max=2.5; keys in docs/plant-file.md)",
                                 PrintableText(assignment)));
  };
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos) return fail();
  const std::string key = assignment.substr(0, eq);
  std::string value = assignment.substr(eq + 1);
  std::stringstream in(key);
  int words = 0;
  for (std::string part; std::getline(in, part, '.'); ++words) {
    if (!IsKeyWord(part)) return fail();
  }
  if (words == 0 || key.back() == '.' || value.empty()) return fail();
  return {key, value};
}

void RequireDistinctOverrideKeys(const std::vector<std::string>& assignments) {
  std::vector<std::pair<std::string, std::string>> set;
  for (const std::string& a : assignments) RequireNewKeys({SplitOverride(a).first}, a, set);
}

nlohmann::json OverrideValueJson(const std::string& value_text) {
  return NodeJson(*ParseValue("value", value_text, "VALUE=" + value_text).get("value"));
}

Problem ParsePlantJson(const std::string& json_text, const std::string& source_name) {
  return ParsePlantTable(TableFromJsonText(json_text, source_name), source_name);
}

PlantSource PlantFromJson(const nlohmann::ordered_json& plant, const std::string& source_name,
                          const std::vector<std::string>& overrides) {
  toml::table root = TableFromJson(plant, source_name);
  ApplyOverrides(root, overrides, source_name);
  return PlantSource{Validate(root, source_name, overrides), TomlText(root, source_name, overrides)};
}

PlantSource ReadPlantSource(const std::string& path, const std::vector<std::string>& overrides) {
  const std::string text = ReadPlantFileText(path);
  const bool json = IsJsonPlantName(path);
  toml::table root = json ? TableFromJsonText(text, path) : ParseTomlTable(text, path);
  ApplyOverrides(root, overrides, path);
  PlantSource s{Validate(root, path, overrides), ""};
  s.problem.source_path = path;
  if (json || !overrides.empty()) {
    s.toml_text = TomlText(root, path, overrides);
  } else if (root.contains("name")) {
    s.toml_text = text;  // byte for byte
  } else {
    // The name came from the file name, which the copy beside a report does not
    // have: it leads the copy (a top-level key before any table, after a BOM), so
    // that the copy read back is the plant that ran, name included.
    const std::size_t bom = text.size() - WithoutByteOrderMark(text).size();
    s.toml_text = text.substr(0, bom) + "name = " + TomlString(s.problem.name) + "\n" +
                  text.substr(bom);
  }
  return s;
}

Problem LoadPlant(const std::string& path, const std::vector<std::string>& overrides) {
  if (overrides.empty()) return LoadPlantFile(path);
  return ReadPlantSource(path, overrides).problem;
}

}  // namespace boundcheck
