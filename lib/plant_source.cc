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

namespace boundcheck {
namespace {

[[noreturn]] void FailKey(const std::string& source, const std::string& key,
                          const std::string& found, const std::string& expected) {
  throw InputError(fmt::format("{}: key '{}' is {}, but must be {}", source, key, found, expected));
}

toml::array ToTomlArray(const nlohmann::ordered_json& j, const std::string& key,
                        const std::string& source);

// One JSON value as a TOML node of the same kind, inserted by `insert`.
template <typename Insert>
void InsertValue(const nlohmann::ordered_json& v, const std::string& key, const std::string& source,
                 Insert&& insert);

toml::table ToTomlTable(const nlohmann::ordered_json& j, const std::string& path,
                        const std::string& source) {
  toml::table t;
  for (const auto& [name, value] : j.items()) {
    const std::string key = path.empty() ? name : path + "." + name;
    // A named copy: clang before 16 cannot capture a structured binding (the fuzzer's build).
    const std::string& entry = name;
    InsertValue(value, key, source, [&](auto&& node) { t.insert_or_assign(entry, std::move(node)); });
  }
  return t;
}

toml::array ToTomlArray(const nlohmann::ordered_json& j, const std::string& key,
                        const std::string& source) {
  toml::array a;
  for (std::size_t i = 0; i < j.size(); ++i) {
    InsertValue(j[i], fmt::format("{}[{}]", key, i), source,
                [&](auto&& node) { a.push_back(std::move(node)); });
  }
  return a;
}

template <typename Insert>
void InsertValue(const nlohmann::ordered_json& v, const std::string& key, const std::string& source,
                 Insert&& insert) {
  switch (v.type()) {
    case nlohmann::ordered_json::value_t::object: insert(ToTomlTable(v, key, source)); return;
    case nlohmann::ordered_json::value_t::array: insert(ToTomlArray(v, key, source)); return;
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
    case nlohmann::ordered_json::value_t::number_float: insert(v.get<double>()); return;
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
  return ToTomlTable(j, "", source);
}

toml::table TableFromJsonText(const std::string& text, const std::string& source) {
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(text);
  } catch (const nlohmann::ordered_json::parse_error& e) {
    // e.byte: 1-based offset of the character at which parsing failed.
    const std::size_t at = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n');
    const std::size_t last_newline = text.rfind('\n', at == 0 ? 0 : at - 1);
    const std::size_t column = last_newline == std::string::npos || at == 0 ? at + 1 : at - last_newline;
    std::string reason = e.what();
    if (const auto colon = reason.find(": "); colon != std::string::npos) reason = reason.substr(colon + 2);
    throw InputError(fmt::format("{}: malformed JSON at line {}, column {}: {}", source, line, column,
                                 reason));
  }
  return TableFromJson(j, source);
}

bool IsKeyWord(const std::string& word) {
  return !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

// {value = VALUE} for an override's value text (a bare word is a string).
toml::table ParseValue(const std::string& value_text, const std::string& assignment) {
  toml::table parsed;
  bool is_toml = false;
  try {
    const std::string text = "value = " + value_text;
    // Not valid TOML either way, and toml++ must never see it (lib/plant_table.h).
    RequireAsciiOutsideStringsAndComments(text, "--set");
    parsed = toml::parse(text);
    is_toml = true;
  } catch (const InputError&) {  // not TOML (non-ASCII outside a string): the rule below
  } catch (const toml::parse_error&) {  // not TOML: the rule below
  }
  if (!is_toml) {
    // A bare word (gaussian, student-t) is a string; anything else is malformed.
    const bool bare = !value_text.empty() &&
                      value_text.find_first_of("[]{}\"'=#\n") == std::string::npos;
    if (!bare)
      throw InputError(fmt::format("--set '{}': the value '{}' is not a TOML value (a number, "
                                   "true/false, a quoted string or an array)",
                                   assignment, value_text));
    parsed.insert_or_assign("value", value_text);
  }
  return parsed;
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

// Applies one "TABLE.KEY=VALUE" to `root`.
void ApplyOverride(toml::table& root, const std::string& assignment, const std::string& source) {
  const auto [key, value_text] = SplitOverride(assignment);
  toml::table parsed = ParseValue(value_text, assignment);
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
      FailKey(source, path, "not a table", fmt::format("a table for --set '{}'", assignment));
    table = node->as_table();
  }
  table->insert_or_assign(parts.back(), std::move(*parsed.get("value")));
}

void ApplyOverrides(toml::table& root, const std::vector<std::string>& overrides,
                    const std::string& source) {
  for (const std::string& o : overrides) ApplyOverride(root, o, source);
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
  std::ostringstream out;
  out << "# The plant file " << std::filesystem::path(path).filename().string() << " as used";
  if (!overrides.empty()) {
    out << ", with";
    for (const std::string& o : overrides) out << " --set " << o;
  }
  out << "\n";
  WriteTomlTable(out, root, "");
  return out.str();
}

}  // namespace

std::string TomlString(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7F) {
      out += fmt::format("\\u{:04X}", u);
    } else {
      out += c;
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
                                 assignment));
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

nlohmann::json OverrideValueJson(const std::string& value_text) {
  return NodeJson(*ParseValue(value_text, "VALUE=" + value_text).get("value"));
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
  s.toml_text = (!json && overrides.empty()) ? text : TomlText(root, path, overrides);
  return s;
}

Problem LoadPlant(const std::string& path, const std::vector<std::string>& overrides) {
  if (overrides.empty()) return LoadPlantFile(path);
  return ReadPlantSource(path, overrides).problem;
}

}  // namespace boundcheck
