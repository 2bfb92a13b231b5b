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
// Parses AsciiTomlText of the text (below).
toml::table ParseTomlTable(const std::string& toml_text, const std::string& source_name);

// TOML text as toml++ may see it: ASCII only. toml++ 3.x, which reads the plant
// files, has undefined behaviour on some non-ASCII characters (its
// is_non_ascii_horizontal_whitespace reaches TOML_UNREACHABLE for U+00A1..U+0499
// and U+2DAE..U+31A7 but U+3000) wherever it tests for whitespace; a plant file is
// untrusted. An earlier guard let non-ASCII text through where it read a string,
// and twice the fuzzer found text that the guard read as a string and toml++ did
// not (`x0 = [1.0, 1.\u03E2]`, `[[0"x=[[1\u00A1]]`). Now the text toml++ reads is
// ASCII however it tokenises it, with the same value wherever both read the same
// TOML:
//   - refused (InputError "<source>: malformed TOML at line L, column C: ..."): a
//     non-ASCII character outside a comment, a one-line string and a '''literal'''
//     string (TOML allows none there but in """multi-line""" strings, which no
//     plant-file key needs), bytes that are not UTF-8, a quote where TOML has no
//     key or value (after a character other than = [ , { . or a line's start), a
//     backslash before a non-ASCII character;
//   - rewritten: in a comment each non-ASCII character becomes '?'; in a basic
//     string, its escape \uXXXX or \UXXXXXXXX (TomlEscapeOf); a literal string that
//     holds one becomes the basic string of the same value.
// toml++'s columns past a rewritten character on its line may differ.
std::string AsciiTomlText(std::string_view toml_text, const std::string& source_name);

// toml::parse of the output of AsciiTomlText: the one call of toml++'s parser.
// Aborts (BOUNDCHECK_ASSERT: a defect, never an input error) if the text holds a
// byte above 0x7F; throws toml::parse_error if it is not TOML.
toml::table ParseAsciiToml(std::string_view ascii_text, std::string_view source_name);

// A code point as TOML's basic-string escape: \uXXXX, or \UXXXXXXXX beyond U+FFFF.
std::string TomlEscapeOf(char32_t code);

// Refuses, before toml++ sees it, TOML text that nests deeper than
// kMaxPlantNesting (lib/plant_file.h; headers, dotted keys, arrays and inline
// tables counted together: toml++ 3 recurses over them and a 50 000-deep dotted
// key overflows the stack) and a number that no double or 64-bit integer holds
// (1e400, 1e-400, 2^63: toml++ names no key for them). Messages:
//   "<source>: malformed TOML at line L, column C: the nesting is N deep, but must
//    be at most 64 deep ...",
//   "<source>: key 'plant.A[0][1]' is 1e400, but must be 0 or of magnitude in
//    [1e-100, 1e100] (...)".
// Expects the output of AsciiTomlText. Returns whether
// the text has a comment (a --set value must have none).
bool RequireTomlWithinLimits(std::string_view toml_text, const std::string& source_name);

// `text` without one leading UTF-8 byte-order mark (EF BB BF): the rule of both
// plant-file formats (docs/plant-file.md, "Limits").
std::string_view WithoutByteOrderMark(std::string_view text);

// Refuses text longer than kMaxPlantFileBytes (InputError "<source>: the plant
// file has N bytes, but must have at most M").
void RequirePlantTextSize(std::string_view text, const std::string& source_name);

// The bytes of the plant file at `path`; throws InputError
//   "<file>: cannot read the plant file: <reason>".
// Only a regular file is opened (stat before, fstat after a non-blocking open, so
// that a FIFO swapped in between cannot block), and at most kMaxPlantFileBytes
// are read.
std::string ReadPlantFileText(const std::string& path);

// A plant file whose name ends in ".json" is JSON (lib/plant_source.h).
bool IsJsonPlantName(const std::string& path);

}  // namespace boundcheck
