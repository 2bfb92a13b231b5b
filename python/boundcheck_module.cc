// The Python module `boundcheck` (docs/python.md): the plant file, the bounds,
// the simulation, the checks and the certify run, returning what the command's
// JSON outputs hold (app/cli/json_outputs.h, results.json) with numpy arrays
// for the simulated quantities.
//
// Errors (the exit-code rule of the commands, as exception types; docs/python.md):
// bad input raises boundcheck.InputError (a ValueError, its message the plant
// file's or the argument's: it names the key or the argument), an argument of the
// wrong type a TypeError naming it, a numerical failure anywhere in a call (also
// inside one check: CheckResult::numerical_failure) boundcheck.NumericalError (an
// ArithmeticError). Counts are checked before any work: trials and horizon >= 1,
// threads in [0, 1024] (lib/parallel.h), scale in (0, 1000] (checks/check.h).
// Long calls release the GIL; Ctrl-C is seen within about 0.1 s of simulation
// (the engine's progress callback re-acquires the GIL and asks Python for pending
// signals; a pending KeyboardInterrupt stops the run), and between two checks.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include "app/cli/json_outputs.h"
#include "app/report/check_run.h"
#include "app/report/output_dir.h"
#include "app/report/output_file.h"
#include "app/report/report_writer.h"
#include "app/report/results_json.h"
#include "bounds/quantities.h"
#include "checks/check.h"
#include "checks/registry.h"
#include "lib/errors.h"
#include "lib/parallel.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"
#include "lib/sim/simulator.h"
#include "lib/strings.h"

namespace py = pybind11;

namespace boundcheck::python {
namespace {

// Thrown from a progress callback when Python has a pending signal; the Python
// error (KeyboardInterrupt) stays set and is raised once the GIL is back.
struct Interrupted {};

// The registered boundcheck.NumericalError (set in PYBIND11_MODULE; the module's static
// py::exception owns the reference).
PyObject*& NumericalErrorType() {
  static PyObject* type = nullptr;
  return type;
}

// `value` as a T, or a TypeError naming the argument (pybind11's own cast_error would
// surface as "RuntimeError: Unable to cast ...").
template <typename T>
T Arg(const py::handle& value, const std::string& where, const char* expected) {
  // bool is an int to Python and to pybind11's casts: trials=True would run 1 trial.
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (py::isinstance<py::bool_>(value)) {
      throw py::type_error(where + " is a Python bool, but must be " + expected);
    }
  }
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw py::type_error(where + " is a Python " +
                         std::string(py::str(value.get_type().attr("__name__"))) +
                         ", but must be " + expected);
  }
}

// A count given by the caller (trials, horizon): InputError naming it unless >= 1. None
// keeps the plant file's value.
std::optional<std::int64_t> Count(std::optional<std::int64_t> value, const std::string& where) {
  if (value && *value < 1) {
    throw InputError(where + " is " + std::to_string(*value) +
                     ", but must be >= 1 (None: the plant file's [simulation] value)");
  }
  return value;
}

// Raises boundcheck.NumericalError when a check ended in a numerical failure (exit 3 of
// the commands); the results stay available as the exception's `results`.
void RaiseOnNumericalFailure(const std::vector<checks::CheckResult>& results,
                             const py::object& returned) {
  const std::vector<std::string> failed = checks::NumericalFailures(results);
  if (failed.empty()) return;
  std::string claims;
  for (const std::string& c : failed) claims += (claims.empty() ? "" : ", ") + c;
  py::object error = py::reinterpret_borrow<py::object>(NumericalErrorType())(
      "numerical failure in the check of " + claims +
      ": its verdict is unknown (the exception's `results` hold every result)");
  error.attr("results") = returned;
  PyErr_SetObject(NumericalErrorType(), error.ptr());
  throw py::error_already_set();
}

// A validated plant and the plant file as used (for certify's plant.toml).
struct Plant {
  PlantSource source;
  std::string path;  // the plant file it was read from ("" for a dict): an input of certify
};

