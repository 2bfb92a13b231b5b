#pragma once
// Internal to lib/sim: the precomputed plan of a run, where kernels write, the
// shared tables of bound curves, and the time-chunk driver. Not an API.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "lib/errors.h"
#include "lib/sim/detail/lanes.h"
#include "lib/sim/random_stream.h"
#include "lib/sim/simulator.h"

namespace boundcheck::sim::detail {

struct Plan {
  int n = 0, m = 0, kappa = 0, d = 0, P = 0;  // P = kappa m
  Mode mode = Mode::kAlgorithm1;
  bool learning = false;    // thetabar from OLS for tau >= 1
  bool controlled = true;   // false: U = 0
  bool student_t = false;
  double dof = 0.0;
  bool no_w = false, no_v = false;
  double C = 0.0, D = 0.0;
  Eigen::MatrixXd A, B, L_W, theta_star;
  Eigen::MatrixXd g_fixed;  // gain for tau = 0 (kAlgorithm1) or every tau (kFrozenEstimate)
  Eigen::MatrixXd A_first, B_first;  // thetabar_0 (for trajectory records)
  Eigen::VectorXd x0;
  std::uint64_t seed = 0;
  std::int64_t T = 0;
  std::vector<std::int64_t> t_grid, tau_grid;
  std::vector<std::int64_t> control_times;  // Options::control_times
  bool estimation_error = true;
  bool need_gram = true;   // learning || estimation_error || theta curves
  bool need_noise_corr = false;  // theta curves: E_t = sum W Z^T
  const std::vector<BoundCurve>* curves = nullptr;
  std::vector<int> state_curves, tau_curves, theta_curves;  // indices into *curves
  StepLayout layout;
};

struct Sinks {
  std::int64_t from = 0, count = 0;
  double* state_norm = nullptr;
  double* subsampled_norm = nullptr;
  double* estimation_error = nullptr;  // null when off
  double* max_control = nullptr;
  double* control = nullptr;  // Result::control; null when Options::control_times is empty
  std::vector<std::int64_t*> first_violation;  // per curve (index into *plan.curves)
  std::atomic<std::int64_t>* steps_done = nullptr;
  std::atomic<std::int64_t>* fallbacks = nullptr;
  std::size_t GridSlot(std::size_t g, std::int64_t trial) const {
    return g * static_cast<std::size_t>(count) + static_cast<std::size_t>(trial - from);
  }
};

// Steps per time chunk (rounded up to a multiple of kappa) and trials per batch
// sharing one set of bound tables.
inline constexpr std::int64_t kChunkSteps = 1024;
// Trials in lockstep in the fixed-size kernel.
inline constexpr int kFixedLanes = kPackLanes;  // lib/sim/detail/lanes.h
inline constexpr std::int64_t kBatchTrials = 256;
// Relative margin of the cheap upper bound on the estimation error.
inline constexpr double kCertificateMargin = 1.0 - 1e-9;

// Throws InputError("Simulate: bound curve '<name>' at t = <s> is nan, but must be a
// number"), out of line (lib/sim/simulator.cc): a cold path of the bound tables.
[[noreturn]] void RejectNaNBound(const BoundCurve& c, std::int64_t s);

inline double SquaredBound(double b, const BoundCurve& c, std::int64_t s) {
  if (std::isnan(b)) RejectNaNBound(c, s);
  if (b < 0.0) return -1.0;
  return b * b;  // +inf stays +inf
}

// Bound values of one time chunk, shared by the trials of a batch.
class ChunkTables {
 public:
  explicit ChunkTables(const Plan& plan) : plan_(plan) {
    const std::size_t nc = plan.curves ? plan.curves->size() : 0;
    tables_.resize(nc);
    initial_.assign(nc, std::numeric_limits<double>::infinity());
    for (std::size_t c = 0; c < nc; ++c) {
      const BoundCurve& curve = (*plan.curves)[c];
      if (curve.quantity != BoundQuantity::kEstimationError && curve.start <= 0) {
        double b = 0.0;
        curve.evaluate(0, 1, &b);
        initial_[c] = SquaredBound(b, curve, 0);
      }
    }
  }
  // Tables for t in (t0, t1] and tau in (t0/kappa, floor(t1/kappa)]; t0 % kappa == 0.
  void Fill(std::int64_t t0, std::int64_t t1) {
    t0_ = t0;
    tau0_ = t0 / plan_.kappa;
    for (std::size_t c = 0; c < tables_.size(); ++c) {
      const BoundCurve& curve = (*plan_.curves)[c];
      const bool tau = curve.quantity == BoundQuantity::kSubsampledStateNorm;
      const std::int64_t first = tau ? tau0_ + 1 : t0 + 1;
      const std::int64_t last = tau ? t1 / plan_.kappa : t1;
      std::vector<double>& tab = tables_[c];
      const std::int64_t len = std::max<std::int64_t>(0, last - first + 1);
      tab.assign(static_cast<std::size_t>(len), std::numeric_limits<double>::infinity());
      const std::int64_t from = std::max(first, curve.start);
      if (from <= last) {
        curve.evaluate(from, last - from + 1, tab.data() + (from - first));
        for (std::int64_t s = from; s <= last; ++s) {
          double& v = tab[static_cast<std::size_t>(s - first)];
          if (curve.quantity == BoundQuantity::kEstimationError) {
            if (std::isnan(v)) SquaredBound(v, curve, s);  // throws
          } else {
            v = SquaredBound(v, curve, s);
          }
        }
      }
    }
  }
  // Squared bound (kStateNorm), bound (kEstimationError) at time t in (t0, t1].
  double AtTime(int c, std::int64_t t) const { return tables_[c][static_cast<std::size_t>(t - t0_ - 1)]; }
  double AtTau(int c, std::int64_t tau) const {
    return tables_[c][static_cast<std::size_t>(tau - tau0_ - 1)];
  }
  double Initial(int c) const { return initial_[c]; }

