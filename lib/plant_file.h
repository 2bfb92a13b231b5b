#pragma once
// Reading and validating plant files (TOML). The keys are a contract; README.md
// documents every one of them.

#include <string>

#include "lib/problem.h"

namespace boundcheck {

// Parses and validates a plant file. Throws InputError naming the file, the key,
// the value and what was expected; nothing is written anywhere.
Problem LoadPlantFile(const std::string& path);

// Same, from TOML text; `source_name` stands for the file name in messages.
Problem ParsePlantToml(const std::string& toml_text, const std::string& source_name);

}  // namespace boundcheck