// Python value -> JSON value (dicts keep their order; numpy arrays and scalars
// through tolist()/item()). Unsupported types name the key.
nlohmann::ordered_json ToJson(const py::handle& v, const std::string& key, int depth = 1) {
  // The plant readers' depth limit (lib/plant_file.h), before recursing: a list nested
  // 50 000 deep, or one that contains itself, overflowed the stack (issue 26, class 3).
  if (depth > kMaxPlantNesting)
    throw InputError("plant: key '" + key + "' is nested more than " +
                     std::to_string(kMaxPlantNesting) + " deep, but must be nested at most " +
                     std::to_string(kMaxPlantNesting) + " deep (docs/plant-file.md, \"Limits\")");
  if (v.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>();
  if (py::isinstance<py::int_>(v)) {
    try {
      return v.cast<std::int64_t>();
    } catch (const py::cast_error&) {  // beyond int64: pybind11 said "RuntimeError: Unable to cast"
      throw InputError("plant: key '" + key + "' is " + std::string(py::str(v)).substr(0, 40) +
                       ", but must be an integer in [-2^63, 2^63 - 1]");
    }
  }
  if (py::isinstance<py::float_>(v)) return v.cast<double>();
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::isinstance<py::dict>(v)) {
    nlohmann::ordered_json out = nlohmann::ordered_json::object();
    for (const auto& [k, value] : v.cast<py::dict>()) {
      const std::string name = py::str(k);
      // Keys that read the same (1 and "1") would be last-wins (issue 26, class 8).
      if (out.contains(name))
        throw InputError("plant: key '" + (key.empty() ? name : key + "." + name) +
                         "' is given twice, but must be given once");
      out[name] = ToJson(value, key.empty() ? name : key + "." + name, depth + 1);
    }
    return out;
  }
  if (py::hasattr(v, "tolist")) return ToJson(v.attr("tolist")(), key, depth + 1);  // numpy array / scalar
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    nlohmann::ordered_json out = nlohmann::ordered_json::array();
    std::size_t i = 0;
    for (const auto& item : v)
      out.push_back(ToJson(item, key + "[" + std::to_string(i++) + "]", depth + 1));
    return out;
  }
  throw InputError("plant: key '" + key + "' is a Python " +
                   std::string(py::str(v.get_type().attr("__name__"))) +
                   ", but must be a number, string, boolean, list, numpy array or dict");
}

Plant LoadPlantObject(const py::object& path_or_dict) {
  if (py::isinstance<Plant>(path_or_dict)) return path_or_dict.cast<Plant>();
  if (py::isinstance<py::dict>(path_or_dict)) {
    const nlohmann::ordered_json j = ToJson(path_or_dict, "");
    py::gil_scoped_release release;
    return Plant{PlantFromJson(j, "plant"), ""};
  }
  if (py::isinstance<py::str>(path_or_dict) || py::hasattr(path_or_dict, "__fspath__")) {
    const std::string path = py::str(py::module_::import("os").attr("fspath")(path_or_dict));
    py::gil_scoped_release release;
    return Plant{ReadPlantSource(path), path};
  }
  throw py::type_error("plant must be a path (TOML or JSON plant file), a dict or a boundcheck.Plant");
}

