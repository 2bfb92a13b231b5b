#include "app/report/summary_page_input.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <vector>

#include <fmt/format.h>

#include "lib/bounded_file.h"
#include "lib/errors.h"
#include "lib/untrusted_json.h"
#include "lib/plant_file.h"
#include "lib/sim/simulator.h"

namespace boundcheck::report {
namespace {

class JsonReader {
 public:
  explicit JsonReader(const std::string& file) : file_(file) {}

  [[noreturn]] void Fail(const std::string& key, const nlohmann::json* found,
                         const std::string& expected) const {
    std::string what = "missing";
    if (found) {
      const std::string dumped = found->dump(-1, ' ', true, nlohmann::json::error_handler_t::replace);
      what = PrintableText(dumped, 80);
    }
    throw InputError(fmt::format("{}: key '{}' is {}, but must be {} (is it a report that "
                                 "boundcheck certify wrote?)",
                                 file_, key, what, expected));
  }

  const nlohmann::json& At(const nlohmann::json& parent, const std::string& path,
                           const std::string& name, const std::string& expected) const {
    if (!parent.is_object() || !parent.contains(name)) Fail(Join(path, name), nullptr, expected);
    return parent.at(name);
  }

  const nlohmann::json& Object(const nlohmann::json& parent, const std::string& path,
                               const std::string& name) const {
    const nlohmann::json& v = At(parent, path, name, "an object");
    if (!v.is_object()) Fail(Join(path, name), &v, "an object");
    return v;
  }

  // A number, or null where boundcheck writes null for "undefined".
  void Number(const nlohmann::json& parent, const std::string& path, const std::string& name,
              bool null_ok) const {
    const std::string expected = null_ok ? "a number or null" : "a number";
    const nlohmann::json& v = At(parent, path, name, expected);
    if (!(v.is_number() || (null_ok && v.is_null()))) Fail(Join(path, name), &v, expected);
  }

  void Boolean(const nlohmann::json& parent, const std::string& path,
               const std::string& name) const {
    const nlohmann::json& v = At(parent, path, name, "a boolean");
    if (!v.is_boolean()) Fail(Join(path, name), &v, "a boolean");
  }

  void Choice(const nlohmann::json& parent, const std::string& path, const std::string& name,
              const std::vector<std::string>& choices) const {
    std::string expected = "one of";
    for (const auto& c : choices) expected += " \"" + c + "\"";
    const nlohmann::json& v = At(parent, path, name, expected);
    if (!v.is_string() || std::find(choices.begin(), choices.end(), v.get<std::string>()) ==
                              choices.end())
      Fail(Join(path, name), &v, expected);
  }

  // An array of numbers (null allowed: non-finite values are written as null).
  std::size_t Numbers(const nlohmann::json& v, const std::string& key, bool non_empty) const {
    const std::string expected = std::string(non_empty ? "a non-empty " : "an ") +
                                 fmt::format("array of at most {} numbers (or null)",
                                             kMaxSummaryArray);
    if (!v.is_array() || (non_empty && v.empty()) || v.size() > kMaxSummaryArray)
      Fail(key, &v, expected);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number() && !v[i].is_null()) Fail(fmt::format("{}[{}]", key, i), &v[i], "a number or null");
    }
    return v.size();
  }

  static std::string Join(const std::string& path, const std::string& name) {
    return path.empty() ? name : path + "." + name;
  }

 private:
  std::string file_;
};

// Labels of the paper ("assump:large-sat-level", "assump:reachable/norm"): letters,
// digits, ':', '/', '-', '_', '.'.
bool IsLabel(const std::string& s) {
  return !s.empty() && s.size() <= 100 && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == ':' || c == '/' || c == '-' || c == '_' ||
           c == '.';
  });
}

}  // namespace

nlohmann::json ReadSummaryInput(const std::filesystem::path& file) {
  const std::string name = file.string();
  const auto fail = [&](const std::string& what, const std::string& rule) {
    throw InputError(fmt::format("{}: {}, but must be {}", name, what, rule));
  };
  const BoundedFile read = ReadBoundedRegularFile(name, kMaxSummaryInputBytes);
  if (read.problem) {
    const std::string error = std::strerror(read.error);
    switch (*read.problem) {
      case FileProblem::kMissing:
      case FileProblem::kReadFailed: fail("cannot be read: " + error, "a readable file"); break;
      case FileProblem::kDirectory:
      case FileProblem::kNotRegular: fail("is not a regular file", "a regular file (a FIFO would block)"); break;
      case FileProblem::kCannotOpen: fail("cannot be opened: " + error, "a readable file"); break;
      case FileProblem::kTooLarge:
        fail(fmt::format("is {} bytes", read.size), fmt::format("at most {}", kMaxSummaryInputBytes));
        break;
      case FileProblem::kGrew: fail("grew while read", fmt::format("at most {} bytes", kMaxSummaryInputBytes)); break;
    }
  }
  const std::string& text = read.text;
  nlohmann::json j = ParseUntrustedJson(text, name, kMaxSummaryInputBytes);
  // The format is read first (summary_page.cc): an object whose "format" is a string.
  if (!j.is_object() || (j.contains("format") && !j.at("format").is_string())) {
    fail("is not a JSON object with a string \"format\"", "a boundcheck.results report");
  }
  return j;
}

