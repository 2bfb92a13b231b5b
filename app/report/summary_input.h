#pragma once
// What `boundcheck summary` reads from a report folder it did not make (a
// copied or downloaded report): results.json is checked in full before any of
// it is used, so that no text from it reaches a figure script or the page
// unless it is of the expected kind (plant names in the safe set of
// lib/plant_file.h, modes and assumption labels from fixed sets, numbers as
// numbers), and no missing key or wrong type ends as an internal error.

#include <string>

#include <nlohmann/json.hpp>

namespace boundcheck::report {

// Throws InputError in the plant file's message shape,
//   "<file>: key 'plant.name' is \"a`b`\", but must be ...",
// for the first key of `results` (read from `file`) that `WriteSummary`
// uses and that is missing or not as boundcheck writes it.
void ValidateSummaryInput(const nlohmann::json& results, const std::string& file);

}  // namespace boundcheck::report