// JSON -> Python (through the json module: the same numbers, null as None).
py::object ToPython(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

// A progress callback that raises Interrupted when Python has a pending signal.
std::function<void(double)> SignalCheck() {
  return [](double) {
    py::gil_scoped_acquire acquire;
    if (PyErr_CheckSignals() != 0) throw Interrupted{};
  };
}

// Runs `f` without the GIL; a Python signal seen meanwhile is raised.
template <typename F>
auto WithoutGil(F&& f) {
  try {
    py::gil_scoped_release release;
    return f();
  } catch (const Interrupted&) {
    throw py::error_already_set();
  }
}

py::dict Bounds(const py::object& plant_object, bool certified_alternative, bool design) {
  const Plant plant = LoadPlantObject(plant_object);
  const Problem& problem = plant.source.problem;
  const nlohmann::json j = WithoutGil([&] {
    return cli::BoundsJson(problem, bounds::ComputeQuantities(
                                        problem, {.certified_alternative = certified_alternative,
                                                  .design_queries = design}));
  });
  return ToPython(j);
}

py::dict Simulate(const py::object& plant_object, std::optional<std::int64_t> trials,
                  std::optional<std::int64_t> horizon, std::optional<std::uint64_t> seed, int threads,
                  std::optional<std::vector<std::int64_t>> times, bool uncontrolled) {
  const Plant plant = LoadPlantObject(plant_object);
  const Problem& problem = plant.source.problem;
  sim::Options o;
  o.mode = uncontrolled ? sim::Mode::kUncontrolled : sim::Mode::kAlgorithm1;
  if (Count(trials, "simulate: trials")) o.trials = *trials;
  if (Count(horizon, "simulate: horizon")) o.horizon = *horizon;
  o.seed = seed;
  // Before any work (sim::Simulate resolves 0: every hardware thread).
  RequireThreadCount(report::OptionWhere("simulate", report::kThreadsOption, report::OptionNames::kPython),
                     threads);
  o.threads = threads;
  if (times) o.times = *times;
  o.progress = SignalCheck();
  const sim::Result r = WithoutGil([&] { return sim::Simulate(problem, o); });
  py::dict out = ToPython(cli::SimulateJson(problem, r));
  const auto count = static_cast<Eigen::Index>(r.count());
  const auto points = static_cast<Eigen::Index>(r.t_grid.size());
  // Grid-major storage: value of trial i at grid point g is [g * count + i].
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
  out["t"] = Eigen::Map<const Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1>>(r.t_grid.data(), points).eval();
  out["state_norm"] = Eigen::Map<const Matrix>(r.state_norm.data(), count, points).eval();
  out["estimation_error"] = Eigen::Map<const Matrix>(r.estimation_error.data(), count,
                                                     r.estimation_error.empty() ? 0 : points).eval();
  out["max_abs_u"] = Eigen::Map<const Eigen::VectorXd>(r.max_control_norm.data(), count).eval();
  // The sub-sampled states Xbar_tau = X_{kappa tau} (eqn:closed-loop-system) on the tau-grid.
  const auto blocks = static_cast<Eigen::Index>(r.tau_grid.size());
  out["tau"] = Eigen::Map<const Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1>>(r.tau_grid.data(), blocks).eval();
  out["subsampled_norm"] = Eigen::Map<const Matrix>(r.subsampled_norm.data(), count, blocks).eval();
  return out;
}

// The Theorem 2 bound on |Xbar_tau| at each tau (bounds::TheoremBoundAt; NaN where undefined).
Eigen::VectorXd TheoremBound(const py::object& plant_object, const Eigen::VectorXd& tau) {
  const Plant plant = LoadPlantObject(plant_object);
  const Problem& problem = plant.source.problem;
  const bounds::Quantities q = WithoutGil([&] { return bounds::ComputeQuantities(problem); });
  Eigen::VectorXd out(tau.size());
  for (Eigen::Index i = 0; i < tau.size(); ++i)
    out(i) = bounds::TheoremBoundAt(q, problem.delta, tau(i)).value_or(std::nan(""));
  return out;
}

std::vector<std::string> PerturbList(const py::object& perturb) {
  std::vector<std::string> out;
  if (perturb.is_none()) return out;
  if (py::isinstance<py::dict>(perturb)) {
    for (const auto& [label, factor] : perturb.cast<py::dict>())
      out.push_back(std::string(py::str(label)) + "=" + std::string(py::repr(factor)));
    return out;
  }
  return Arg<std::vector<std::string>>(perturb, "perturb",
                                      "a dict {label: factor} or a list of 'LABEL=FACTOR'");
}

// The claims a call names (None: every claim), as the command reads --claims
// (report::ClaimList: an empty list is refused, a label named twice runs once).
std::vector<std::string> Claims(const std::optional<std::vector<std::string>>& claims,
                                const std::string& command) {
  if (!claims) return {};
  return report::ClaimList(*claims, report::OptionWhere(command, report::kClaimsOption,
                                                        report::OptionNames::kPython));
}

py::list Check(const py::object& plant_object, std::optional<std::vector<std::string>> claims,
               double alpha, double scale, std::optional<std::uint64_t> seed, int threads,
               const py::object& perturb, const std::string& stopping, std::int64_t batch_size) {
  const Plant plant = LoadPlantObject(plant_object);
  const Problem& problem = plant.source.problem;
  report::CheckOptions o;
  o.claims = Claims(claims, "check");
  o.alpha = alpha;
  o.perturb = PerturbList(perturb);
  o.scale = scale;
  o.threads = threads;
  o.seed = seed;
  o.stopping = stopping;
  o.batch_size = batch_size;
  checks::CheckContext ctx = report::CheckContextOf(o, "check", report::OptionNames::kPython);
  ctx.problem = &problem;
  ctx.seed = seed.value_or(problem.simulation.seed);
  ctx.progress = SignalCheck();
  // One check at a time (Ctrl-C is seen between them), then the family-wise control over
  // all: as `boundcheck check` does (report::RunChecksInTurn).
  report::CheckTurnHooks hooks;
  hooks.after = [signal_check = SignalCheck()](const checks::CheckResult&) { signal_check(1.0); };
  const auto start = std::chrono::steady_clock::now();
  const checks::RunReport run =
      WithoutGil([&] { return report::RunChecksInTurn(ctx, o.claims, hooks); });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  py::list out = ToPython(cli::CheckJson(problem, ctx, run.results, run.familywise, seconds)["checks"]);
  RaiseOnNumericalFailure(run.results, out);
  return out;
}

// certify()'s keyword options: each read once here; the message for an unknown keyword
// and the docstring list this table.
struct CertifyKeyword {
  std::string_view name;
  void (*read)(const py::handle& value, const std::string& where, report::CertifyOptions& o);
};

const CertifyKeyword kCertifyKeywords[] = {
    {"trials",
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.trials = Arg<std::int64_t>(v, w, "an int");
     }},
    {"horizon",
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.horizon = Arg<std::int64_t>(v, w, "an int");
     }},
    {report::kSeedOption.keyword,
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.seed = Arg<std::uint64_t>(v, w, "an int in [0, 2^64)");
     }},
    {report::kThreadsOption.keyword,
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.threads = Arg<int>(v, w, "an int");
     }},
    {report::kScaleOption.keyword,
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.scale = Arg<double>(v, w, "a float");
     }},
    {report::kAlphaOption.keyword,
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.alpha = Arg<double>(v, w, "a float");
     }},
    {report::kClaimsOption.keyword,
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.claims = Claims(Arg<std::vector<std::string>>(v, w, "a list of str"), "certify");
     }},
    {report::kPerturbOption.keyword,
     [](const py::handle& v, const std::string&, report::CertifyOptions& o) {
       o.perturb = PerturbList(py::reinterpret_borrow<py::object>(v));
     }},
    {report::kStoppingOption.keyword,
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.stopping = Arg<std::string>(v, w, "a str");
     }},
    {report::kBatchSizeOption.keyword,
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.batch_size = Arg<std::int64_t>(v, w, "an int");
     }},
    {"no_checks",
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.no_checks = Arg<bool>(v, w, "a bool");
     }},
    {"uncontrolled",
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.uncontrolled = Arg<bool>(v, w, "a bool");
     }},
    {"deterministic",
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.deterministic = Arg<bool>(v, w, "a bool");
     }},
};

