#pragma once
// The plant-file reader's one validation path, for front-ends that build the
// TOML table themselves (lib/plant_source.h: JSON plant files, tables from
// Python, --set overrides). Same checks, order and messages as ParsePlantToml.

#include <string>

#include <toml++/toml.h>

#include "lib/problem.h"

namespace boundcheck {

// Validates `root` as a whole plant file; `source_name` stands for the file
// name in messages and gives the default `name` (its stem). Throws InputError.
// Problem::source_path is "".
Problem ParsePlantTable(const toml::table& root, const std::string& source_name);

// TOML text as a table; malformed TOML throws InputError
//   "<file>: malformed TOML at line L, column C: <toml++ description>".
toml::table ParseTomlTable(const std::string& toml_text, const std::string& source_name);

// The bytes of the plant file at `path`; throws InputError
//   "<file>: cannot read the plant file: <reason>".
std::string ReadPlantFileText(const std::string& path);

// A plant file whose name ends in ".json" is JSON (lib/plant_source.h).
bool IsJsonPlantName(const std::string& path);

}  // namespace boundcheck
