#pragma once
// Shared formatting of the report renderers (report.md, checks.md, results.json,
// the summary page): fixed number formats, JSON helpers and whole-file text I/O.
// The escapers of every output language (Markdown table cells, GFM text, shell
// words, gnuplot strings, HTML) are in escape.h, included here.

#include <Eigen/Dense>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/report/escape.h"

namespace boundcheck::report {

// Fixed number formats of the report: 6 significant digits ("{:.6g}"),
// "+inf", "-inf", "nan".
std::string FormatNumber(double value);
// A matrix as [[a, b], [c, d]] (FormatNumber entries); a vector as [a, b].
std::string FormatMatrix(const Eigen::MatrixXd& M);
std::string FormatVector(const Eigen::VectorXd& v);
// FormatNumber of the value, or "—" when there is none.
std::string Opt(const std::optional<double>& v);
std::string Opt(const std::optional<std::uint64_t>& v);

// A JSON value as the report's tables print it: null as "—", booleans as
// yes/no, numbers with FormatNumber, strings as they are.
std::string JsonValueText(const nlohmann::json& v);
// Non-finite entries as null.
nlohmann::json JsonArray(const std::vector<double>& v);

// `json` with every floating-point number rounded to `digits` significant
// digits and every non-finite one as null (integers, strings and the rest
// unchanged).
nlohmann::json RoundNumbers(const nlohmann::json& json, int digits = 10);

// Reads a text file whole (InputError naming it when it cannot be read).
std::string ReadTextFile(const std::filesystem::path& path);
// Writes a text file (InputError naming it when it cannot be written).
void WriteTextFile(const std::filesystem::path& path, const std::string& text);

}  // namespace boundcheck::report
