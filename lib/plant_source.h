#pragma once
// Where a plant comes from besides a TOML file: JSON plant files, plants given
// as tables (the Python module's dicts) and overrides on the command line
// (`--set TABLE.KEY=VALUE`). Every one becomes the same TOML table that the
// plant-file reader validates (ParsePlantTable, lib/plant_table.h): one
// validation path, the same messages, keys named in the TOML dotted form
// ('controller.u_max', 'plant.A[1][0]').
//
// JSON plant files have the tables and keys of TOML ones (docs/plant-file.md):
//   {"plant": {"A": [[1, 0.1], [0, 1]], ...}, "controller": {"u_max": 2.5, ...}, ...}
// A JSON integer is a TOML integer and a JSON number with a '.' or an exponent a
// TOML float, so `"k": 2` is an integer and `"k": 2.0` is rejected as in TOML.
// JSON null is no plant-file value: "<file>: key 'bmsb.p' is null, but must be
// a value (leave the key out instead)". Malformed JSON:
//   "<file>: malformed JSON at line L, column C: <reason>".
// The JSON reader is nlohmann's SAX parser, which does not recurse, building the
// TOML table event by event with the limits of lib/plant_file.h checked first:
// nesting at most kMaxPlantNesting, no key twice in an object ("<file>: key
// 'controller.u_max' is given twice, ..."), no number beyond a double (1e400,
// 1e-400: "<file>: key '...' is 1e400, but must be 0 or of magnitude in ...").
//
// An override "TABLE.KEY=VALUE" sets one key (creating its tables) before
// validation. VALUE is one TOML value (2.5, 3, true, "gaussian", [[1, 0], [0, 1]],
// {delta = 0.05}) on one line: a control character or a comment is refused ("--set
// '...': the value '...' is text with ..., but must be one TOML value ..."). A bare
// word that is no TOML value is a string (law=gaussian). An inline table merges
// into the table key by key (bound={delta = 0.05} keeps bound.epsilon). A key set
// twice, or a table and a key inside it, is refused. A bad override:
//   "--set 'controller.u_max': must be TABLE.KEY=VALUE ...".

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "lib/problem.h"

namespace boundcheck {

// A plant with the text it was read from.
struct PlantSource {
  Problem problem;  // problem.overrides: the --set assignments applied, in order
  // The plant file as used, as TOML: the file byte for byte when it is TOML and
  // no override applies (after a `name = "..."` line when it has no name, which
  // it took from the file name); otherwise the validated table written out as
  // TOML, after a comment naming the file and the overrides. Read back, it is the
  // same plant, every number to the bit.
  std::string toml_text;
};

// Reads the plant file at `path` (TOML, or JSON when the name ends in ".json"),
// applies `overrides` ("TABLE.KEY=VALUE", in order) and validates. Throws
// InputError naming the file (or the override) and the key.
PlantSource ReadPlantSource(const std::string& path, const std::vector<std::string>& overrides = {});

// The same returning the problem only.
Problem LoadPlant(const std::string& path, const std::vector<std::string>& overrides = {});

// A JSON plant file's text; `source_name` as for ParsePlantToml.
Problem ParsePlantJson(const std::string& json_text, const std::string& source_name);

// A plant given as a JSON object with the tables and keys of a plant file (the
// Python module's dicts), plus overrides. `source_name` stands for the file name.
// Its toml_text is the table written out as TOML.
PlantSource PlantFromJson(const nlohmann::ordered_json& plant, const std::string& source_name,
                          const std::vector<std::string>& overrides = {});

// An override's VALUE as JSON (a TOML value, or a bare word as a string):
// "2.5" -> 2.5, "3" -> 3, "gaussian" -> "gaussian", "[1, 2]" -> [1, 2]. Throws
// InputError as an override with this value would.
nlohmann::json OverrideValueJson(const std::string& value_text);

// TEXT as a TOML basic string: quoted, with '"', '\\' and the control characters
// (U+0000-U+001F, U+007F) escaped, and every non-ASCII character of well-formed
// UTF-8 as \uXXXX / \UXXXXXXXX (a byte of no UTF-8 sequence as \uFFFD), so that
// the text is ASCII. The plant as used (PlantSource::toml_text) is written with it.
std::string TomlString(std::string_view text);

// Refuses (InputError "--set '...': key '...' is set a second time ...") two
// assignments of one key, or of a table and a key inside it. ReadPlantSource
// applies the same rule, with the keys inside TABLE={...} values; `sweep`
// calls this on its axes before any work.
void RequireDistinctOverrideKeys(const std::vector<std::string>& assignments);

// Splits "TABLE.KEY=VALUE" into its key and value text; throws InputError
// ("--set '...': must be TABLE.KEY=VALUE ...") when there is no '=' or the
// key is not dotted words.
std::pair<std::string, std::string> SplitOverride(const std::string& assignment);

}  // namespace boundcheck
