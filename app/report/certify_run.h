#pragma once
// The certify run (`boundcheck certify PLANT.toml`, docs/report.md): the
// application service that gathers everything a report shows, in memory,
// before anything is written.
//
//   1. ValidateCertifyOptions  options and check labels, before any work
//                              (the checks' options: check_run.h);
//   2. RunCertify              bounds (bounds::ComputeQuantities), the bound
//                              curves (curves.h), the Monte Carlo of
//                              Algorithm 1 (sim::Simulate), the registered
//                              checks (checks::RunChecks) and the provenance
//                              of the run (git commit, machine, run time).
//
// The renderers (markdown.h, results_json.h, report_figures.h) only read CertifyData;
// none of them computes a bound or asks the machine anything.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "app/report/check_run.h"
#include "app/report/curves.h"
#include "app/report/ledger.h"
#include "app/report/trajectories.h"
#include "bounds/quantities.h"
#include "checks/registry.h"
#include "checks/trial_split.h"
#include "lib/problem.h"
#include "lib/sim/simulator.h"

namespace boundcheck::report {

// The options of the checks (claims, alpha, perturb, scale, threads, seed: check_run.h,
// shared with `check` and the Python module), and certify's own.
struct CertifyOptions : CheckOptions {
  std::optional<std::int64_t> trials;   // default [simulation] trials
  std::optional<std::int64_t> horizon;  // default [simulation] horizon
  bool no_checks = false;               // skip the checks
  bool uncontrolled = false;   // simulate with U = 0 (no checks: they are about Algorithm 1)
  bool deterministic = false;  // omit the run-specific section
  bool html = false;           // also write report.html (figures inline; pandoc)
  bool ledger = false;         // also the slack ledger (app/report/ledger.h; docs/ledger.md)
  // For the run-specific section only.
  std::string command_line;  // as typed
  std::string source_dir;    // where `git rev-parse HEAD` is asked ("" : commit "unknown")
  // Splits the Monte Carlo over shards or MPI ranks (checks/trial_split.h);
  // null: all here. Never changes a result.
  checks::TrialSplit* split = nullptr;
};

// Throws InputError (naming the option and the value, as `names` says) for trials or
// horizon < 1, or options of the checks that CheckContextOf (check_run.h) refuses; returns
// CheckContextOf's context.
checks::CheckContext ValidateCertifyOptions(const CertifyOptions& options,
                                            OptionNames names = OptionNames::kCommandLine);

// What the simulation showed, per grid point (quantiles across trials, the
// inverse empirical CDF of lib/quantile.h).
struct SimulationSummary {
  sim::Result result;  // the raw run (kept for results.json and the tests)
  std::vector<double> t, state_median, state_p90;  // |X_t|
  std::vector<double> tau, subsampled_median, subsampled_p90,
      subsampled_q;  // |Xbar_tau|; q: 1 - delta
  std::vector<double> estimation_t,
      estimation_q;               // ||thetahat_T - theta_*||, (1 - delta)-q, T >= 1
  double max_control_norm = 0.0;  // max over trials and t of |U_t|
  // |U_t| across trials at the block starts t = kappa tau < T of the grid: the
  // largest and the 90th percentile. Replayed trial by trial (sim::ReplayTrial,
  // bit for bit the batch's trials); empty when uncontrolled.
  std::vector<double> control_t, control_max, control_p90;
};

// The provenance of the run (the run-specific section; not in the committed
// reports): gathered by RunCertify, printed by the renderers.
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
  // The Theorem 2 bound (TheoremBoundCurve); empty when undefined for this plant.
  Curve theorem_bound;
  // e(T, delta, x0) (EstimationBoundCurve); empty when undefined.
  Curve estimation_bound;
  std::string estimation_bound_missing;  // why it is empty
  // The first trials replayed (ReplaySampleTrajectories); empty when uncontrolled.
  std::vector<SampleTrajectory> trajectories;
  std::optional<checks::RunReport> checks;
  std::string checks_skipped;  // why no checks ran ("" when they did)
  // The slack ledger (certify --ledger), computed after the checks; ledger_missing says why
  // there is none when --ledger was given and the theorem's quantities are undefined.
  std::optional<ledger::LedgerResult> ledger;
  std::string ledger_missing;
  RunInfo run;
};

// The phases of RunCertify, in order, as Progress::phase names them (the Python module maps
// three of them onto its one fraction).
inline constexpr const char* kPhaseBounds = "bounds";
inline constexpr const char* kPhaseSimulation = "simulation";
inline constexpr const char* kPhaseControlNorms = "control norms";
inline constexpr const char* kPhaseChecks = "checks";
inline constexpr const char* kPhaseLedger = "slack ledger";

// Progress reporting (certify_command.cc on stderr, the Python module's progress=). Any
// hook may be empty. A throw from one stops the run (the Python module's Ctrl-C).
struct Progress {
  // A phase begins: one of the kPhase names above.
  std::function<void(const std::string& phase)> phase;
  // In the checks phase, before check `index` of `count` (registry order, one at a time).
  std::function<void(std::size_t index, std::size_t count, const std::string& label)> check;
  // The fraction done of what runs now, in [0, 1]: the simulation, the current check (the
  // checks that report one), the ledger's measurements.
  std::function<void(double fraction)> fraction;
};

// Step 2 of the flow above. Throws InputError / NumericalError (nothing is
// written by it in any case).
CertifyData RunCertify(const Problem& problem, std::string plant_text,
                       const CertifyOptions& options, const Progress& progress = {});

// The command that reproduces the results from inside the report folder:
// "boundcheck certify plant.toml --trials N --horizon T --seed S ..." with
// every setting explicit (not --threads, --out or --deterministic).
std::string CanonicalCommand(const CertifyData& data);

}  // namespace boundcheck::report
