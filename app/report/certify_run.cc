#include "app/report/certify_run.h"

#include <fmt/format.h>
#include <sys/utsname.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <thread>

#include "app/report/format.h"
#include "app/report/process.h"
#include "lib/errors.h"
#include "lib/parallel.h"
#include "lib/quantile.h"
#include "lib/strings.h"

namespace boundcheck::report {

namespace {

// Linear grid points added to the simulator's log grid, so that the |X_t|
// figure (linear axes, as in sec:sim) is drawn from enough points.
constexpr int kLinearGridPoints = 200;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// The trimmed standard output of a program that succeeded ("" otherwise), run
// without a shell.
std::string ProgramOutput(const std::vector<std::string>& argv) {
  const ProgramResult r = RunProgram(argv, {}, StandardError::kDiscarded);
  if (!r.ok()) return "";
  std::string out = r.output;
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

// The provenance of the run: the git commit of the source folder (with a mark
// when the tree is dirty), uname and the hardware threads.
RunInfo MachineInfo(const CertifyOptions& options, int threads) {
  RunInfo info;
  if (!options.source_dir.empty()) {
    const std::string dir = options.source_dir;
    const std::string head = ProgramOutput({"git", "-C", dir, "rev-parse", "HEAD"});
    if (!head.empty()) {
      const std::string dirty =
          ProgramOutput({"git", "-C", dir, "status", "--porcelain", "--untracked-files=no"});
      info.git_commit = head + (dirty.empty() ? "" : " (with uncommitted changes)");
    }
  }
  struct utsname u {};
  if (uname(&u) == 0) info.machine = fmt::format("{} {} {}", u.sysname, u.release, u.machine);
  info.nproc = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  info.threads = threads;
  return info;
}

SimulationSummary Summarise(sim::Result r, double delta) {
  SimulationSummary s;
  const double ps[3] = {0.5, 0.9, 1.0 - delta};
  for (std::size_t g = 0; g < r.t_grid.size(); ++g) {
    const std::vector<double> v = sim::Quantiles(r.StateNormAt(g), std::span<const double>(ps, 2));
    s.t.push_back(static_cast<double>(r.t_grid[g]));
    s.state_median.push_back(v[0]);
    s.state_p90.push_back(v[1]);
    if (!r.estimation_error.empty() && r.t_grid[g] >= 1) {
      s.estimation_t.push_back(static_cast<double>(r.t_grid[g]));
      s.estimation_q.push_back(sim::Quantile(r.EstimationErrorAt(g), 1.0 - delta));
    }
  }
  for (std::size_t g = 0; g < r.tau_grid.size(); ++g) {
    const std::vector<double> v = sim::Quantiles(r.SubsampledNormAt(g), ps);
    s.tau.push_back(static_cast<double>(r.tau_grid[g]));
    s.subsampled_median.push_back(v[0]);
    s.subsampled_p90.push_back(v[1]);
    s.subsampled_q.push_back(v[2]);
  }
  for (double u : r.max_control_norm) s.max_control_norm = std::max(s.max_control_norm, u);
  s.result = std::move(r);
  return s;
}

// Trials per simulation of SummariseControl: its record is G m doubles a trial.
constexpr std::int64_t kControlChunkTrials = 4096;

// The max and 90th percentile of |U_t| across trials at the block starts of
// `t_grid` below the horizon. U_t of every trial is recorded by the simulator at those
// times (sim::Options::control_times: the lanes of a group at once; the bits a replay's
// StepRecord::u has) and its norm taken as a replay's u.norm() was, so the summary is a
// function of the trials only, whatever the threads or the split.
void SummariseControl(checks::TrialSplit* split, const Problem& problem,
                      const sim::Options& options, const std::vector<std::int64_t>& t_grid,
                      SimulationSummary& s) {
  std::vector<std::int64_t> grid;
  for (std::int64_t t : t_grid) {
    if (t < options.horizon && t % problem.kappa == 0) grid.push_back(t);
  }
  const std::int64_t trials = options.trials;
  const std::size_t G = grid.size();
  if (G == 0 || trials <= 0) return;
  sim::Options record = options;
  record.progress = nullptr;
  record.bounds.clear();
  record.estimation_error = false;
  record.subsampled_norm = false;
  record.times.clear();
  record.control_times = grid;
  const int m = problem.m();
  // Row i (|U_t| of trial i at the block starts) is a function of trial i only, so the
  // rows split over shards and ranks like every Monte Carlo range (checks/trial_split.h).
  const checks::SampleFill fill = [&](std::int64_t begin, std::int64_t end, double* out) {
    for (std::int64_t from = begin; from < end; from += kControlChunkTrials) {
      record.trials_from = from;
      record.trials_to = std::min(end, from + kControlChunkTrials);
      const sim::Result r = sim::Simulate(problem, record);
      const std::int64_t count = r.count();
      Eigen::VectorXd u(m);
      for (std::int64_t i = 0; i < count; ++i) {
        double* row = out + static_cast<std::size_t>(from - begin + i) * G;
        for (std::size_t g = 0; g < G; ++g) {
          for (int j = 0; j < m; ++j) {
            u(j) = r.control[(g * static_cast<std::size_t>(m) + static_cast<std::size_t>(j)) *
                                 static_cast<std::size_t>(count) +
                             static_cast<std::size_t>(i)];
          }
          row[g] = u.norm();
        }
      }
    }
  };
  const std::vector<double> norms =  // trial-major
      checks::SampleTrials(split, "certify:control", trials, static_cast<int>(G), fill);
  // All the rows, or this shard's part only (a shard run writes no report).
  const std::int64_t rows = static_cast<std::int64_t>(norms.size() / G);
  std::vector<double> column(static_cast<std::size_t>(rows));
  for (std::size_t g = 0; g < G; ++g) {
    for (std::int64_t i = 0; i < rows; ++i) {
      column[static_cast<std::size_t>(i)] = norms[static_cast<std::size_t>(i) * G + g];
    }
    s.control_t.push_back(static_cast<double>(grid[g]));
    s.control_max.push_back(*std::max_element(column.begin(), column.end()));
    s.control_p90.push_back(sim::Quantile(column, 0.9));
  }
}

void SortUnique(std::vector<std::int64_t>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

}  // namespace

checks::CheckContext ValidateCertifyOptions(const CertifyOptions& o, OptionNames names) {
  if (o.trials && *o.trials < 1) {
    throw InputError(fmt::format("certify: {} is {}, but must be >= 1",
                                 names == OptionNames::kPython ? "trials" : "--trials", *o.trials));
  }
  if (o.horizon && *o.horizon < 1) {
    throw InputError(fmt::format("certify: {} is {}, but must be >= 1",
                                 names == OptionNames::kPython ? "horizon" : "--horizon", *o.horizon));
  }
  return CheckContextOf(o, "certify", names);
}

CertifyData RunCertify(const Problem& problem, std::string plant_text,
                       const CertifyOptions& options, const Progress& progress) {
  // The checks' context from the options (threads resolved: 0 is every hardware thread).
  checks::CheckContext ctx = ValidateCertifyOptions(options);
  const auto start = std::chrono::steady_clock::now();
  const auto phase = [&](const std::string& what) {
    if (progress.phase) progress.phase(what);
  };
  CertifyData d;
  d.problem = problem;
  if (options.trials) d.problem.simulation.trials = *options.trials;
  if (options.horizon) d.problem.simulation.horizon = *options.horizon;
  if (options.seed) d.problem.simulation.seed = *options.seed;
  d.plant_text = std::move(plant_text);
  d.options = options;
  d.options.split = nullptr;  // used by this call only
  const int threads = ctx.threads;

  phase(kPhaseBounds);
  auto t0 = std::chrono::steady_clock::now();
  d.quantities = bounds::ComputeQuantities(d.problem, {.certified_alternative = true, .design_queries = true});
  d.theorem_bound = TheoremBoundCurve(d.quantities, d.problem.delta);
  d.estimation_bound = EstimationBoundCurve(d.problem, d.quantities, d.problem.simulation.horizon,
                                            &d.estimation_bound_missing);
  const double seconds_bounds = Seconds(t0);

  phase(kPhaseSimulation);
  t0 = std::chrono::steady_clock::now();
  sim::Options so;
  so.mode = options.uncontrolled ? sim::Mode::kUncontrolled : sim::Mode::kAlgorithm1;
  so.trials = d.problem.simulation.trials;
  so.horizon = d.problem.simulation.horizon;
  so.seed = d.problem.simulation.seed;
  so.threads = threads;
  so.estimation_error = true;
  const std::int64_t T = d.problem.simulation.horizon;
  const std::int64_t blocks = T / d.problem.kappa;
  // The linear grid at block starts t = kappa tau: |X_t| mixes the phases of
  // a kappa-step control block otherwise (the figure would zigzag).
  const std::int64_t kappa = d.problem.kappa;
  for (int k = 1; k < kLinearGridPoints; ++k) {
    so.times.push_back(T * k / kLinearGridPoints / kappa * kappa);
    if (blocks > 0) so.block_times.push_back(blocks * k / kLinearGridPoints);
  }
  SortUnique(so.times);
  SortUnique(so.block_times);
  if (progress.fraction) so.progress = progress.fraction;
  d.simulation = Summarise(
      checks::SimulateTrials(options.split, "certify:simulation", d.problem, so), d.problem.delta);
  if (!options.uncontrolled) {
    phase(kPhaseControlNorms);
    SummariseControl(options.split, d.problem, so, d.simulation->result.t_grid, *d.simulation);
    d.trajectories = ReplaySampleTrajectories(d.problem, so, kSampleTrajectoryCount);
  }
  const double seconds_simulation = Seconds(t0);

  t0 = std::chrono::steady_clock::now();
  if (options.no_checks) {
    d.checks_skipped = "--no-checks was given";
  } else if (options.uncontrolled) {
    d.checks_skipped = "--uncontrolled: the claims are about Algorithm 1, not about U_t = 0";
  } else {
    phase(kPhaseChecks);
    ctx.problem = &d.problem;
    ctx.quantities = &d.quantities;  // computed once above
    ctx.seed = d.problem.simulation.seed;
    ctx.split = options.split;
    // One check at a time (the same report as one checks::RunChecks call), so that the
    // progress can name each and a Ctrl-C is seen between and inside them.
    ctx.progress = progress.fraction;
    CheckTurnHooks turn;
    turn.before = progress.check;
    d.checks = RunChecksInTurn(ctx, options.claims, turn);
    ctx.progress = nullptr;
  }
  // certify --ledger (app/report/ledger.h): the ledger's own calibrations, seeded by the run's
  // seed, beside the simulated (1 - delta)-quantile of |Xbar| at the horizon's block time.
  if (options.ledger) {
    if (!d.quantities.epsilon || !d.quantities.log_K) {
      d.ledger_missing = "the theorem's quantities (epsilon, ln K) are undefined for this plant";
    } else {
      phase(kPhaseLedger);
      ledger::LedgerSettings ls;
      ls.measure.seed = d.problem.simulation.seed;
      ls.measure.threads = threads;
      // At the run's size: its trials (at least the 200 an order-statistic bound at the
      // default alpha needs) and its horizon, not grown (beyond it the envelope is class X,
      // under A-ext); `boundcheck ledger` calibrates at its own, larger defaults.
      ls.measure.trials = std::max<std::int64_t>(d.problem.simulation.trials, 200);
      const std::int64_t t_a = std::max<std::int64_t>(1000, 100 * (d.problem.n() + d.problem.m()));
      ls.measure.horizon = std::max<std::int64_t>(d.problem.simulation.horizon, 4 * t_a);
      ls.measure.max_horizon = ls.measure.horizon;
      if (progress.fraction) ls.measure.progress = progress.fraction;
      const double tau_star = static_cast<double>(d.problem.simulation.horizon) / d.problem.kappa;
      if (d.simulation && !options.uncontrolled) {
        for (std::size_t g = 0; g < d.simulation->tau.size(); ++g) {
          if (d.simulation->tau[g] <= tau_star) ls.observed_quantile_at_tau = d.simulation->subsampled_q[g];
        }
      }
      d.ledger = ledger::ComputeLedger(d.problem, d.quantities, ls);
      if (!d.ledger->observed_quantile_at_tau) d.ledger->observed_quantile_at_tau = ls.observed_quantile_at_tau;
    }
  }
  const double seconds_checks = Seconds(t0);

  d.run = MachineInfo(options, threads);
  d.run.seconds_bounds = seconds_bounds;
  d.run.seconds_simulation = seconds_simulation;
  d.run.seconds_checks = seconds_checks;
  d.run.seconds_total = Seconds(start);
  return d;
}

std::string CanonicalCommand(const CertifyData& d) {
  std::vector<std::string> w = {"boundcheck", "certify", "plant.toml"};
  w.push_back(fmt::format("--trials {}", d.problem.simulation.trials));
  w.push_back(fmt::format("--horizon {}", d.problem.simulation.horizon));
  w.push_back(fmt::format("--seed {}", d.problem.simulation.seed));
  if (d.options.uncontrolled) w.push_back("--uncontrolled");
  if (d.options.no_checks) w.push_back("--no-checks");
  if (d.options.ledger) w.push_back("--ledger");
  if (!d.options.no_checks && !d.options.uncontrolled) {
    w.push_back("--scale " + fmt::format("{:g}", d.options.scale));
    w.push_back("--alpha " + fmt::format("{:g}", d.options.alpha));
    if (!d.options.claims.empty()) {
      w.push_back("--claims " + ShellWord(Join(d.options.claims, ",")));
    }
    for (const std::string& p : d.options.perturb) w.push_back("--perturb " + ShellWord(p));
    // The stopping design, when it is not the default (so that a --stopping fixed report
    // keeps the command it had before the anytime design).
    if (d.options.stopping == checks::ToString(checks::Stopping::kFixed)) {
      w.push_back("--stopping fixed");
    } else if (d.options.batch_size != checks::kDefaultBatchSize) {
      w.push_back(fmt::format("--batch-size {}", d.options.batch_size));
    }
  }
  return Join(w, " ");
}

}  // namespace boundcheck::report
