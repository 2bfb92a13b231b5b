#pragma once
// The certificate report of `boundcheck certify PLANT.toml` (docs/report.md):
// everything the paper says about one plant, set against what was observed.
//
// Flow (each step only after the previous one succeeded, so bad input writes
// nothing):
//   1. ValidateCertifyOptions     options and check labels, before any work;
//   2. RunCertify                 bounds (bounds::ComputeQuantities), the Monte
//                                 Carlo of Algorithm 1 (sim::Simulate) and the
//                                 registered checks (checks::RunChecks), all in
//                                 memory;
//   3. WriteReportFiles           into a folder (the caller stages it with
//                                 report::StagedDirectory): report.md,
//                                 results.json, plant.toml (the plant file as
//                                 used, byte for byte) and the figures (SVG, with
//                                 the .dat and .gp they were drawn from).
//
// Determinism: report.md and results.json are functions of the plant file and
// the options (not of --threads, the output folder or the machine), except for
// the one section between kRunSectionBegin and kRunSectionEnd (command line as
// typed, git commit, machine, threads, run time; results.json: key "run").
// With CertifyOptions::deterministic that section says only that it was
// omitted (and "run" is null): the committed reports are made that way, so a
// regenerated report diffs only where results changed. Numbers are printed
// with fixed formats (FormatNumber) and rounded to 10 significant digits in
// results.json.
//
// Exit code (ExitCodeOf; lib/errors.h): 1 if any check FAILed; otherwise 4 if
// the theorem does not apply (bounds::Quantities::TheoremApplies() is false:
// an assumption of theorem:simplified-bound-v3 fails); otherwise 0. A refuted
// claim outranks an inapplicable theorem because a FAIL is a finding about
// the paper (or a negative control that worked), whatever the plant.
// InputError (2) and NumericalError (3) are thrown before anything is written.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bounds/quantities.h"
#include "checks/registry.h"
#include "checks/trial_split.h"
#include "lib/problem.h"
#include "lib/sim/simulator.h"

