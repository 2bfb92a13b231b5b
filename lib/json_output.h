#pragma once
// The envelope of every JSON output of boundcheck (bounds, simulate, check,
// sweep, results.json; docs/schema/): top-level
//   "format"             "boundcheck.<kind>", e.g. "boundcheck.bounds";
//   "version"            kJsonFormatVersion, the version of that format (an
//                        integer, raised when a key changes meaning or goes);
//   "boundcheck_version" the program's version;
//   "notes"              an array of strings: why a value is null (every
//                        undefined or non-finite number is JSON null).
// Readers check `format` and `version`; keys may be added within a version.

#include <string>
#include <string_view>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace boundcheck {

inline constexpr int kJsonFormatVersion = 1;

// `body` (an object) with the envelope keys set and every non-finite number in
// it replaced by null, each with the note "<path> is +inf (not a JSON number): null"
// appended to "notes" (created when absent; an existing array is kept first).
// Paths are JSON pointers ("/checks/3/bound").
nlohmann::json VersionedJson(std::string_view kind, nlohmann::json body);

// A double as JSON: the number, or null when it is not finite (the caller
// records why, e.g. with VersionedJson's notes).
nlohmann::json FiniteOrNull(double value);

// A matrix as JSON rows (an array of arrays of numbers).
nlohmann::json MatrixToJson(const Eigen::MatrixXd& M);

// "+inf", "-inf" or "nan" for a non-finite value ("" for a finite one).
std::string NonFiniteName(double value);

}  // namespace boundcheck
