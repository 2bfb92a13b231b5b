#pragma once
// What `boundcheck summary` reads from a report folder it did not make (a
// copied or downloaded report): results.json is checked in full before any of
// it is used, so that no text from it reaches a figure script or the page
// unless it is of the expected kind (plant names in the safe set of
// lib/plant_file.h, modes and assumption labels from fixed sets, numbers as
// numbers), and no missing key or wrong type ends as an internal error.

#include <cstddef>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace boundcheck::report {

// The largest results.json `summary` reads (a certify report's is a few tens of
// KB) and the longest array in it (grids, x0, Sigma_W rows, findings).
inline constexpr std::size_t kMaxSummaryInputBytes = std::size_t{16} << 20;
inline constexpr std::size_t kMaxSummaryArray = 100000;

// Reads `file` (a report folder's results.json) as untrusted JSON: a regular
// file only (a FIFO or a device is refused before it is opened for reading;
// opened without blocking), at most kMaxSummaryInputBytes (checked before
// reading), nested at most 64 deep, no key twice in one object, every number
// finite (lib/untrusted_json.h). InputError naming the file otherwise.
nlohmann::json ReadSummaryInput(const std::filesystem::path& file);

// Throws InputError in the plant file's message shape,
//   "<file>: key 'plant.name' is \"a`b`\", but must be ...",
// for the first key of `results` (read from `file`) that `WriteSummary`
// uses and that is missing or not as boundcheck writes it.
void ValidateSummaryInput(const nlohmann::json& results, const std::string& file);

}  // namespace boundcheck::report