namespace boundcheck::report {

struct CertifyOptions {
  std::optional<std::int64_t> trials;   // default [simulation] trials
  std::optional<std::int64_t> horizon;  // default [simulation] horizon
  std::optional<std::uint64_t> seed;    // default [simulation] seed
  int threads = 0;                      // 0: all cores (never changes a result)
  double scale = 1.0;                   // check sizes (checks::CheckContext::size_scale)
  double alpha = 0.05;                  // per-check and family-wise level
  std::vector<std::string> claims;      // labels to check (empty: every registered check)
  std::vector<std::string> perturb;     // "LABEL=FACTOR", as given (checks::ParsePerturbation)
  bool no_checks = false;               // skip the checks
  bool uncontrolled = false;            // simulate with U = 0 (no checks: they are about Algorithm 1)
  bool deterministic = false;           // omit the run-specific section
  // For the run-specific section only.
  std::string command_line;  // as typed
  std::string source_dir;    // where `git rev-parse HEAD` is asked ("" : commit "unknown")
  // Splits the Monte Carlo over shards or MPI ranks (checks/trial_split.h);
  // null: all here. Never changes a result.
  checks::TrialSplit* split = nullptr;
};

// Throws InputError (naming the option and the value) for trials or horizon
// < 1, threads < 0, scale not finite and > 0, alpha outside (0, 0.5), a claim
// or --perturb label that is not a registered check, or a malformed --perturb.
void ValidateCertifyOptions(const CertifyOptions& options);

// What the simulation showed, per grid point (quantiles across trials, the
// inverse empirical CDF of lib/sim/quantile.h).
struct SimulationSummary {
  sim::Result result;  // the raw run (kept for results.json and the tests)
  std::vector<double> t, state_median, state_p90;                        // |X_t|
  std::vector<double> tau, subsampled_median, subsampled_p90, subsampled_q;  // |Xbar_tau|; q: 1 - delta
  std::vector<double> estimation_t, estimation_q;  // ||thetahat_T - theta_*||, (1 - delta)-quantile, T >= 1
  double max_control_norm = 0.0;                   // max over trials and t of |U_t|
};

// A curve of the paper's bounds, evaluated on a grid.
struct Curve {
  std::vector<double> x, y;
};

struct RunInfo {
  std::string git_commit = "unknown";
  std::string machine;  // uname: system, release, machine
  int nproc = 0;
  int threads = 0;
  double seconds_bounds = 0, seconds_simulation = 0, seconds_checks = 0, seconds_total = 0;
};

struct CertifyData {
  Problem problem;         // as run: [simulation] trials, horizon, seed resolved from the options
  std::string plant_text;  // the plant file, byte for byte (written as plant.toml)
  CertifyOptions options;
  bounds::Quantities quantities;
  std::optional<SimulationSummary> simulation;
  // The Theorem 2 bound (eqn:cor-stability-bound-all-epsilon-main-bound) on a
  // log grid of tau from 0 to ~1e3 tau_0' (x: tau, with tau = 0 at x = 1);
  // empty when undefined for this plant.
  Curve theorem_bound;
  // e(T, delta, x0) (def:e) on a log grid of T from 1 to max(horizon, 100 T_0);
  // empty when undefined (no BMSB constants or no sub-Gaussian proxy).
  Curve estimation_bound;
  std::string estimation_bound_missing;  // why it is empty
  std::optional<checks::RunReport> checks;
  std::string checks_skipped;  // why no checks ran ("" when they did)
  RunInfo run;
};

// Progress reporting (certify_command.cc shows it on a terminal only).
struct Progress {
  std::function<void(const std::string& phase)> phase;
  std::function<void(double fraction)> simulation;
};

// Steps 2 of the flow above. Throws InputError / NumericalError (nothing is
// written by it in any case).
CertifyData RunCertify(const Problem& problem, std::string plant_text, const CertifyOptions& options,
                       const Progress& progress = {});

int ExitCodeOf(const CertifyData& data);
// One line: "CERTIFIED: ...", "CHECK FAILED: ..." or "NOT CERTIFIED: ...".
std::string VerdictLine(const CertifyData& data);

struct FigureOutcome {
  std::string name;   // file stem, e.g. "fig-subsampled-state"
  std::string title;  // the figure's title
  bool ok = false;
  bool skipped = false;  // not drawn on purpose (e.g. bound figures of an uncontrolled run)
  std::string error;     // why it was not made or skipped (ok = false), or a warning
};

// Draws the three figures into `folder` (see docs/report.md):
//   fig-subsampled-state    theorem bound vs quantiles of |Xbar_tau|;
//   fig-estimation-error    e(T, delta, x0) vs the (1 - delta)-quantile of
//                           ||thetahat_T - theta_*||;
//   fig-state-norm          median and 90th percentile of |X_t| (sec:sim).
// A figure that cannot be made has ok = false and the reason.
std::vector<FigureOutcome> DrawReportFigures(const CertifyData& data,
                                             const std::filesystem::path& folder);

std::string RenderMarkdown(const CertifyData& data, const std::vector<FigureOutcome>& figures);
nlohmann::json ResultsJson(const CertifyData& data, const std::vector<FigureOutcome>& figures);

// Step 3: figures, report.md, results.json and plant.toml into `folder`.
// Throws InputError when a file cannot be written.
std::vector<FigureOutcome> WriteReportFiles(const CertifyData& data,
                                            const std::filesystem::path& folder);

// The command that reproduces the results from inside the report folder:
// "boundcheck certify plant.toml --trials N --horizon T --seed S ..." with
// every setting explicit (not --threads, --out or --deterministic).
std::string CanonicalCommand(const CertifyData& data);

inline constexpr const char* kRunSectionBegin = "<!-- run-specific section: begin -->";
inline constexpr const char* kRunSectionEnd = "<!-- run-specific section: end -->";

// `markdown` without the lines from kRunSectionBegin to kRunSectionEnd.
std::string StripRunSection(const std::string& markdown);

// Fixed number formats of the report: 6 significant digits ("{:.6g}"),
// "+inf", "-inf", "nan".
std::string FormatNumber(double value);
// A matrix as [[a, b], [c, d]] (FormatNumber entries); a vector as [a, b].
std::string FormatMatrix(const Eigen::MatrixXd& M);
std::string FormatVector(const Eigen::VectorXd& v);

// `json` with every floating-point number rounded to `digits` significant
// digits (integers, strings and the rest unchanged).
nlohmann::json RoundNumbers(const nlohmann::json& json, int digits = 10);

// Reads a text file whole (InputError naming it when it cannot be read).
std::string ReadTextFile(const std::filesystem::path& path);
// Writes a text file (InputError naming it when it cannot be written).
void WriteTextFile(const std::filesystem::path& path, const std::string& text);

}  // namespace boundcheck::report