 private:
  const Plan& plan_;
  std::int64_t t0_ = 0, tau0_ = 0;
  std::vector<std::vector<double>> tables_;
  std::vector<double> initial_;
};

inline std::int64_t ChunkLength(int kappa) {
  return kappa * ((kChunkSteps + kappa - 1) / kappa);
}

// Runs trials [begin, end) with Kernel: batches of groups share the tables,
// every group runs chunk by chunk through the horizon.
template <class KernelT>
void DriveRange(KernelT& kernel, const Plan& plan, std::int64_t begin, std::int64_t end,
                Sinks& sinks) {
  constexpr int kLanes = KernelT::kLanes;
  const std::int64_t groups_per_batch = std::max<std::int64_t>(1, kBatchTrials / kLanes);
  const std::int64_t chunk = ChunkLength(plan.kappa);
  std::vector<typename KernelT::Group> groups;
  for (std::int64_t b = begin; b < end; b += groups_per_batch * kLanes) {
    const std::int64_t b_end = std::min(end, b + groups_per_batch * kLanes);
    groups.clear();
    ChunkTables tables(plan);
    for (std::int64_t g = b; g < b_end; g += kLanes) {
      groups.emplace_back();
      kernel.Start(groups.back(), g, std::min<std::int64_t>(kLanes, b_end - g), tables);
    }
    for (std::int64_t t0 = 0; t0 < plan.T; t0 += chunk) {
      const std::int64_t t1 = std::min(plan.T, t0 + chunk);
      tables.Fill(t0, t1);
      for (auto& group : groups) kernel.Run(group, t0, t1, tables);
      if (sinks.steps_done != nullptr) sinks.steps_done->fetch_add((t1 - t0) * (b_end - b));
    }
    for (auto& group : groups) kernel.Finish(group);
  }
}

// Kernels (`trajectory`, may be null, receives the trajectory of trial `begin`,
// lane 0). RunGeneral always works. The lane kernels (lib/sim/detail/lane_kernel.inc): a
// fixed-size instantiation where HasFixedKernel, the run-time-sized one where
// HasRuntimeKernel (n <= 8, m <= 8); RunLanes(plan, kernels, fixed, ...) runs one of
// them from the instruction set `kernels` (lib/sim/detail/kernel_dispatch.h).
void RunGeneral(const Plan& plan, std::int64_t begin, std::int64_t end, Sinks& sinks,
                TrajectorySink* trajectory);
bool HasFixedKernel(int n, int m, int kappa);
bool HasRuntimeKernel(int n, int m);
std::string LaneKernelName(int n, int m, int kappa, bool fixed);
struct LaneKernels;
void RunLanes(const Plan& plan, const LaneKernels& kernels, bool fixed, std::int64_t begin,
              std::int64_t end, Sinks& sinks, TrajectorySink* trajectory);
using LaneRunner = void (*)(const Plan&, std::int64_t, std::int64_t, Sinks&, TrajectorySink*);
// The runners of one instruction set, in its namespace (lib/sim/detail/lanes.h): this
// translation unit's (BOUNDCHECK_SIM_ISA_NS); lib/sim/detail/kernel_dispatch.cc names
// every variant's. X(name) for each runner.
#define BC_LANE_RUNNERS(X) \
  X(RunFixed111) X(RunFixed212) X(RunFixed221) X(RunFixed313) X(RunFixed422) X(RunFixed322) \
  X(RunFixed523) X(RunRuntimeLanes)
#define BC_DECLARE_LANE_RUNNER(name) \
  void name(const Plan&, std::int64_t, std::int64_t, Sinks&, TrajectorySink*);
inline namespace BOUNDCHECK_SIM_ISA_NS {  // lib/sim/detail/lanes.h
BC_LANE_RUNNERS(BC_DECLARE_LANE_RUNNER)
}  // inline namespace BOUNDCHECK_SIM_ISA_NS

// The steps shared by the general kernel and BlockMap (explicit fma order).
struct StepContext {
  const Eigen::MatrixXd* A;
  const Eigen::MatrixXd* B;
  const Eigen::MatrixXd* L_W;
  StepLayout layout;
  double C = 0.0;
  bool student_t = false;
  double dof = 0.0;
  bool no_w = false, no_v = false;
};
// Draws W_t and V_t of step t (V only if layout.draw_v; v = 0 if no_v).
void DrawStep(const StepContext& ctx, const TrialStream& stream, std::int64_t t,
              std::uint32_t* words, double* w, double* v);
// ubar = sat_D(-g x) in place (ubar has g.rows() entries).
void SaturatedDeadbeat(const Eigen::MatrixXd& g, const double* x, double D, double* ubar);
// x_next = A x + B u + w.
void PlantStep(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const double* x,
               const double* u, const double* w, double* x_next);

}  // namespace boundcheck::sim::detail
