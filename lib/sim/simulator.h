#pragma once
// Monte Carlo engine for the closed loop of Algorithm 1 (alg:control-algorithm).
//
// One trial (mode kAlgorithm1), for t = 0, 1, ..., T-1 with X_0 = x0:
//   at t = kappa tau (a block start):
//     thetabar_tau = [Abar_tau, Bbar_tau] = (A0, B0) if tau = 0, thetahat_{kappa tau} otherwise
//                    (eqn:parameter-estimate; minimum-norm while G is singular, lib/sim/estimator.h)
//     ubar_tau     = sat_D(-g(Abar_tau, Bbar_tau) X_{kappa tau}),  D = u_max - C,
//                    g(A', B') = R_kappa(A', B')^+ A'^kappa        (eqn:control-strategy)
//                    sat_D on the Euclidean norm of the whole kappa m-vector
//   U_{kappa tau + k} = ubar_tau[(kappa-1-k) m .. (kappa-k) m) + V_{kappa tau + k}, k = 0..kappa-1
//                    (the stacked vector is [U_{kappa(tau+1)-1}; ...; U_{kappa tau}]: its LAST
//                     m entries drive U_{kappa tau})
//   X_{t+1} = A X_t + B U_t + W_t                                  (eqn:open-system)
// so that Xbar_tau = X_{kappa tau} follows eqn:closed-loop-system. If T is not a
// multiple of kappa the last block is cut at T.
// Modes: kUncontrolled: U_t = 0 (no V drawn). kFrozenEstimate: thetabar_tau =
// (frozen_A, frozen_B) for every tau, no learning: the system of
// lemma:stability-deterministic-param (eqn:parameterized-closed-loop-system)
// written step by step.
//
// Random streams: lib/sim/random_stream.h. Reproducibility: every number in a
// Result is a function of (problem, options without threads/progress/kernel
// choice, trial index) only: bit-identical for any thread count, any split of
// [0, trials) into shards [trials_from, trials_to), and any kernel. Kernels
// (docs/simulator.md): for n <= 8 and m <= 8 a lane kernel runs 16 trials in
// lockstep (SIMD; lib/sim/detail/lane_kernel.inc), as a fixed-size instantiation for a
// few (n, m, kappa) (lib/sim/detail/kernel_dispatch.cc) or run-time-sized for the others;
// the general kernel runs one trial at a time (any size) and, for n, m <= 8,
// evaluates the lane kernels' block-start formulas on that trial, so that every
// kernel gives the same bits (tested). The estimate and the gain at block starts
// are certified fast formulas (for t < d, while G is singular, from the first
// samples), with the exact routines of lib/sim/estimator.h and lib/linalg.h for
// a trial whose certificate fails. Kernel::kAuto picks by problem only.
//
// Statistics (streaming: memory is O(trials x grid), not O(horizon)): on the
// t-grid, |X_t| and ||thetahat_t - theta_*|| (spectral norm; NaN at t = 0); on the
// tau-grid, |Xbar_tau|; per trial, max_t |U_t| and the first violation time of
// each bound curve (lib/sim/bound_curve.h), checked at every step.

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "lib/problem.h"
#include "lib/sim/bound_curve.h"

