// The JSON envelope (lib/json_output.h).
#include "lib/json_output.h"

#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

namespace boundcheck {
namespace {

// Replaces the non-finite numbers under `j` by null, noting each one's path.
void NullNonFinite(nlohmann::json& j, const std::string& path, std::vector<std::string>& notes) {
  if (j.is_number_float()) {
    const double v = j.get<double>();
    if (!std::isfinite(v)) {
      notes.push_back(fmt::format("{} is {} (not a JSON number): null", path, NonFiniteName(v)));
      j = nullptr;
    }
  } else if (j.is_object()) {
    for (auto& [key, value] : j.items()) NullNonFinite(value, path + "/" + key, notes);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) NullNonFinite(j[i], fmt::format("{}/{}", path, i), notes);
  }
}

}  // namespace

std::string NonFiniteName(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "+inf" : "-inf";
  return "";
}

nlohmann::json FiniteOrNull(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json();
}

nlohmann::json MatrixToJson(const Eigen::MatrixXd& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json VersionedJson(std::string_view kind, nlohmann::json body) {
  std::vector<std::string> found;
  NullNonFinite(body, "", found);
  nlohmann::json notes = body.contains("notes") && body["notes"].is_array() ? body["notes"]
                                                                             : nlohmann::json::array();
  for (const std::string& n : found) notes.push_back(n);
  body["notes"] = notes;
  body["format"] = fmt::format("boundcheck.{}", kind);
  body["version"] = kJsonFormatVersion;
  body["boundcheck_version"] = BOUNDCHECK_VERSION;
  return body;
}

}  // namespace boundcheck
