// The extension module boundcheck._boundcheck under the Python package boundcheck
// (python/boundcheck/__init__.py: the public calls with their signatures, numpydoc
// docstrings, set= and progress=; docs/python.md). It binds the plant file, the bounds,
// the simulation, one trial's trajectory, the checks and the certify run, returning
// what the command's JSON outputs hold (app/cli/json_outputs.h, results.json) with
// C-ordered numpy arrays for the simulated quantities, named as in the HDF5 dump
// (app/shard/result_h5.cc; the table kResultArrays).
//
// Errors (the exit-code rule of the commands, as exception types; docs/python.md):
// bad input raises boundcheck.InputError (a ValueError, its message the plant
// file's or the argument's: it names the key or the argument, in Python's words:
// PythonWording), an argument of the wrong type a TypeError naming it, a numerical
// failure anywhere in a call (also inside one check: CheckResult::numerical_failure)
// boundcheck.NumericalError (an ArithmeticError). Counts are checked before any work:
// trials and horizon >= 1, threads in [0, 1024] (lib/parallel.h), scale in (0, 1000]
// (checks/check.h).
// Long calls release the GIL; the engine's progress callback (about every 0.1 s, on
// the calling thread) re-acquires it, calls the caller's progress callable and asks
// Python for pending signals: a pending KeyboardInterrupt, or an exception the
// progress callable raised, stops the run and is raised once the call returns.
// The numpy C API is initialised at import (PYBIND11_MODULE): pybind11 2.10 initialises
// it on the first array it makes, inside a function-local static, and two threads
// making their first array at once deadlocked (one in the static's guard holding the
// GIL, the other importing numpy, waiting for the GIL).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include "app/cli/json_outputs.h"
#include "app/report/check_run.h"
#include "app/report/ledger.h"
#include "app/report/ledger_json.h"
#include "app/report/output_dir.h"
#include "app/report/output_file.h"
#include "app/report/report_writer.h"
#include "app/report/results_json.h"
#include "bounds/quantities.h"
#include "checks/check.h"
#include "checks/registry.h"
#include "lib/errors.h"
#include "lib/memory_limit.h"
#include "lib/parallel.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"
#include "lib/sim/simulator.h"
#include "lib/strings.h"

namespace py = pybind11;