namespace boundcheck::sim {

enum class Mode { kAlgorithm1, kUncontrolled, kFrozenEstimate };
// kAuto: a lane kernel when n <= 8 and m <= 8 (the fixed-size instantiation where
// one exists, else the run-time-sized one), else the general kernel. kFixedSize: a
// lane kernel (throws InputError if n > 8 or m > 8). kRuntimeLanes: the
// run-time-sized lane kernel even where a fixed-size one exists (for tests and
// benchmarks). All give the same bits (docs/simulator.md).
enum class Kernel { kAuto, kGeneral, kFixedSize, kRuntimeLanes };
// The instruction set the lane kernels run (docs/simulator.md, "Instruction sets"). The
// default build has them for x86-64-v3 and x86-64-v4 and picks at run time; every
// variant gives the same bits (tests/lib/sim_isa_test.cc). kAuto: the environment
// variable BOUNDCHECK_ISA (v3, v4 or auto) when it is set, else the best this CPU
// runs. kV3, kV4 force one: InputError when this build lacks it or this CPU does not
// run it.
enum class Isa { kAuto, kV3, kV4 };

const char* ToString(Mode mode);
// The inverse of ToString(Mode): "algorithm1", "uncontrolled", "frozen-estimate"
// (ModeNames(), in declaration order); nullopt for any other name.
std::optional<Mode> ModeFromString(std::string_view name);
std::vector<std::string_view> ModeNames();
const char* ToString(Kernel kernel);
// "auto", "v3", "v4" (IsaNames(), in declaration order) and the inverse (nullopt for any
// other name).
const char* ToString(Isa isa);
std::optional<Isa> IsaFromString(std::string_view name);
// The same for an option's value: InputError "<option> is '<text>', but must be auto, v3
// or v4" for any other (simulate --isa, the Python module's isa=).
Isa IsaFromOption(std::string_view text, std::string_view option);
std::vector<std::string_view> IsaNames();

struct Options {
  Mode mode = Mode::kAlgorithm1;
  // kFrozenEstimate: the fixed (Abar, Bbar); default (A0, B0) of the problem.
  std::optional<Eigen::MatrixXd> frozen_A;
  std::optional<Eigen::MatrixXd> frozen_B;

  std::int64_t trials = -1;            // -1: problem.simulation.trials
  std::int64_t horizon = -1;           // T; -1: problem.simulation.horizon
  std::optional<std::uint64_t> seed;   // default problem.simulation.seed
  std::int64_t trials_from = 0;        // this run's shard [trials_from, trials_to)
  std::int64_t trials_to = -1;         // -1: trials
  int threads = 0;                     // 0 (the default, as the command's and Python's): every
                                       // hardware thread; the Result never depends on it

  // t-grid: round(10^(k / grid_points_per_decade)) in [1, T], plus 0, T and `times`.
  // tau-grid: the same rule on [1, floor(T/kappa)], plus 0, floor(T/kappa) and `block_times`.
  int grid_points_per_decade = 10;
  std::vector<std::int64_t> times;
  std::vector<std::int64_t> block_times;
  bool estimation_error = true;        // record ||thetahat_t - theta_*|| on the t-grid
  // Record |Xbar_tau| on the tau-grid; false: tau_grid and subsampled_norm stay empty
  // (and block_times is ignored), which saves their memory and its first touch.
  bool subsampled_norm = true;
  // Record U_t (all m components) at these times: ascending, distinct, each in [0, T);
  // empty (the default): none. Result::control holds them (certify's |U_t| summary at
  // the block starts, app/report/certify_run.cc, instead of a replay of every trial).
  std::vector<std::int64_t> control_times;

  std::vector<BoundCurve> bounds;

  // For tests of the deterministic structure (deadbeat): W = 0 and/or V = 0.
  bool disable_disturbance = false;
  bool disable_excitation = false;

  Kernel kernel = Kernel::kAuto;
  Isa isa = Isa::kAuto;
  // At most this many values in one per-trial array of the Result (trials of this range x
  // grid points), checked before any work, with `array_limit_reason` in the InputError: a
  // part of a sharded or MPI check or certify run is read back whole by `merge` and the
  // ranks, which refuse more (app/shard/result_h5.h, kMaxPartValues). 0: no limit.
  std::int64_t array_limit = 0;
  std::string array_limit_reason;
  // Called on the calling thread about every 0.1 s with the fraction done. If it
  // throws, the run stops after the trials in progress and Simulate rethrows that
  // exception (how the Python module stops a run on Ctrl-C).
  std::function<void(double)> progress;
};

struct ViolationRecord {
  std::string name;
  BoundQuantity quantity = BoundQuantity::kStateNorm;
  std::int64_t start = 0;
  std::vector<std::int64_t> first_violation;   // per trial of the shard; -1: none
  std::vector<std::int64_t> violating_trials;  // absolute trial indices, ascending
};

struct Result {
  std::string problem_name;
  Mode mode = Mode::kAlgorithm1;
  int n = 0, m = 0, kappa = 0;
  std::uint64_t seed = 0;
  std::int64_t trials = 0;       // of the whole run
  std::int64_t trials_from = 0;  // this shard
  std::int64_t trials_to = 0;
  std::int64_t horizon = 0;
  bool outside_assumption_1 = false;  // W is Student-t: not sub-Gaussian (assump:disturbance)
  std::string disturbance_law;

