#include "app/report/format.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "bounds/quantities_io.h"
#include "lib/errors.h"
#include "lib/strings.h"

namespace boundcheck::report {

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "+inf" : "-inf";
  if (value == 0.0) return "0";  // also -0
  return fmt::format("{:.6g}", value);
}

std::string FormatMatrix(const Eigen::MatrixXd& M) {
  std::vector<std::string> rows;
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    std::vector<std::string> row;
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(FormatNumber(M(i, j)));
    rows.push_back("[" + Join(row, ", ") + "]");
  }
  return "[" + Join(rows, ", ") + "]";
}

std::string FormatVector(const Eigen::VectorXd& v) {
  std::vector<std::string> parts;
  for (Eigen::Index i = 0; i < v.size(); ++i) parts.push_back(FormatNumber(v(i)));
  return "[" + Join(parts, ", ") + "]";
}

std::string Opt(const std::optional<double>& v) { return v ? FormatNumber(*v) : "—"; }
std::string Opt(const std::optional<std::uint64_t>& v) { return v ? fmt::format("{}", *v) : "—"; }

std::string JsonValueText(const nlohmann::json& v) {
  if (v.is_null()) return "—";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_unsigned()) return fmt::format("{}", v.get<std::uint64_t>());
  if (v.is_number_integer()) return fmt::format("{}", v.get<std::int64_t>());
  if (v.is_number_float()) return FormatNumber(v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

nlohmann::json JsonArray(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json());
  return a;
}


nlohmann::json RoundNumbers(const nlohmann::json& json, int digits) {
  if (json.is_number_float()) {
    const double v = json.get<double>();
    if (!std::isfinite(v)) return nullptr;
    // strtod, not stod: stod throws out_of_range on subnormal values (ERANGE).
    return std::strtod(fmt::format("{:.{}g}", v, digits).c_str(), nullptr);
  }
  if (json.is_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& x : json) out.push_back(RoundNumbers(x, digits));
    return out;
  }
  if (json.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (auto it = json.begin(); it != json.end(); ++it) {
      out[it.key()] = RoundNumbers(it.value(), digits);
    }
    return out;
  }
  return json;
}

std::string ReadTextFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("cannot read '{}'", path.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteTextFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw InputError(fmt::format("cannot write '{}'", path.string()));
}

}  // namespace boundcheck::report
