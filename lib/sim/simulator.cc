#include "lib/sim/simulator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <ostream>
#include <string>
#include <utility>

#include <unistd.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <fmt/format.h>

#include "lib/enum_names.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/memory_limit.h"
#include "lib/parallel.h"
#include "lib/require.h"
#include "lib/sim/detail/engine_internal.h"
#include "lib/sim/detail/kernel_dispatch.h"
#include "lib/sim/finite_check.h"
#include "lib/sim/detail/lane_dims.h"

namespace boundcheck::sim {

namespace {

constexpr auto kModeNames = MakeEnumNames<Mode>({{Mode::kAlgorithm1, "algorithm1"},
                                                 {Mode::kUncontrolled, "uncontrolled"},
                                                 {Mode::kFrozenEstimate, "frozen-estimate"}});

constexpr auto kKernelNames = MakeEnumNames<Kernel>({{Kernel::kAuto, "auto"},
                                                     {Kernel::kGeneral, "general"},
                                                     {Kernel::kFixedSize, "fixed-size"},
                                                     {Kernel::kRuntimeLanes, "runtime-lanes"}});

constexpr auto kIsaNames = MakeEnumNames<Isa>({{Isa::kAuto, "auto"}, {Isa::kV3, "v3"}, {Isa::kV4, "v4"}});

}  // namespace

const char* ToString(Mode mode) { return kModeNames.Name(mode); }
std::optional<Mode> ModeFromString(std::string_view name) { return kModeNames.Find(name); }
std::vector<std::string_view> ModeNames() { return kModeNames.Names(); }
const char* ToString(Kernel kernel) { return kKernelNames.Name(kernel); }
const char* ToString(Isa isa) { return kIsaNames.Name(isa); }
std::optional<Isa> IsaFromString(std::string_view name) { return kIsaNames.Find(name); }
Isa IsaFromOption(std::string_view text, std::string_view option) {
  const std::optional<Isa> isa = IsaFromString(text);
  if (!isa) throw InputError(fmt::format("{} is '{}', but must be auto, v3 or v4", option, text));
  return *isa;
}
std::vector<std::string_view> IsaNames() { return kIsaNames.Names(); }

std::span<const double> Result::StateNormAt(std::size_t g) const {
  return {state_norm.data() + g * static_cast<std::size_t>(count()), static_cast<std::size_t>(count())};
}
std::span<const double> Result::SubsampledNormAt(std::size_t g) const {
  return {subsampled_norm.data() + g * static_cast<std::size_t>(count()),
          static_cast<std::size_t>(count())};
}
std::span<const double> Result::EstimationErrorAt(std::size_t g) const {
  if (estimation_error.empty()) return {};
  return {estimation_error.data() + g * static_cast<std::size_t>(count()),
          static_cast<std::size_t>(count())};
}

std::vector<std::int64_t> MakeGrid(std::int64_t last, int points_per_decade,
                                   const std::vector<std::int64_t>& extra, const char* what) {
  RequireAtLeast("MakeGrid", "grid_points_per_decade", points_per_decade, 0);
  std::vector<std::int64_t> grid{0, last};
  if (points_per_decade > 0) {
    for (int k = 0;; ++k) {
      const double v = std::round(std::pow(10.0, static_cast<double>(k) / points_per_decade));
      if (v > static_cast<double>(last)) break;
      grid.push_back(static_cast<std::int64_t>(v));
    }
  }
  for (std::size_t i = 0; i < extra.size(); ++i) {
    RequireInRange("Simulate", fmt::format("{}[{}]", what, i), extra[i], 0, last);
    grid.push_back(extra[i]);
  }
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  return grid;
}

double ResultBytes(std::int64_t trials, std::size_t t_points, std::size_t tau_points,
                   bool estimation_error, std::size_t bound_curves, std::size_t control_values) {
  const double per_trial =
      8.0 * (static_cast<double>(t_points) * (estimation_error ? 2.0 : 1.0) +
             static_cast<double>(tau_points) + 1.0 + static_cast<double>(bound_curves) +
             static_cast<double>(control_values));
  return per_trial * static_cast<double>(trials);  // in floating point: no overflow
}

namespace {

// v = size copies of value. Large result arrays first get transparent huge pages
// (Linux madvise; no effect on any value): on virtual machines the first-touch
// page faults of 4 KiB pages dominate filling the ~100 MB of a 200 000-trial run.
void AssignLarge(std::vector<double>& v, std::size_t size, double value) {
  v.reserve(size);
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const std::uintptr_t b = (reinterpret_cast<std::uintptr_t>(v.data()) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t e = reinterpret_cast<std::uintptr_t>(v.data() + size) & ~(kHuge - 1);
  if (e > b) madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE);
#endif
  v.assign(size, value);
}


// Refuses (InputError, before anything is allocated) a run whose statistics would need
// more than MemoryLimitBytes() (lib/memory_limit.h): every caller of Simulate (the
// commands, the checks at any --scale, the Python module) meets the same limit as the
// command's RequireSimulationMemory (app/cli/options.h), which names the option first.
void RequireResultMemory(std::int64_t trials, std::size_t t_points, std::size_t tau_points,
                         bool estimation_error, std::size_t bound_curves,
                         std::size_t control_values) {
  const double bytes =
      ResultBytes(trials, t_points, tau_points, estimation_error, bound_curves, control_values);
  const double limit = MemoryLimitBytes();
  if (bytes <= limit) return;
  const double per_trial =
      ResultBytes(1, t_points, tau_points, estimation_error, bound_curves, control_values);
  RejectValue("Simulate", "trials", trials,
              fmt::format("at most {}: the statistics of a run keep {:.0f} bytes per trial ({} + "
                          "{} grid points), {:.3g} bytes in all, over the limit of {:.3g} bytes "
                          "(half of this machine's memory)",
                          static_cast<std::int64_t>(limit / per_trial), per_trial, t_points,
                          tau_points, bytes, limit));
}

// 1 <= kappa <= n in the words of the plant reader and the bounds: "in [1, n] = [1, 2]".
void RequireKappa(const char* who, int kappa, int n) {
  if (kappa < 1 || kappa > n) RejectValue(who, "kappa", kappa, fmt::format("in [1, n] = [1, {}]", n));
}

struct Setup {
  detail::Plan plan;
  Result result;  // metadata and sized arrays
  bool lanes = false;  // a lane kernel (else the general one)
  bool fixed = false;  // the lane kernel is a fixed-size instantiation
  const detail::LaneKernels* kernels = nullptr;  // the instruction set's (lib/sim/detail/kernel_dispatch.h)
};

// Whether Simulate runs an (n, m, kappa) plant on a lane kernel under `kernel` (kAuto:
// wherever one exists); InputError for kFixedSize or kRuntimeLanes beyond their sizes.
// The one rule behind Prepare and TrialsPerGroup.
bool UsesLaneKernel(int n, int m, int kappa, Kernel kernel) {
  switch (kernel) {
    case Kernel::kGeneral: return false;
    case Kernel::kAuto: return detail::HasFixedKernel(n, m, kappa) || detail::HasRuntimeKernel(n, m);
    case Kernel::kFixedSize:
    case Kernel::kRuntimeLanes:
      if (!detail::HasRuntimeKernel(n, m)) {
        RejectArgument("Simulate", "kernel", ToString(kernel),
                       fmt::format("general or auto for n = {}, m = {} (the lane kernels need n "
                                   "and m <= {})",
                                   n, m, detail::kLaneMaxN));
      }
      return true;
  }
  return false;
}

Setup Prepare(const Problem& problem, const Options& options) {
  Setup s;
  detail::Plan& p = s.plan;
  const int n = problem.n(), m = problem.m();
  // The laws of W and V as the kernels draw them (lib/sim/random_stream.h): a law
  // the draws do not know is refused, never simulated as another.
  const NoiseDraws draws = NoiseDrawsOf(problem, "Simulate");
  constexpr const char* kWho = "Simulate";
  RequireAtLeast(kWho, "n", n, 1);
  RequireAtLeast(kWho, "m", m, 1);
  RequireShape(kWho, "B", problem.B, n, m);
  RequireShape(kWho, "x0", problem.x0, n, 1);
  RequireShape(kWho, "Sigma_W", problem.Sigma_W, n, n);
  RequireGreater(kWho, "u_max", problem.u_max, 0.0);
  if (!(problem.C > 0.0 && problem.C < problem.u_max)) {
    RejectValue(kWho, "C", problem.C, fmt::format("in (0, u_max = {})", problem.u_max));
  }
  RequireKappa(kWho, problem.kappa, n);
  p.n = n;
  p.m = m;
  p.kappa = problem.kappa;
  p.d = n + m;
  p.P = problem.kappa * m;
  p.mode = options.mode;
  p.learning = options.mode == Mode::kAlgorithm1;
  p.controlled = options.mode != Mode::kUncontrolled;
  p.student_t = draws.student_t;
  p.dof = problem.w_dof;
  p.no_w = options.disable_disturbance;
  p.no_v = options.disable_excitation;
  p.C = problem.C;
  p.D = problem.D();
  p.A = problem.A;
  p.B = problem.B;
  p.L_W = RequireSymmetricPositiveDefinite(kWho, "Sigma_W", problem.Sigma_W);
  p.theta_star.resize(n, n + m);
  p.theta_star << problem.A, problem.B;
  p.x0 = problem.x0;
  p.seed = options.seed.value_or(problem.simulation.seed);
  p.T = options.horizon >= 0 ? options.horizon : problem.simulation.horizon;
  if (p.T < 1 || p.T >= kMaxStreamSteps) RejectValue(kWho, "horizon", p.T, "in [1, 2^56)");
  if (p.controlled) {
    Eigen::MatrixXd Ab = problem.A0, Bb = problem.B0;
    if (options.mode == Mode::kFrozenEstimate) {
      if (options.frozen_A) Ab = *options.frozen_A;
      if (options.frozen_B) Bb = *options.frozen_B;
    }
    RequireShape(kWho, options.mode == Mode::kFrozenEstimate ? "frozen_A" : "A0", Ab, n, n);
    RequireShape(kWho, options.mode == Mode::kFrozenEstimate ? "frozen_B" : "B0", Bb, n, m);
    p.A_first = Ab;
    p.B_first = Bb;
    p.g_fixed = DeadbeatGain(Ab, Bb, p.kappa);
  } else {
    p.g_fixed = Eigen::MatrixXd::Zero(p.P, n);
  }
  p.t_grid = MakeGrid(p.T, options.grid_points_per_decade, options.times, "times");
  if (options.subsampled_norm) {
    p.tau_grid = MakeGrid(p.T / p.kappa, options.grid_points_per_decade, options.block_times,
                          "block_times");
  }
  for (std::size_t i = 0; i < options.control_times.size(); ++i) {
    const std::int64_t t = options.control_times[i];
    if (t < 0 || t >= p.T || (i > 0 && t <= options.control_times[i - 1])) {
      RejectValue(kWho, fmt::format("control_times[{}]", i), t,
                  fmt::format("in [0, T) = [0, {}) and above the time before it", p.T));
    }
  }
  p.control_times = options.control_times;
  p.estimation_error = options.estimation_error;
  p.curves = &options.bounds;
  for (std::size_t c = 0; c < options.bounds.size(); ++c) {
    const BoundCurve& curve = options.bounds[c];
    BOUNDCHECK_ASSERT(curve.evaluate, "a bound curve of Simulate has an evaluate function");
    switch (curve.quantity) {
      case BoundQuantity::kStateNorm: p.state_curves.push_back(static_cast<int>(c)); break;
      case BoundQuantity::kSubsampledStateNorm: p.tau_curves.push_back(static_cast<int>(c)); break;
      case BoundQuantity::kEstimationError: p.theta_curves.push_back(static_cast<int>(c)); break;
    }
  }
  p.need_gram = p.learning || p.estimation_error || !p.theta_curves.empty();
  p.need_noise_corr = !p.theta_curves.empty();
  p.layout = StepLayout::For(n, m, p.controlled);

  const std::int64_t trials = options.trials >= 0 ? options.trials : problem.simulation.trials;
  RequireAtLeast(kWho, "trials", trials, 1);
  const std::int64_t to = options.trials_to >= 0 ? options.trials_to : trials;
  if (options.trials_from < 0 || options.trials_from >= to || to > trials) {
    RejectArgument(kWho, "[trials_from, trials_to)",
                   fmt::format("[{}, {})", options.trials_from, to),
                   fmt::format("a nonempty range inside [0, trials) = [0, {})", trials));
  }
  s.lanes = UsesLaneKernel(n, m, p.kappa, options.kernel);
  s.fixed = s.lanes && options.kernel != Kernel::kRuntimeLanes && detail::HasFixedKernel(n, m, p.kappa);

  Result& r = s.result;
  r.problem_name = problem.name;
  r.mode = options.mode;
  r.n = n;
  r.m = m;
  r.kappa = p.kappa;
  r.seed = p.seed;
  r.trials = trials;
  r.trials_from = options.trials_from;
  r.trials_to = to;
  r.horizon = p.T;
  r.outside_assumption_1 = !Describe(problem.w_law).sub_gaussian;  // assump:disturbance
  r.disturbance_law = ToString(problem.w_law);
  r.t_grid = p.t_grid;
  r.tau_grid = p.tau_grid;
  const std::size_t count = static_cast<std::size_t>(to - options.trials_from);
  const std::size_t control_values = p.control_times.size() * static_cast<std::size_t>(m);
  RequireResultMemory(static_cast<std::int64_t>(count), p.t_grid.size(), p.tau_grid.size(),
                      p.estimation_error, options.bounds.size(), control_values);
  if (options.array_limit > 0) {
    const std::size_t widest = std::max({p.t_grid.size(), p.tau_grid.size(), control_values, std::size_t{1}});
    const double values = static_cast<double>(count) * static_cast<double>(widest);
    if (values > static_cast<double>(options.array_limit)) {
      throw InputError(fmt::format(
          "Simulate: trials [{}, {}) x {} grid points are {:.0f} values in one array, over the {} "
          "{}",
          options.trials_from, to, widest, values, options.array_limit, options.array_limit_reason));
    }
  }
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  AssignLarge(r.state_norm, p.t_grid.size() * count, kNaN);
  AssignLarge(r.subsampled_norm, p.tau_grid.size() * count, kNaN);
  if (p.estimation_error) AssignLarge(r.estimation_error, p.t_grid.size() * count, kNaN);
  r.max_control_norm.assign(count, 0.0);
  r.control_times = p.control_times;
  AssignLarge(r.control, control_values * count, kNaN);
  for (const BoundCurve& curve : options.bounds) {
    ViolationRecord v;
    v.name = curve.name;
    v.quantity = curve.quantity;
    v.start = curve.start;
    v.first_violation.assign(count, -1);
    r.violations.push_back(std::move(v));
  }
  r.kernel = s.lanes ? detail::LaneKernelName(n, m, p.kappa, s.fixed) : "general";
  s.kernels = &detail::ChooseLaneKernels(options.isa);
  r.isa = s.lanes ? detail::IsaName(*s.kernels) : detail::BuiltIsaNames().front();
  return s;
}

detail::Sinks MakeSinks(Result& r, std::atomic<std::int64_t>* steps, std::atomic<std::int64_t>* fallbacks) {
  detail::Sinks k;
  k.from = r.trials_from;
  k.count = r.count();
  k.state_norm = r.state_norm.data();
  k.subsampled_norm = r.subsampled_norm.data();
  k.estimation_error = r.estimation_error.empty() ? nullptr : r.estimation_error.data();
  k.max_control = r.max_control_norm.data();
  k.control = r.control.empty() ? nullptr : r.control.data();
  for (ViolationRecord& v : r.violations) k.first_violation.push_back(v.first_violation.data());
  k.steps_done = steps;
  k.fallbacks = fallbacks;
  return k;
}

void RunRange(const Setup& s, std::int64_t begin, std::int64_t end, detail::Sinks& sinks,
              TrajectorySink* trajectory) {
  if (s.lanes) {
    detail::RunLanes(s.plan, *s.kernels, s.fixed, begin, end, sinks, trajectory);
  } else {
    detail::RunGeneral(s.plan, begin, end, sinks, trajectory);
  }
}

void Finalize(Result& r) {
  for (ViolationRecord& v : r.violations) {
    v.violating_trials.clear();
    for (std::size_t i = 0; i < v.first_violation.size(); ++i) {
      if (v.first_violation[i] >= 0) v.violating_trials.push_back(r.trials_from + static_cast<std::int64_t>(i));
    }
  }
}

}  // namespace

// Trial groups per chunk between two looks at the stop flag (progress runs only).
constexpr std::int64_t kStopCheckGroups = 4;
// The longest time between two calls of the progress callback.
constexpr std::chrono::milliseconds kProgressPeriod{100};

Result Simulate(const Problem& problem, const Options& options) {
  Setup s = Prepare(problem, options);
  Result& r = s.result;
  RequireThreadCount("Simulate: threads", options.threads);
  int threads = ResolveThreads(options.threads);
  const int lanes = s.lanes ? detail::kFixedLanes : 1;
  const std::int64_t count = r.count();
  const std::int64_t groups = (count + lanes - 1) / lanes;
  threads = static_cast<int>(std::min<std::int64_t>(threads, groups));
  r.threads = threads;
  std::atomic<std::int64_t> steps{0}, fallbacks{0};
  detail::Sinks sinks = MakeSinks(r, &steps, &fallbacks);
  // Set when the progress callback throws (e.g. the Python module on Ctrl-C): the
  // workers stop at their next chunk and Simulate rethrows the callback's exception.
  std::atomic<bool> stop{false};
  const auto start = std::chrono::steady_clock::now();
  // ParallelFor's static partition of the trial groups (lib/parallel.h): thread k of K
  // runs groups [k G/K, (k+1) G/K). With a progress callback, in chunks of whole trial
  // groups (results depend on the trial index only, not on how the range is cut), so
  // that a stop is prompt.
  const auto run_groups = [&](std::int64_t g0, std::int64_t g1) {
    const std::int64_t b = r.trials_from + g0 * lanes;
    const std::int64_t e = std::min(r.trials_to, r.trials_from + g1 * lanes);
    const std::int64_t chunk = options.progress ? kStopCheckGroups * lanes : e - b;
    for (std::int64_t c = b; c < e && !stop.load(); c += chunk) {
      RunRange(s, c, std::min(e, c + chunk), sinks, nullptr);
    }
  };
  if (options.progress) {
    // Every range on a worker; this thread reports each time one ends and every
    // kProgressPeriod (a plain sleep idled ~0.05 s at the end of every run).
    const double total = static_cast<double>(count) * static_cast<double>(s.plan.T);
    bool reported = false;
    const auto report = [&](double fraction) {
      reported = true;
      try {
        options.progress(fraction);
      } catch (...) {
        stop.store(true);
        throw;
      }
    };
    ParallelForWithPoll(
        groups, threads, run_groups,
        [&] { report(std::min(1.0, static_cast<double>(steps.load()) / total)); },
        kProgressPeriod);
    // A run that ended before the first look still reports once (its end).
    if (!reported) report(1.0);
  } else {
    ParallelFor(groups, threads, run_groups);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.seconds = seconds;
  r.steps_per_second = seconds > 0.0 ? static_cast<double>(count) * static_cast<double>(s.plan.T) / seconds : 0.0;
  r.fallback_solves = fallbacks.load();
  Finalize(r);
  RequireFinite(r);  // lib/sim/finite_check.h: a NaN run is a failure, never a result
  // Moved, not copied: r names a member of s, and a copy of the ~100 MB of a
  // 200 000-trial run (fresh pages, first-touch faults) cost ~10% of such a run.
  return std::move(r);
}

Result ReplayTrial(const Problem& problem, const Options& options, std::int64_t trial,
                   TrajectorySink* sink) {
  Options o = options;
  o.trials_from = trial;
  o.trials_to = trial + 1;
  o.progress = nullptr;
  RequireAtLeast("ReplayTrial", "trial", trial, 0);
  Setup s = Prepare(problem, o);
  Result& r = s.result;
  std::atomic<std::int64_t> steps{0}, fallbacks{0};
  detail::Sinks sinks = MakeSinks(r, &steps, &fallbacks);
  const auto start = std::chrono::steady_clock::now();
  RunRange(s, trial, trial + 1, sinks, sink);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.steps_per_second = r.seconds > 0.0 ? static_cast<double>(s.plan.T) / r.seconds : 0.0;
  r.fallback_solves = fallbacks.load();
  Finalize(r);
  return std::move(r);
}

int TrialsPerGroup(const Problem& problem, const Options& options) {
  return UsesLaneKernel(problem.n(), problem.m(), problem.kappa, options.kernel) ? detail::kFixedLanes : 1;
}

Result MergeShards(const std::vector<Result>& shards) {
  RequireAtLeast("MergeShards", "the number of shards", static_cast<std::int64_t>(shards.size()), 1);
  std::vector<const Result*> order;
  for (const Result& r : shards) order.push_back(&r);
  std::sort(order.begin(), order.end(), [](const Result* a, const Result* b) { return a->trials_from < b->trials_from; });
  const Result& f = *order.front();
  for (std::size_t k = 1; k < order.size(); ++k) {
    const Result& r = *order[k];
    if (r.trials_from != order[k - 1]->trials_to) {
      RejectArgument("MergeShards",
                     fmt::format("the shard after [{}, {})", order[k - 1]->trials_from,
                                 order[k - 1]->trials_to),
                     fmt::format("[{}, {})", r.trials_from, r.trials_to),
                     fmt::format("one that starts at {}", order[k - 1]->trials_to));
    }
    if (r.t_grid != f.t_grid || r.tau_grid != f.tau_grid || r.control_times != f.control_times ||
        r.seed != f.seed || r.horizon != f.horizon ||
        r.mode != f.mode || r.violations.size() != f.violations.size() ||
        r.estimation_error.empty() != f.estimation_error.empty()) {
      RejectArguments("MergeShards",
                      "shards come from different runs (grid, seed, horizon, mode or bounds differ)");
    }
  }
  Result out = f;
  out.trials_to = order.back()->trials_to;
  const std::size_t count = static_cast<std::size_t>(out.count());
  auto merge = [&](auto member, std::size_t rows) {
    std::vector<double> v(rows * count);
    for (const Result* r : order) {
      const std::vector<double>& src = r->*member;
      if (src.empty()) return std::vector<double>();
      const std::size_t c = static_cast<std::size_t>(r->count());
      const std::size_t off = static_cast<std::size_t>(r->trials_from - out.trials_from);
      for (std::size_t g = 0; g < rows; ++g) std::copy_n(src.data() + g * c, c, v.data() + g * count + off);
    }
    return v;
  };
  out.state_norm = merge(&Result::state_norm, out.t_grid.size());
  out.subsampled_norm = merge(&Result::subsampled_norm, out.tau_grid.size());
  out.estimation_error = merge(&Result::estimation_error, out.t_grid.size());
  out.max_control_norm = merge(&Result::max_control_norm, 1);
  out.control = merge(&Result::control, out.control_times.size() * static_cast<std::size_t>(out.m));
  out.seconds = 0.0;
  out.fallback_solves = 0;
  for (std::size_t c = 0; c < out.violations.size(); ++c) {
    out.violations[c].first_violation.clear();
    for (const Result* r : order) {
      const auto& fv = r->violations[c].first_violation;
      out.violations[c].first_violation.insert(out.violations[c].first_violation.end(), fv.begin(), fv.end());
    }
  }
  for (const Result* r : order) {
    out.seconds += r->seconds;
    out.fallback_solves += r->fallback_solves;
    if (r->isa != out.isa) out.isa = "mixed";  // shards run on different instruction sets
  }
  out.steps_per_second = out.seconds > 0.0 ? static_cast<double>(count) * static_cast<double>(out.horizon) / out.seconds : 0.0;
  Finalize(out);
  return out;
}

namespace detail {

void RejectNaNBound(const BoundCurve& c, std::int64_t s) {
  RejectArgument("Simulate",
                 fmt::format("bound curve '{}' at {} = {}", c.name,
                             c.quantity == BoundQuantity::kSubsampledStateNorm ? "tau" : "t", s),
                 "nan", "a number");
}

}  // namespace detail

// ---- BlockMap ----
BlockMap::BlockMap(const Problem& problem, const Eigen::Ref<const Eigen::MatrixXd>& A_bar,
                   const Eigen::Ref<const Eigen::MatrixXd>& B_bar, std::uint64_t seed,
                   bool disable_disturbance, bool disable_excitation)
    : A_(problem.A), B_(problem.B), kappa_(problem.kappa), D_(problem.D()), C_(problem.C),
      dof_(problem.w_dof), student_t_(NoiseDrawsOf(problem, "BlockMap").student_t), seed_(seed),
      no_w_(disable_disturbance), no_v_(disable_excitation) {
  const int n = problem.n(), m = problem.m();
  RequireShape("BlockMap", "A_bar", A_bar, n, n);
  RequireShape("BlockMap", "B_bar", B_bar, n, m);
  RequireKappa("BlockMap", kappa_, n);
  L_W_ = RequireSymmetricPositiveDefinite("BlockMap", "Sigma_W", problem.Sigma_W);
  gain_ = DeadbeatGain(A_bar, B_bar, kappa_);
}

Eigen::VectorXd BlockMap::Next(const Eigen::Ref<const Eigen::VectorXd>& x, std::int64_t trial,
                               std::int64_t tau) const {
  const int n = static_cast<int>(A_.rows()), m = static_cast<int>(B_.cols());
  detail::StepContext ctx;
  ctx.A = &A_;
  ctx.B = &B_;
  ctx.L_W = &L_W_;
  ctx.layout = StepLayout::For(n, m, true);
  ctx.C = C_;
  ctx.student_t = student_t_;
  ctx.dof = dof_;
  ctx.no_w = no_w_;
  ctx.no_v = no_v_;
  const TrialStream stream(seed_, trial);
  std::vector<double> cur(x.data(), x.data() + n), next(n), w(n), v(m), u(m), ubar(kappa_ * m);
  std::vector<std::uint32_t> words(4 * static_cast<std::size_t>(ctx.layout.blocks));
  detail::SaturatedDeadbeat(gain_, cur.data(), D_, ubar.data());
  for (int k = 0; k < kappa_; ++k) {
    const std::int64_t t = kappa_ * tau + k;
    detail::DrawStep(ctx, stream, t, words.data(), w.data(), v.data());
    const double* ce = ubar.data() + static_cast<std::ptrdiff_t>(kappa_ - 1 - k) * m;
    for (int i = 0; i < m; ++i) u[i] = ce[i] + v[i];
    detail::PlantStep(A_, B_, cur.data(), u.data(), w.data(), next.data());
    std::swap(cur, next);
  }
  return Eigen::Map<const Eigen::VectorXd>(cur.data(), n);
}

Eigen::VectorXd SimulateBlock(const Problem& problem, const Eigen::Ref<const Eigen::VectorXd>& x,
                              const Eigen::Ref<const Eigen::MatrixXd>& A_bar,
                              const Eigen::Ref<const Eigen::MatrixXd>& B_bar, std::uint64_t seed,
                              std::int64_t trial, std::int64_t tau) {
  return BlockMap(problem, A_bar, B_bar, seed).Next(x, trial, tau);
}

// ---- CSV ----
CsvTrajectoryWriter::CsvTrajectoryWriter(std::ostream& out, int n, int m) : out_(out), n_(n), m_(m) {
  out_ << "t";
  for (int i = 1; i <= n; ++i) out_ << ",x" << i;
  for (int i = 1; i <= m; ++i) out_ << ",u" << i;
  for (int i = 1; i <= n; ++i) out_ << ",w" << i;
  for (int i = 1; i <= m; ++i) out_ << ",v" << i;
  out_ << ",norm_x\n";
}

void CsvTrajectoryWriter::OnStep(const StepRecord& s) {
  std::string line = fmt::format("{}", s.t);
  for (int i = 0; i < n_; ++i) line += fmt::format(",{:.17g}", s.x(i));
  for (int i = 0; i < m_; ++i) line += fmt::format(",{:.17g}", s.u(i));
  for (int i = 0; i < n_; ++i) line += fmt::format(",{:.17g}", s.w(i));
  for (int i = 0; i < m_; ++i) line += s.v.size() ? fmt::format(",{:.17g}", s.v(i)) : std::string(",");
  line += fmt::format(",{:.17g}\n", s.x.norm());
  out_ << line;
  last_ = s.x_next;
  last_t_ = s.t + 1;
}

void CsvTrajectoryWriter::Finish() {
  if (last_.size() == 0) return;
  std::string line = fmt::format("{}", last_t_);
  for (int i = 0; i < n_; ++i) line += fmt::format(",{:.17g}", last_(i));
  line += std::string(static_cast<std::size_t>(2 * m_ + n_), ',');
  line += fmt::format(",{:.17g}\n", last_.norm());
  out_ << line;
}

}  // namespace boundcheck::sim
