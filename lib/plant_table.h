#pragma once
// The plant-file reader's one validation path, for front-ends that build the
// TOML table themselves (lib/plant_source.h: JSON plant files, tables from
// Python, --set overrides). Same checks, order and messages as ParsePlantToml.

#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "lib/problem.h"

namespace boundcheck {

// Validates `root` as a whole plant file; `source_name` stands for the file
// name in messages and gives the default `name` (its stem). Throws InputError.
// Problem::source_path is "".
Problem ParsePlantTable(const toml::table& root, const std::string& source_name);

// TOML text as a table; malformed TOML throws InputError
//   "<file>: malformed TOML at line L, column C: <toml++ description>".
// Calls RequireAsciiOutsideStringsAndComments first.
toml::table ParseTomlTable(const std::string& toml_text, const std::string& source_name);

// Refuses TOML text with a non-ASCII character outside a comment, a one-line
// string and a multi-line literal string (InputError "<source>: malformed TOML
// at line L, column C: ..."). TOML allows none there but in multi-line basic
// strings, which no plant-file key needs; and toml++ 3.x, which reads the
// plant files, has undefined
// behaviour on some of them there (its is_non_ascii_horizontal_whitespace
// reaches TOML_UNREACHABLE for U+00A1..U+0499 and U+2DAE..U+31A7 but
// U+3000, e.g. `x0 = [1.0, 1.\u03E2]`, found by the fuzzer): a plant file is
// untrusted, so they never reach it.
void RequireAsciiOutsideStringsAndComments(std::string_view toml_text,
                                           const std::string& source_name);

// The bytes of the plant file at `path`; throws InputError
//   "<file>: cannot read the plant file: <reason>".
std::string ReadPlantFileText(const std::string& path);

// A plant file whose name ends in ".json" is JSON (lib/plant_source.h).
bool IsJsonPlantName(const std::string& path);

}  // namespace boundcheck