void ValidateSummaryInput(const nlohmann::json& results, const std::string& file) {
  const JsonReader r(file);
  const nlohmann::json& plant = r.Object(results, "", "plant");
  const nlohmann::json& name = r.At(plant, "plant", "name", "a plant name");
  const std::string name_expected =
      fmt::format("a plant name (1 to {} letters, digits, '.', '_' or '-', not starting with '.')",
                  kMaxNameLength);
  if (!name.is_string() || !IsSafePlantName(name.get<std::string>()))
    r.Fail("plant.name", &name, name_expected);
  for (const char* k : {"D", "u_max", "C"}) r.Number(plant, "plant", k, false);
  r.Numbers(r.At(plant, "plant", "x0", "an array of numbers"), "plant.x0", true);
  const nlohmann::json& sigma = r.At(plant, "plant", "Sigma_W", "a matrix");
  if (!sigma.is_array() || sigma.empty() || sigma.size() > 4096)
    r.Fail("plant.Sigma_W", &sigma, "a matrix (an array of at most 4096 rows)");
  for (std::size_t i = 0; i < sigma.size(); ++i)
    r.Numbers(sigma[i], fmt::format("plant.Sigma_W[{}]", i), true);

  // A certify run simulates Algorithm 1 or, with --uncontrolled, U_t = 0 (results_json.cc).
  r.Choice(r.Object(results, "", "settings"), "settings", "mode",
           {sim::ToString(sim::Mode::kAlgorithm1), sim::ToString(sim::Mode::kUncontrolled)});
  const nlohmann::json& status = r.Object(results, "", "status");
  r.Boolean(status, "status", "theorem_applies");
  const nlohmann::json& exit_code = r.At(status, "status", "exit_code", "an exit code");
  if (!exit_code.is_number_integer() || exit_code.get<std::int64_t>() < 0 ||
      exit_code.get<std::int64_t>() > 4)
    r.Fail("status.exit_code", &exit_code, "an exit code (an integer in [0, 4])");
  if (status.contains("paper_findings")) {
    const nlohmann::json& findings = status.at("paper_findings");
    if (!findings.is_array() || findings.size() > kMaxSummaryArray)
      r.Fail("status.paper_findings", &findings, "an array of findings");
    for (std::size_t i = 0; i < findings.size(); ++i) {
      const std::string key = fmt::format("status.paper_findings[{}]", i);
      const nlohmann::json& f = findings[i];
      if (!f.is_object()) r.Fail(key, &f, "an object");
      const nlohmann::json& claim = r.At(f, key, "claim", "a label");
      if (!claim.is_string() || !IsLabel(claim.get<std::string>()))
        r.Fail(key + ".claim", &claim, "a label of the paper (letters, digits, ':', '/', '-', '_', '.')");
      r.Choice(f, key, "verdict", {"PASS", "FAIL", "INCONCLUSIVE", "NOT-APPLICABLE"});
    }
  }

  const nlohmann::json& bounds = r.Object(results, "", "bounds");
  const nlohmann::json& q = r.Object(bounds, "bounds", "quantities");
  // norm_R_pinv divides D in the summary's table: a number (summary_page.cc reads it as one).
  r.Number(q, "bounds.quantities", "norm_R_pinv", false);
  for (const char* k : {"M_Vbar", "M_Wbar", "min_u_max_fixed_ratio", "min_u_max_fixed_C"})
    r.Number(q, "bounds.quantities", k, true);
  const nlohmann::json& assumptions = r.At(bounds, "bounds", "assumptions", "an array");
  if (!assumptions.is_array() || assumptions.size() > kMaxSummaryArray)
    r.Fail("bounds.assumptions", &assumptions, "an array");
  for (std::size_t i = 0; i < assumptions.size(); ++i) {
    const std::string key = fmt::format("bounds.assumptions[{}]", i);
    const nlohmann::json& a = assumptions[i];
    if (!a.is_object()) r.Fail(key, &a, "an object");
    const nlohmann::json& id = r.At(a, key, "id", "a label");
    if (!id.is_string() || !IsLabel(id.get<std::string>()))
      r.Fail(key + ".id", &id, "a label of the paper (letters, digits, ':', '/', '-', '_', '.')");
    r.Boolean(a, key, "holds");
    r.Number(a, key, "margin", true);
  }

  const nlohmann::json& sim = r.Object(results, "", "simulation");
  const std::vector<std::string_view> modes = boundcheck::sim::ModeNames();
  r.Choice(sim, "simulation", "mode", std::vector<std::string>(modes.begin(), modes.end()));
  for (const char* k : {"trials", "horizon", "max_control_norm"}) r.Number(sim, "simulation", k, false);
  const nlohmann::json& sn = r.Object(sim, "simulation", "state_norm");
  const std::size_t nt = r.Numbers(r.At(sn, "simulation.state_norm", "t", "an array"),
                                   "simulation.state_norm.t", true);
  for (const char* k : {"median", "p90"}) {
    const std::string key = std::string("simulation.state_norm.") + k;
    const nlohmann::json& v = r.At(sn, "simulation.state_norm", k, "an array");
    if (r.Numbers(v, key, true) != nt)
      r.Fail(key, &v, fmt::format("an array of the length of simulation.state_norm.t ({})", nt));
  }
}

}  // namespace boundcheck::report