// "trials, horizon, ...": the keywords of certify().
std::string CertifyKeywordList() {
  std::vector<std::string> names;
  for (const CertifyKeyword& k : kCertifyKeywords) names.emplace_back(k.name);
  return Join(names, ", ");
}

py::dict Certify(const py::object& plant_object, const py::object& out, const py::kwargs& kwargs) {
  Plant plant = LoadPlantObject(plant_object);
  report::CertifyOptions o;
  for (const auto& [key_object, value] : kwargs) {
    const std::string key = py::str(key_object);
    const auto* keyword = std::find_if(std::begin(kCertifyKeywords), std::end(kCertifyKeywords),
                                       [&](const CertifyKeyword& k) { return k.name == key; });
    if (keyword == std::end(kCertifyKeywords)) {
      throw InputError("certify: option '" + key + "' is unknown, but must be one of " +
                       CertifyKeywordList());
    }
    keyword->read(value, "certify: option '" + key + "'", o);
  }
  o.command_line = "boundcheck.certify (Python)";
  report::ValidateCertifyOptions(o, report::OptionNames::kPython);
  const std::filesystem::path target = std::string(py::str(py::module_::import("os").attr("fspath")(out)));
  // The command's rules for its outputs (app/report/output_file.h): never a folder that
  // holds the plant file read, never one boundcheck did not make.
  report::OutputPlan plan("certify");
  plan.AddInput(plant.path);
  plan.AddFolder(target, "out");
  plan.Check();
  report::Progress hooks;
  hooks.simulation = SignalCheck();
  std::vector<checks::CheckResult> results;
  // What results.json holds (report::ResultsJson, the one place it is built).
  const nlohmann::json results_json = WithoutGil([&] {
    const report::CertifyData data =
        report::RunCertify(plant.source.problem, plant.source.toml_text, o, hooks);
    report::StagedDirectory staged(target);
    const std::vector<report::FigureOutcome> figures = report::WriteReportFiles(data, staged.path());
    // A figure gnuplot could not draw: no report is committed (app/report/report_figures.h).
    report::RequireFiguresMade(figures, target);
    staged.Commit();
    if (data.checks) results = data.checks->results;
    return report::ResultsJson(data, figures);
  });
  py::dict returned = ToPython(results_json);
  // The report (NOT CERTIFIED, exit code 3 in its results.json) is written; the call raises.
  RaiseOnNumericalFailure(results, returned);
  return returned;
}

}  // namespace
}  // namespace boundcheck::python