namespace boundcheck::python {
namespace {

// Thrown from a progress callback when Python has a pending signal or the caller's
// progress callable raised; the Python error stays set and is raised once the GIL is
// back (WithoutGil).
struct Interrupted {};

// The registered boundcheck.NumericalError (set in PYBIND11_MODULE; the module's static
// py::exception owns the reference).
PyObject*& NumericalErrorType() {
  static PyObject* type = nullptr;
  return type;
}

// The command's words in messages the libraries write for both (left) and what a Python
// caller typed instead (right). Applied to every InputError's message and to the
// checks-skipped line of a certify report.
constexpr std::pair<std::string_view, std::string_view> kPythonWords[] = {
    {"choose another --out or empty it", "choose another `out` folder or empty it"},
    {"--no-checks was given", "no_checks=True was given"},
    {"--set '", "set '"},
};

std::string PythonWording(std::string message) {
  for (const auto& [command, python] : kPythonWords) {
    for (std::size_t at = message.find(command); at != std::string::npos;
         at = message.find(command, at + python.size())) {
      message.replace(at, command.size(), python);
    }
  }
  return message;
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

// A validated plant, and how to read it again with more overrides (Plant.with_set):
// from its plant file (as `--set` does: ReadPlantSource) or from the table it was given
// as (a dict or TOML text: PlantFromJson). The overrides are problem.overrides.
struct Plant {
  PlantSource source;
  std::string path;  // the plant file it was read from ("" otherwise): an input of certify
  // Not from a file: the table as given, without the overrides, and the name that
  // stands for the file name in messages ("plant").
  nlohmann::ordered_json table;
  std::string table_name;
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

// A JSON value as one TOML value on one line (the VALUE of TABLE.KEY=VALUE): floats
// as the shortest text that reads back as the same double, kept a float ("3.0"), as
// the plant as used is written (lib/plant_source.cc).
std::string TomlValueText(const nlohmann::ordered_json& j, const std::string& key) {
  switch (j.type()) {
    case nlohmann::ordered_json::value_t::boolean:
      return j.get<bool>() ? "true" : "false";
    case nlohmann::ordered_json::value_t::number_integer:
    case nlohmann::ordered_json::value_t::number_unsigned:
      return j.dump();
    case nlohmann::ordered_json::value_t::number_float: {
      const double v = j.get<double>();
      std::string text = std::isnan(v)   ? std::string("nan")
                         : std::isinf(v) ? std::string(v < 0 ? "-inf" : "inf")
                                         : fmt::format("{}", v);
      if (text.find_first_of(".eni") == std::string::npos) text += ".0";
      return text;
    }
    case nlohmann::ordered_json::value_t::string:
      return TomlString(j.get<std::string>());
    case nlohmann::ordered_json::value_t::array: {
      std::vector<std::string> items;
      for (const auto& item : j) items.push_back(TomlValueText(item, key));
      return "[" + Join(items, ", ") + "]";
    }
    case nlohmann::ordered_json::value_t::object: {
      std::vector<std::string> items;
      for (const auto& [k, v] : j.items()) items.push_back(TomlString(k) + " = " + TomlValueText(v, key));
      return items.empty() ? "{}" : "{ " + Join(items, ", ") + " }";
    }
    default:
      throw InputError("set: key '" + key + "' is None, but must be a value (leave the key out instead)");
  }
}

// set={"controller.u_max": 3.0} as the --set assignment "controller.u_max=3.0".
std::string Assignment(const std::string& key, const py::handle& value) {
  // The key is dotted words (SplitOverride checks them); an '=' in it would move the split.
  if (key.find('=') != std::string::npos)
    throw InputError("set: key '" + PrintableText(key) +
                     "' holds '=', but must be TABLE.KEY, dotted words (e.g. 'controller.u_max')");
  const std::string assignment = key + "=" + TomlValueText(ToJson(value, key), key);
  SplitOverride(assignment);
  return assignment;
}

// The assignments of `previous` whose key `added` does not set again, then `added`: a
// later with_set of one key replaces its value (the record is then what one --set of
// the final value records).
std::vector<std::string> MergeOverrides(const std::vector<std::string>& previous,
                                        const std::vector<std::string>& added) {
  std::vector<std::string> keys;
  for (const std::string& a : added) keys.push_back(SplitOverride(a).first);
  std::vector<std::string> out;
  for (const std::string& p : previous) {
    if (std::find(keys.begin(), keys.end(), SplitOverride(p).first) == keys.end()) out.push_back(p);
  }
  out.insert(out.end(), added.begin(), added.end());
  return out;
}

Plant PlantFromFile(const std::string& path, const std::vector<std::string>& overrides) {
  py::gil_scoped_release release;
  return Plant{ReadPlantSource(path, overrides), path, nullptr, ""};
}

Plant PlantFromTable(const nlohmann::ordered_json& table, const std::string& name,
                     const std::vector<std::string>& overrides) {
  py::gil_scoped_release release;
  return Plant{PlantFromJson(table, name, overrides), "", table, name};
}

Plant PlantFromDict(const py::dict& d, const std::vector<std::string>& overrides) {
  return PlantFromTable(ToJson(d, ""), "plant", overrides);
}

Plant WithOverrides(const Plant& p, const std::vector<std::string>& added) {
  const std::vector<std::string> all = MergeOverrides(p.source.problem.overrides, added);
  if (!p.path.empty()) return PlantFromFile(p.path, all);
  return PlantFromTable(p.table, p.table_name, all);
}

// Pickle: (version, path, table as JSON text, table name, overrides, plant as used as
// TOML, source). Unpickling reads the plant as used back (ParsePlantToml: the same
// plant, every number to the bit) and reads no file; with_set on it reads the plant
// file again, as on the original.
constexpr int kPickleVersion = 1;

py::tuple PlantState(const Plant& p) {
  return py::make_tuple(kPickleVersion, p.path, p.table.is_null() ? std::string() : p.table.dump(),
                        p.table_name, p.source.problem.overrides, p.source.toml_text,
                        p.source.problem.source_path);
}

Plant PlantOfState(const py::tuple& t) {
  if (t.size() != 7 || Arg<int>(t[0], "Plant pickle version", "an int") != kPickleVersion)
    throw InputError("plant: the pickled boundcheck.Plant is of another version, but must be of version " +
                     std::to_string(kPickleVersion) + " (pickle it with this boundcheck)");
  Plant p;
  p.path = t[1].cast<std::string>();
  const std::string table = t[2].cast<std::string>();
  if (!table.empty()) p.table = nlohmann::ordered_json::parse(table);
  p.table_name = t[3].cast<std::string>();
  p.source.toml_text = t[5].cast<std::string>();
  p.source.problem = ParsePlantToml(p.source.toml_text, p.path.empty() ? p.table_name : p.path);
  p.source.problem.overrides = t[4].cast<std::vector<std::string>>();
  p.source.problem.source_path = t[6].cast<std::string>();
  return p;
}

// JSON -> Python (through the json module: the same numbers, null as None).
py::object ToPython(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

// A C-ordered rows x cols array from a column-major (Eigen's default) or grid-major
// store: element (i, g) at data[g * rows + i].
py::array_t<double> RowMajorOf(const double* data, std::size_t rows, std::size_t cols) {
  py::array_t<double> out({rows, cols});
  auto a = out.mutable_unchecked<2>();
  for (std::size_t g = 0; g < cols; ++g)
    for (std::size_t i = 0; i < rows; ++i) a(i, g) = data[g * rows + i];
  return out;
}

py::array_t<double> ArrayOf(const Eigen::MatrixXd& m) {
  return RowMajorOf(m.data(), static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols()));
}

py::array_t<double> ArrayOf(const Eigen::VectorXd& v) {
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

template <typename T>
py::array_t<T> ArrayOf(const std::vector<T>& v) {
  py::array_t<T> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

// The arrays of a simulation, under the names of the HDF5 dump (app/shard/result_h5.cc:
// its datasets and grids), each with what it holds; simulate() returns these keys
// (tested both ways against a dump, tests/python/test_api.py).
struct ResultArray {
  const char* name;
  const char* holds;
};
constexpr ResultArray kResultArrays[] = {
    {"t", "the t-grid (int64): 0, T and about 10 points a decade in between, plus `times`"},
    {"tau", "the tau-grid (int64) of the sub-sampled states, t = kappa tau"},
    {"state_norm", "|X_t| per trial and t of the t-grid: trials x len(t)"},
    {"estimation_error",
     "||thetahat_t - theta_*|| (spectral norm) per trial and t: trials x len(t), NaN at t = 0"},
    {"subsampled_state_norm", "|Xbar_tau| = |X_{kappa tau}| per trial and tau: trials x len(tau)"},
    {"max_abs_u", "max_{t < T} |U_t| per trial: trials"},
};

// What the progress callable sees: fractions of one call in [0, 1] (a check run maps
// each check's own fraction into its share).
struct ProgressState {
  py::object callable;  // None: no progress callable (signals are still seen)
  double offset = 0.0, width = 1.0;
  double shown = 0.0;  // the largest fraction passed on: the callable never sees one go back
};

// A progress callback (the engine's, a check's): takes the GIL, calls the progress
// callable, raises Interrupted when it raised or Python has a pending signal.
std::function<void(double)> ProgressHook(std::shared_ptr<ProgressState> state) {
  return [state](double fraction) {
    py::gil_scoped_acquire acquire;
    if (PyErr_CheckSignals() != 0) throw Interrupted{};
    if (state->callable.is_none()) return;
    // A part that reports in several passes (the ledger's calibration rounds) would restart.
    const double f = std::max(state->shown, state->offset + state->width * std::clamp(fraction, 0.0, 1.0));
    state->shown = f;
    try {
      state->callable(f);
    } catch (py::error_already_set& e) {
      e.restore();
      throw Interrupted{};
    }
  };
}

std::shared_ptr<ProgressState> Progress(const py::object& callable) {
  auto s = std::make_shared<ProgressState>();
  s->callable = callable;
  return s;
}

// Runs `f` without the GIL; a Python error seen meanwhile is raised.
template <typename F>
auto WithoutGil(F&& f) {
  try {
    py::gil_scoped_release release;
    return f();
  } catch (const Interrupted&) {
    throw py::error_already_set();
  }
}

py::dict Bounds(const Plant& plant, bool certified_alternative, bool design) {
  const Problem& problem = plant.source.problem;
  const nlohmann::json j = WithoutGil([&] {
    return cli::BoundsJson(problem, bounds::ComputeQuantities(
                                        problem, {.certified_alternative = certified_alternative,
                                                  .design_queries = design}));
  });
  return ToPython(j);
}

py::dict Simulate(const Plant& plant, std::optional<std::int64_t> trials,
                  std::optional<std::int64_t> horizon, std::optional<std::uint64_t> seed, int threads,
                  std::optional<std::vector<std::int64_t>> times, bool uncontrolled,
                  const std::string& isa, const py::object& progress) {
  const Problem& problem = plant.source.problem;
  sim::Options o;
  // The lane kernels' instruction set, as simulate --isa (a request this CPU or build
  // cannot run is refused by sim::Simulate, before any work).
  o.isa = sim::IsaFromOption(isa, "simulate: isa");
  o.mode = uncontrolled ? sim::Mode::kUncontrolled : sim::Mode::kAlgorithm1;
  if (Count(trials, "simulate: trials")) o.trials = *trials;
  if (Count(horizon, "simulate: horizon")) o.horizon = *horizon;
  o.seed = seed;
  // Before any work (sim::Simulate resolves 0: every hardware thread).
  RequireThreadCount(report::OptionWhere("simulate", report::kThreadsOption, report::OptionNames::kPython),
                     threads);
  o.threads = threads;
  if (times) o.times = *times;
  o.progress = ProgressHook(Progress(progress));
  const sim::Result r = WithoutGil([&] { return sim::Simulate(problem, o); });
  py::dict out = ToPython(cli::SimulateJson(problem, r));
  const auto count = static_cast<std::size_t>(r.count());
  // Grid-major storage: value of trial i at grid point g is [g * count + i].
  out["t"] = ArrayOf(r.t_grid);
  out["tau"] = ArrayOf(r.tau_grid);
  out["state_norm"] = RowMajorOf(r.state_norm.data(), count, r.t_grid.size());
  out["estimation_error"] = RowMajorOf(r.estimation_error.data(), count,
                                       r.estimation_error.empty() ? 0 : r.t_grid.size());
  // The sub-sampled states Xbar_tau = X_{kappa tau} (eqn:closed-loop-system) on the tau-grid.
  out["subsampled_state_norm"] = RowMajorOf(r.subsampled_norm.data(), count, r.tau_grid.size());
  out["max_abs_u"] = ArrayOf(r.max_control_norm);
  return out;
}

// One trial's trajectory kept as arrays: row t of X is X_t (t = 0..T), of U, W, V the
// step t (t = 0..T-1).
class ArrayTrajectory : public sim::TrajectorySink {
 public:
  ArrayTrajectory(std::int64_t horizon, int n, int m, bool controlled)
      : n_(n), m_(m), x_(static_cast<std::size_t>((horizon + 1) * n)),
        u_(static_cast<std::size_t>(horizon * m)), w_(static_cast<std::size_t>(horizon * n)),
        v_(controlled ? static_cast<std::size_t>(horizon * m) : 0) {}
  void OnStep(const sim::StepRecord& s) override {
    const auto t = static_cast<std::size_t>(s.t);
    std::copy(s.x.data(), s.x.data() + n_, x_.data() + t * n_);
    std::copy(s.x_next.data(), s.x_next.data() + n_, x_.data() + (t + 1) * n_);
    std::copy(s.u.data(), s.u.data() + m_, u_.data() + t * m_);
    std::copy(s.w.data(), s.w.data() + n_, w_.data() + t * n_);
    if (!v_.empty() && s.v.size() == m_) std::copy(s.v.data(), s.v.data() + m_, v_.data() + t * m_);
  }
  // Rows of `width` values, C order.
  static py::array_t<double> Rows(const std::vector<double>& v, int width) {
    const std::size_t rows = width == 0 ? 0 : v.size() / static_cast<std::size_t>(width);
    py::array_t<double> out({rows, static_cast<std::size_t>(width)});
    std::copy(v.begin(), v.end(), out.mutable_data());
    return out;
  }
  int n_, m_;
  std::vector<double> x_, u_, w_, v_;
};

py::dict SimulateTrial(const Plant& plant, std::int64_t trial, std::optional<std::int64_t> horizon,
                       std::optional<std::uint64_t> seed, bool uncontrolled) {
  const Problem& problem = plant.source.problem;
  sim::Options o;
  o.mode = uncontrolled ? sim::Mode::kUncontrolled : sim::Mode::kAlgorithm1;
  if (Count(horizon, "simulate_trial: horizon")) o.horizon = *horizon;
  o.seed = seed;
  if (trial < 0)
    throw InputError("simulate_trial: trial is " + std::to_string(trial) + ", but must be >= 0");
  // The trial's draws depend on (seed, trial) only: any trial index is one of a run of
  // at least trial + 1 trials.
  o.trials = std::max<std::int64_t>(problem.simulation.trials, trial + 1);
  const std::int64_t T = o.horizon > 0 ? o.horizon : problem.simulation.horizon;
  // The arrays hold (T + 1) n + T (n + 2 m) doubles: refused before any work beyond the
  // run's memory limit (lib/memory_limit.h), as a simulation's statistics are.
  const double bytes = 8.0 * static_cast<double>(T + 1) * (2.0 * problem.n() + 2.0 * problem.m());
  if (T < 1 || bytes > MemoryLimitBytes())
    throw InputError(fmt::format("simulate_trial: horizon is {}, but must be >= 1 and small enough "
                                 "that the trajectory ({:.3g} GB) fits in {:.3g} GB (half of this "
                                 "machine's memory)",
                                 T, bytes / 1e9, MemoryLimitBytes() / 1e9));
  ArrayTrajectory sink(T, problem.n(), problem.m(), !uncontrolled);
  // The replay of `simulate --replay I --trajectory` (sim::ReplayTrial), bit for bit
  // that trial inside a batch.
  const sim::Result r = WithoutGil([&] { return sim::ReplayTrial(problem, o, trial, &sink); });
  py::dict out;
  out["trial"] = trial;
  out["seed"] = r.seed;
  out["horizon"] = r.horizon;
  out["mode"] = std::string(sim::ToString(r.mode));
  py::array_t<std::int64_t> t(static_cast<py::ssize_t>(T + 1));
  for (std::int64_t i = 0; i <= T; ++i) t.mutable_data()[i] = i;
  out["t"] = t;
  out["X"] = ArrayTrajectory::Rows(sink.x_, problem.n());
  out["U"] = ArrayTrajectory::Rows(sink.u_, problem.m());
  out["W"] = ArrayTrajectory::Rows(sink.w_, problem.n());
  out["V"] = ArrayTrajectory::Rows(sink.v_, problem.m());
  out["max_abs_u"] = r.max_control_norm.at(0);
  return out;
}

// The Theorem 2 bound on |Xbar_tau| at each tau (bounds::TheoremBoundAt; NaN where undefined).
py::array_t<double> TheoremBound(const Plant& plant,
                                 const py::array_t<double, py::array::c_style | py::array::forcecast>& tau) {
  const Problem& problem = plant.source.problem;
  const bounds::Quantities q = WithoutGil([&] { return bounds::ComputeQuantities(problem); });
  py::array_t<double> out(tau.size());
  const double* in = tau.data();
  for (py::ssize_t i = 0; i < tau.size(); ++i)
    out.mutable_data()[i] = bounds::TheoremBoundAt(q, problem.delta, in[i]).value_or(std::nan(""));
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

py::list Check(const Plant& plant, std::optional<std::vector<std::string>> claims,
               double alpha, double scale, std::optional<std::uint64_t> seed, int threads,
               const py::object& perturb, const std::string& stopping, std::int64_t batch_size,
               const py::object& progress) {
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
  const std::shared_ptr<ProgressState> state = Progress(progress);
  ctx.progress = ProgressHook(state);
  // One check at a time (Ctrl-C is seen between them), then the family-wise control over
  // all: as `boundcheck check` does (report::RunChecksInTurn). Check i of N has the
  // share [i/N, (i+1)/N) of the progress.
  report::CheckTurnHooks hooks;
  const std::function<void(double)> hook = ProgressHook(state);
  hooks.before = [state, hook](std::size_t index, std::size_t count, const std::string&) {
    state->width = 1.0 / static_cast<double>(std::max<std::size_t>(count, 1));
    state->offset = static_cast<double>(index) * state->width;
    hook(0.0);
  };
  hooks.after = [hook](const checks::CheckResult&) { hook(1.0); };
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
    {"ledger",
     [](const py::handle& v, const std::string& w, report::CertifyOptions& o) {
       o.ledger = Arg<bool>(v, w, "a bool");
     }},
};

// "trials, horizon, ...": the keywords of certify().
std::string CertifyKeywordList() {
  std::vector<std::string> names;
  for (const CertifyKeyword& k : kCertifyKeywords) names.emplace_back(k.name);
  return Join(names, ", ");
}

py::dict Certify(const Plant& plant, const py::object& out, const py::dict& kwargs,
                 const py::object& progress) {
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
  // One fraction for the whole call: the simulation takes [0, a), the checks [a, b) (check
  // i of N the share [a + (b - a) i / N, a + (b - a) (i + 1) / N)), the ledger [b, 1). The
  // checks run one at a time with the progress hook inside, so Ctrl-C is seen there too.
  const bool checks_run = !o.no_checks && !o.uncontrolled;
  const double b = o.ledger ? 0.9 : 1.0;
  const double a = checks_run ? 0.1 * b : b;
  const std::shared_ptr<ProgressState> state = Progress(progress);
  const std::function<void(double)> hook = ProgressHook(state);
  report::Progress hooks;
  hooks.fraction = hook;
  hooks.phase = [state, a, b](const std::string& phase) {
    if (phase == report::kPhaseSimulation) state->offset = 0.0, state->width = a;
    if (phase == report::kPhaseChecks) state->offset = a, state->width = 0.0;
    if (phase == report::kPhaseLedger) state->offset = b, state->width = 1.0 - b;
  };
  hooks.check = [state, hook, a, b](std::size_t i, std::size_t n, const std::string&) {
    state->width = (b - a) / static_cast<double>(std::max<std::size_t>(n, 1));
    state->offset = a + static_cast<double>(i) * state->width;
    hook(0.0);
  };
  std::vector<checks::CheckResult> results;
  // What results.json holds (report::ResultsJson, the one place it is built).
  const nlohmann::json results_json = WithoutGil([&] {
    report::CertifyData data =
        report::RunCertify(plant.source.problem, plant.source.toml_text, o, hooks);
    data.checks_skipped = PythonWording(data.checks_skipped);
    report::StagedDirectory staged(target);
    const std::vector<report::FigureOutcome> figures = report::WriteReportFiles(data, staged.path());
    // A figure gnuplot could not draw: no report is committed (app/report/report_figures.h).
    report::RequireFiguresMade(figures, target);
    staged.Commit();
    if (data.checks) results = data.checks->results;
    state->offset = 1.0, state->width = 0.0;  // done, whichever parts ran
    hook(1.0);
    return report::ResultsJson(data, figures);
  });
  py::dict returned = ToPython(results_json);
  // The report (NOT CERTIFIED, exit code 3 in its results.json) is written; the call raises.
  RaiseOnNumericalFailure(results, returned);
  return returned;
}

// The slack ledger of theorem:stability-bound-all-epsilon (app/report/ledger.h): what
// `boundcheck ledger --json` prints for the same options (the command's defaults for
// those not given: chains, orders, links, eps policy).
py::dict Ledger(const Plant& plant, std::optional<double> tau, std::optional<std::int64_t> trials,
                std::optional<std::int64_t> horizon, std::optional<std::int64_t> max_horizon,
                double alpha, std::optional<std::uint64_t> seed, int threads,
                const py::object& progress) {
  const Problem& problem = plant.source.problem;
  ledger::LedgerSettings settings;
  if (tau) {
    if (!(*tau > 0.0))
      throw InputError(fmt::format("ledger: tau is {}, but must be > 0 (a block time)", *tau));
    settings.tau_star = *tau;
  }
  checks::RequireAlpha("ledger: alpha", alpha);
  settings.alpha = alpha;
  ledger::MeasurementSettings& m = settings.measure;
  if (Count(trials, "ledger: trials")) m.trials = *trials;
  if (Count(horizon, "ledger: horizon")) m.horizon = *horizon;
  if (Count(max_horizon, "ledger: max_horizon")) m.max_horizon = *max_horizon;
  m.alpha_envelope = alpha / 2.0;
  m.alpha_growth = alpha / 2.0;
  RequireThreadCount("ledger: threads", threads);
  m.threads = ResolveThreads(threads);
  m.seed = seed.value_or(problem.simulation.seed);
  m.progress = ProgressHook(Progress(progress));
  const nlohmann::json j = WithoutGil([&] {
    const bounds::Quantities q = bounds::ComputeQuantities(
        problem, {.certified_alternative = false, .design_queries = false});
    if (!q.epsilon || !q.log_K)
      throw InputError("ledger: the theorem's quantities of plant " + problem.name +
                       " are undefined (epsilon or ln K; bounds() says which assumption fails), "
                       "but must be defined for its proof to have a ledger");
    ledger::LedgerResult result = ledger::ComputeLedger(problem, q, settings);
    if (!result.observed_quantile_at_tau) result.observed_quantile_at_tau = settings.observed_quantile_at_tau;
    return report::LedgerJson(problem, result);
  });
  return ToPython(j);
}

// The registered claims in registry order: (label, title, kind, needs a plant).
py::list ClaimTable() {
  py::list out;
  for (const checks::CheckSpec& spec : checks::AllChecks()) {
    out.append(py::make_tuple(spec.label, spec.title, std::string(checks::ToString(spec.kind)),
                              spec.needs_plant));
  }
  return out;
}

}  // namespace
}  // namespace boundcheck::python

PYBIND11_MODULE(_boundcheck, m) {
  using namespace boundcheck::python;
  namespace bc = boundcheck;
  // Before anything else, holding the GIL alone (the import lock): numpy's C API, which
  // pybind11 would otherwise initialise at the first array made (see the file comment).
  py::module_::import("numpy");
  (void)py::detail::npy_api::get();
  (void)py::array_t<double>(0);

  m.doc() = "The extension of the package boundcheck (python/boundcheck/__init__.py holds the "
            "public calls; docs/python.md)";
  m.attr("__version__") = BOUNDCHECK_VERSION;
  static py::exception<bc::InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<bc::NumericalError> numerical_error(m, "NumericalError", PyExc_ArithmeticError);
  input_error.attr("__module__") = "boundcheck";
  numerical_error.attr("__module__") = "boundcheck";
  input_error.attr("__doc__") =
      "Bad input (exit code 2 of the commands): a plant file, dict or argument that cannot be "
      "used. A ValueError; the message names the key or the argument.";
  numerical_error.attr("__doc__") =
      "A numerical failure (exit code 3 of the commands). An ArithmeticError; from check and "
      "certify, its `results` hold what the call would have returned.";
  NumericalErrorType() = numerical_error.ptr();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const bc::InputError& e) {
      PyErr_SetString(input_error.ptr(), PythonWording(e.what()).c_str());
    } catch (const bc::NumericalError& e) {
      PyErr_SetString(numerical_error.ptr(), e.what());
    }
  });

  py::class_<Plant>(m, "Plant")
      .def_property_readonly("name", [](const Plant& p) { return p.source.problem.name; })
      .def_property_readonly("n", [](const Plant& p) { return p.source.problem.n(); })
      .def_property_readonly("m", [](const Plant& p) { return p.source.problem.m(); })
      .def_property_readonly("kappa", [](const Plant& p) { return p.source.problem.kappa; })
      .def_property_readonly("A", [](const Plant& p) { return ArrayOf(p.source.problem.A); })
      .def_property_readonly("B", [](const Plant& p) { return ArrayOf(p.source.problem.B); })
      .def_property_readonly("x0", [](const Plant& p) { return ArrayOf(p.source.problem.x0); })
      .def_property_readonly("u_max", [](const Plant& p) { return p.source.problem.u_max; })
      .def_property_readonly("delta", [](const Plant& p) { return p.source.problem.delta; })
      .def_property_readonly("source", [](const Plant& p) { return p.source.problem.source_path; })
      .def_property_readonly("overrides", [](const Plant& p) { return p.source.problem.overrides; })
      .def_property_readonly("path", [](const Plant& p) { return p.path; })
      .def_property_readonly("toml", [](const Plant& p) { return p.source.toml_text; })
      .def("_with_overrides", &WithOverrides, py::arg("overrides"))
      .def("__eq__",
           [](const Plant& a, const py::object& other) -> py::object {
             if (!py::isinstance<Plant>(other)) return py::reinterpret_borrow<py::object>(Py_NotImplemented);
             const Plant& b = other.cast<const Plant&>();
             return py::bool_(a.source.toml_text == b.source.toml_text && a.path == b.path &&
                              a.source.problem.source_path == b.source.problem.source_path &&
                              a.source.problem.overrides == b.source.problem.overrides);
           })
      .def("__hash__", [](const Plant& p) { return py::hash(py::str(p.source.toml_text)); })
      .def("__copy__", [](const Plant& p) { return Plant(p); })
      .def("__deepcopy__", [](const Plant& p, const py::object&) { return Plant(p); }, py::arg("memo"))
      .def(py::pickle([](const Plant& p) { return PlantState(p); },
                      [](const py::tuple& t) { return PlantOfState(t); }))
      .def("__repr__", [](const Plant& p) {
        std::string text = "<boundcheck.Plant '" + p.source.problem.name + "' n=" +
                           std::to_string(p.source.problem.n()) + " m=" +
                           std::to_string(p.source.problem.m());
        if (!p.source.problem.overrides.empty())
          text += " set=" + bc::Join(p.source.problem.overrides, ",");
        return text + ">";
      });

  m.def("plant_from_file", &PlantFromFile, py::arg("path"), py::arg("overrides"));
  m.def("plant_from_dict", &PlantFromDict, py::arg("table"), py::arg("overrides"));
  m.def("assignment", &Assignment, py::arg("key"), py::arg("value"));
  m.def("bounds", &Bounds, py::arg("plant"), py::arg("certified_alternative"), py::arg("design"));
  m.def("simulate", &Simulate, py::arg("plant"), py::arg("trials"), py::arg("horizon"),
        py::arg("seed"), py::arg("threads"), py::arg("times"), py::arg("uncontrolled"),
        py::arg("isa"), py::arg("progress"));
  m.def("simulate_trial", &SimulateTrial, py::arg("plant"), py::arg("trial"), py::arg("horizon"),
        py::arg("seed"), py::arg("uncontrolled"));
  m.def("theorem_bound", &TheoremBound, py::arg("plant"), py::arg("tau"));
  m.def("check", &Check, py::arg("plant"), py::arg("claims"), py::arg("alpha"), py::arg("scale"),
        py::arg("seed"), py::arg("threads"), py::arg("perturb"), py::arg("stopping"),
        py::arg("batch_size"), py::arg("progress"));
  m.def("certify", &Certify, py::arg("plant"), py::arg("out"), py::arg("options"),
        py::arg("progress"));
  m.def("ledger", &Ledger, py::arg("plant"), py::arg("tau"), py::arg("trials"), py::arg("horizon"),
        py::arg("max_horizon"), py::arg("alpha"), py::arg("seed"), py::arg("threads"),
        py::arg("progress"));
  m.def("claim_table", &ClaimTable);
  m.def("python_wording", &PythonWording, py::arg("message"));

  py::dict arrays;
  for (const ResultArray& a : kResultArrays) arrays[a.name] = a.holds;
  m.attr("RESULT_ARRAYS") = arrays;
  // The options of the checks: their keywords, defaults and help are the command's
  // (app/report/check_run.h).
  namespace r = bc::report;
  const r::CheckOptions defaults;
  py::dict check_defaults;
  check_defaults["alpha"] = defaults.alpha;
  check_defaults["scale"] = defaults.scale;
  check_defaults["threads"] = defaults.threads;
  check_defaults["stopping"] = defaults.stopping;
  check_defaults["batch_size"] = defaults.batch_size;
  m.attr("CHECK_DEFAULTS") = check_defaults;
  py::dict help;
  for (const r::OptionText* o : {&r::kClaimsOption, &r::kAlphaOption, &r::kScaleOption, &r::kSeedOption,
                                 &r::kThreadsOption, &r::kStoppingOption, &r::kBatchSizeOption,
                                 &r::kPerturbOption}) {
    help[py::str(std::string(o->keyword))] = std::string(o->help);
  }
  m.attr("OPTION_HELP") = help;
  m.attr("CERTIFY_KEYWORDS") = CertifyKeywordList();
}