  std::vector<std::int64_t> t_grid;
  std::vector<std::int64_t> tau_grid;
  // Grid-major: value of trial i at grid point g is [g * count() + (i - trials_from)].
  std::vector<double> state_norm;       // |X_t|, t in t_grid
  std::vector<double> subsampled_norm;  // |X_{kappa tau}|, tau in tau_grid
  std::vector<double> estimation_error; // ||thetahat_t - theta_*||, t in t_grid (empty if off)
  std::vector<double> max_control_norm; // per trial: max_{t < T} |U_t|
  // U_t at Options::control_times, row r = g * m + j (component j at control_times[g]):
  // [r * count() + (i - trials_from)]; the bits ReplayTrial's StepRecord::u has.
  std::vector<std::int64_t> control_times;
  std::vector<double> control;
  std::vector<ViolationRecord> violations;  // one per Options::bounds, same order

  // Diagnostics (deterministic, the same for every kernel when n, m <= 8): trials
  // that took the exact routines at a block start because a certificate failed
  // (dependent samples, ill-conditioned G or R), counted per block.
  std::int64_t fallback_solves = 0;
  std::string kernel;  // "fixed<n,m,kappa>x16", "lanes<n,m,kappa>x16" or "general"
  // The instruction set that ran it: "x86-64-v3" or "x86-64-v4" in the default build,
  // the build's own (cmake/BoundcheckArch.cmake: "native", ...) without dispatch; the
  // general kernel runs the build's own. Empty for a result read from a shard file.
  std::string isa;
  int threads = 1;
  double seconds = 0.0;
  double steps_per_second = 0.0;  // plant steps (trials x horizon) per wall second