PYBIND11_MODULE(boundcheck, m) {
  using namespace boundcheck::python;
  namespace bc = boundcheck;
  m.doc() = "boundcheck: the explicit bounds of the paper, the Monte Carlo of Algorithm 1 and "
            "the checks of its claims (docs/python.md)";
  m.attr("__version__") = BOUNDCHECK_VERSION;
  static py::exception<bc::InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<bc::NumericalError> numerical_error(m, "NumericalError", PyExc_ArithmeticError);
  NumericalErrorType() = numerical_error.ptr();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const bc::InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const bc::NumericalError& e) {
      PyErr_SetString(numerical_error.ptr(), e.what());
    }
  });

  py::class_<Plant>(m, "Plant", "A validated plant (boundcheck.load_plant)")
      .def_property_readonly("name", [](const Plant& p) { return p.source.problem.name; })
      .def_property_readonly("n", [](const Plant& p) { return p.source.problem.n(); })
      .def_property_readonly("m", [](const Plant& p) { return p.source.problem.m(); })
      .def_property_readonly("kappa", [](const Plant& p) { return p.source.problem.kappa; })
      .def_property_readonly("A", [](const Plant& p) { return p.source.problem.A; })
      .def_property_readonly("B", [](const Plant& p) { return p.source.problem.B; })
      .def_property_readonly("x0", [](const Plant& p) { return p.source.problem.x0; })
      .def_property_readonly("u_max", [](const Plant& p) { return p.source.problem.u_max; })
      .def_property_readonly("delta", [](const Plant& p) { return p.source.problem.delta; })
      .def_property_readonly("source", [](const Plant& p) { return p.source.problem.source_path; })
      .def_property_readonly("toml", [](const Plant& p) { return p.source.toml_text; },
                             "the plant file as used, as TOML")
      .def("__repr__", [](const Plant& p) {
        return "<boundcheck.Plant '" + p.source.problem.name + "' n=" +
               std::to_string(p.source.problem.n()) + " m=" + std::to_string(p.source.problem.m()) + ">";
      });

  m.def("load_plant", &LoadPlantObject, py::arg("path_or_dict"),
        "A plant from a TOML or JSON plant file, or from a dict with the plant file's tables and "
        "keys (matrices may be numpy arrays). Raises InputError (a ValueError) naming the key.");
  m.def("bounds", &Bounds, py::arg("plant"), py::arg("certified_alternative") = false,
        py::arg("design") = false,
        "Every explicit quantity of the paper: what `boundcheck bounds --json` prints "
        "(certified_alternative=True, design=True: with --certified-alternative, --design).");
  m.def("simulate", &Simulate, py::arg("plant"), py::arg("trials") = py::none(),
        py::arg("horizon") = py::none(), py::arg("seed") = py::none(), py::arg("threads") = 0,
        py::arg("times") = py::none(), py::arg("uncontrolled") = false,
        "The Monte Carlo of Algorithm 1: what `simulate --json` prints, plus numpy arrays t, "
        "state_norm (trials x len(t)), estimation_error (the same shape), max_abs_u (trials).");
  m.def("theorem_bound", &TheoremBound, py::arg("plant"), py::arg("tau"),
        "The Theorem 2 bound on |Xbar_tau| (eqn:cor-stability-bound-all-epsilon-main-bound) at "
        "each tau of the array; NaN where undefined for this plant.");
  // The options of the checks: their keywords, defaults and help are the command's
  // (app/report/check_run.h).
  namespace r = bc::report;
  const r::CheckOptions defaults;
  static const std::string check_doc =
      "The checks of the paper's claims: the `checks` of `check --json`. " +
      bc::Join(std::vector<std::string>{
                   fmt::format("{}: {} (None: every claim)", r::kClaimsOption.keyword, r::kClaimsOption.help),
                   fmt::format("{}: {}", r::kAlphaOption.keyword, r::kAlphaOption.help),
                   fmt::format("{}: {}", r::kScaleOption.keyword, r::kScaleOption.help),
                   fmt::format("{}: {}", r::kSeedOption.keyword, r::kSeedOption.help),
                   fmt::format("{}: {}", r::kThreadsOption.keyword, r::kThreadsOption.help),
                   fmt::format("{}: {}", r::kStoppingOption.keyword, r::kStoppingOption.help),
                   fmt::format("{}: {}", r::kBatchSizeOption.keyword, r::kBatchSizeOption.help),
                   fmt::format("{}: a dict {{label: factor}} or a list of 'LABEL=FACTOR' ({})",
                               r::kPerturbOption.keyword, r::kPerturbOption.help)},
               "; ") +
      ".";
  m.def("check", &Check, py::arg("plant"), py::arg(r::kClaimsOption.keyword.data()) = py::none(),
        py::arg(r::kAlphaOption.keyword.data()) = defaults.alpha,
        py::arg(r::kScaleOption.keyword.data()) = defaults.scale,
        py::arg(r::kSeedOption.keyword.data()) = py::none(),
        py::arg(r::kThreadsOption.keyword.data()) = defaults.threads,
        py::arg(r::kPerturbOption.keyword.data()) = py::none(),
        py::arg(r::kStoppingOption.keyword.data()) = defaults.stopping,
        py::arg(r::kBatchSizeOption.keyword.data()) = defaults.batch_size, check_doc.c_str());
  static const std::string certify_doc =
      "The certify run: writes the report folder `out` and returns what its results.json "
      "holds. Options: " + CertifyKeywordList() + ".";
  m.def("certify", &Certify, py::arg("plant"), py::arg("out"), certify_doc.c_str());
}