  std::int64_t count() const { return trials_to - trials_from; }
  // The block starts where Algorithm 1 re-estimates (tau >= 1, kappa tau < T) over this
  // result's trials, what fallback_solves counts against; 0 in a mode without learning.
  std::int64_t learning_block_starts() const {
    return mode == Mode::kAlgorithm1 && kappa >= 1 && horizon >= 1 ? count() * ((horizon - 1) / kappa) : 0;
  }
  // fallback_solves >= 1 % of them: simulate's text and certify's report say so.
  bool fallbacks_frequent() const {
    const std::int64_t starts = learning_block_starts();
    return starts > 0 && fallback_solves >= (starts + 99) / 100;
  }
  std::span<const double> StateNormAt(std::size_t g) const;
  std::span<const double> SubsampledNormAt(std::size_t g) const;
  std::span<const double> EstimationErrorAt(std::size_t g) const;
};

// Runs trials [trials_from, trials_to) of the Monte Carlo. Throws InputError for
// bad options (message names the option and the value), NumericalError if a
// numerical step fails, and sim::NonFiniteError (lib/sim/finite_check.h) when
// a statistic of some trial is NaN or infinite (ReplayTrial does not: it is
// how such a trial is inspected).
Result Simulate(const Problem& problem, const Options& options);

// How many trials the kernel Simulate picks for (problem, options) runs in lockstep:
// the lane kernels' group (16), or 1 for the general kernel. A run of N trials keeps
// at most ceil(N / this) threads busy. Throws InputError where Simulate would refuse
// options.kernel for the plant's sizes.
int TrialsPerGroup(const Problem& problem, const Options& options);

// Concatenates shards that tile [a, b) in order (same problem and options);
// equal to one run over [a, b). Throws InputError if they do not fit.
Result MergeShards(const std::vector<Result>& shards);

// ---- One trial, replayed alone, with its trajectory ----
struct StepRecord {
  std::int64_t t = 0;
  Eigen::VectorXd x;       // X_t
  Eigen::VectorXd u;       // U_t
  Eigen::VectorXd w;       // W_t
  Eigen::VectorXd v;       // V_t (empty when uncontrolled)
  Eigen::VectorXd x_next;  // X_{t+1}
};
struct BlockRecord {
  std::int64_t tau = 0;
  Eigen::VectorXd x;       // Xbar_tau = X_{kappa tau}
  Eigen::MatrixXd A_bar;   // thetabar_tau (empty when uncontrolled)
  Eigen::MatrixXd B_bar;
  Eigen::VectorXd u_bar;   // sat_D(-g X), stacked [U_{kappa(tau+1)-1}; ...; U_{kappa tau}] - V
};
class TrajectorySink {
 public:
  virtual ~TrajectorySink() = default;
  virtual void OnBlock(const BlockRecord& block) {}
  virtual void OnStep(const StepRecord& step) {}
};
// Keeps everything (memory O(T): for tests and short replays).
class TrajectoryRecorder : public TrajectorySink {
 public:
  void OnBlock(const BlockRecord& block) override { blocks.push_back(block); }
  void OnStep(const StepRecord& step) override { steps.push_back(step); }
  std::vector<BlockRecord> blocks;
  std::vector<StepRecord> steps;
};
// Streams "t,x1..xn,u1..um,w1..wn,v1..vm,norm_x" lines (X_t, U_t, W_t, V_t, |X_t|;
// the last line t = T has empty u, w, v).
class CsvTrajectoryWriter : public TrajectorySink {
 public:
  explicit CsvTrajectoryWriter(std::ostream& out, int n, int m);
  void OnStep(const StepRecord& step) override;
  void Finish();  // writes the final state X_T
 private:
  std::ostream& out_;
  int n_, m_;
  Eigen::VectorXd last_;
  std::int64_t last_t_ = 0;
};

// Replays trial `trial` (0 <= trial < trials) with the same kernel and
// arithmetic as inside a batch: the returned one-trial Result equals the batch's
// values for that trial bit for bit, and `sink` (may be null) receives its
// trajectory.
Result ReplayTrial(const Problem& problem, const Options& options, std::int64_t trial,
                   TrajectorySink* sink);

// ---- One block with a fixed estimate (for checks of
// lemma:stability-deterministic-param and eqn:closed-loop-system) ----
// X_{kappa(tau+1)} from X_{kappa tau} = x, with thetabar fixed to (A_bar, B_bar),
// using the draws of steps kappa tau .. kappa tau + kappa - 1 of trial `trial`'s
// stream (the same draws the full simulation uses there): kappa steps of
// eqn:open-system with U = ubar-part + V. Same arithmetic as the general kernel,
// so chaining it equals the general kernel's kFrozenEstimate run bit for bit.
class BlockMap {
 public:
  BlockMap(const Problem& problem, const Eigen::Ref<const Eigen::MatrixXd>& A_bar,
           const Eigen::Ref<const Eigen::MatrixXd>& B_bar, std::uint64_t seed,
           bool disable_disturbance = false, bool disable_excitation = false);
  Eigen::VectorXd Next(const Eigen::Ref<const Eigen::VectorXd>& x, std::int64_t trial,
                       std::int64_t tau) const;
  const Eigen::MatrixXd& gain() const { return gain_; }  // g(A_bar, B_bar), kappa m x n

 private:
  Eigen::MatrixXd A_, B_, L_W_, gain_;
  int kappa_;
  double D_, C_, dof_;
  bool student_t_;
  std::uint64_t seed_;
  bool no_w_, no_v_;
};

Eigen::VectorXd SimulateBlock(const Problem& problem, const Eigen::Ref<const Eigen::VectorXd>& x,
                              const Eigen::Ref<const Eigen::MatrixXd>& A_bar,
                              const Eigen::Ref<const Eigen::MatrixXd>& B_bar, std::uint64_t seed,
                              std::int64_t trial, std::int64_t tau);

// The bytes of the statistics a Result keeps for `trials` trials (|X_t| and, when asked,
// the estimation error on t_points grid times, |Xbar_tau| on tau_points, max |U_t| and
// one first-violation time per bound curve, and `control_values` doubles of U_t a trial:
// Options::control_times x m), in floating point: no overflow. Simulate refuses more than
// MemoryLimitBytes() (lib/memory_limit.h) of them.
double ResultBytes(std::int64_t trials, std::size_t t_points, std::size_t tau_points,
                   bool estimation_error, std::size_t bound_curves, std::size_t control_values = 0);

// The default log-spaced grid on [0, last] (see Options), merged with `extra`
// (an entry outside [0, last] is refused: InputError), sorted, unique.
std::vector<std::int64_t> MakeGrid(std::int64_t last, int points_per_decade,
                                   const std::vector<std::int64_t>& extra, const char* what);

}  // namespace boundcheck::sim
