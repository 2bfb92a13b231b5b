// Throughput of the Monte Carlo engine (lib/sim) in plant steps per second,
// for the paper's plant 1 (n = 2, m = 1, kappa = 2) and a larger case (n = 4,
// m = 2, kappa = 2): fixed-size lane kernel on 1 and 2 threads, the general
// dynamic kernel, a straightforward one-trial-at-a-time reference loop written
// here with plain dynamic Eigen, and random-number generation alone. The
// machine is shared, so the figures to read are the RATIOS measured in one run;
// each timing is the best of 3 runs and is also given per CPU-second of the
// process (less sensitive to other load than wall time, but not immune to it).
// `bench_sim 0.25` runs everything 4x shorter; `bench_sim 1 short` only the
// short-horizon part; `bench_sim 1 native` only the native-speed part (run-time
// dispatch against an independent 8-lane kernel built -march=native and against a
// -DBOUNDCHECK_NATIVE=ON build named by BOUNDCHECK_NATIVE_BINARY; NativeSpeed below).
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <span>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench/independent/plant1_lanes8.h"
#include "lib/linalg.h"
#include "tests/support/example_plants.h"
#include "lib/sim/detail/lanes.h"
#include "lib/sim/philox.h"
#include "lib/quantile.h"
#include "lib/sim/random_stream.h"
#include "lib/sim/simulator.h"
#include "lib/sim/variates.h"
#include "lib/sim/detail/variates_lanes.h"

using namespace boundcheck;
using namespace boundcheck::sim;

namespace {

struct Timing {
  double wall = 0.0, cpu = 0.0;
};

double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Best (smallest) wall and CPU time of `reps` runs: other engineers' jobs only
// ever slow a run down.
constexpr int kReps = 3;
Timing Time(const std::function<void()>& f, int reps = kReps) {
  Timing best{1e300, 1e300};
  for (int r = 0; r < reps; ++r) {
    const double c0 = CpuSeconds();
    const auto w0 = std::chrono::steady_clock::now();
    f();
    best.wall = std::min(best.wall, std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
    best.cpu = std::min(best.cpu, CpuSeconds() - c0);
  }
  return best;
}

struct Row {
  std::string what;
  double steps;
  Timing t;
  int reps = kReps;
  double wall_rate() const { return steps / t.wall; }
  double cpu_rate() const { return steps / t.cpu; }
};

void Print(const Row& r) {
  std::printf("  %-44s %10.3g steps/s wall   %10.3g steps/cpu-s   (best of %d: %.2f s)\n", r.what.c_str(),
              r.wall_rate(), r.cpu_rate(), r.reps, r.t.wall);
}

// Statistics on: |X_t| and ||thetahat - theta*|| on the grid, plus one curve
// of each kind checked every step (loose, as the paper's bounds are).
Options EngineOptions(std::int64_t trials, std::int64_t horizon, int threads, Kernel kernel) {
  Options o;
  o.trials = trials;
  o.horizon = horizon;
  o.threads = threads;
  o.kernel = kernel;
  o.estimation_error = true;
  o.bounds = {BoundCurve::Constant("x", BoundQuantity::kStateNorm, 0, 1e3),
              BoundCurve::Constant("xbar", BoundQuantity::kSubsampledStateNorm, 0, 1e3),
              BoundCurve::FromFunction("theta", BoundQuantity::kEstimationError, 100,
                                       [](std::int64_t t) { return 1e3 / std::sqrt(double(t)); })};
  return o;
}

Row Engine(const Problem& p, const std::string& what, std::int64_t trials, std::int64_t horizon,
           int threads, Kernel kernel) {
  const Options o = EngineOptions(trials, horizon, threads, kernel);
  Result r;
  const Timing t = Time([&] { r = Simulate(p, o); });
  volatile double sink = Quantile(r.StateNormAt(r.t_grid.size() - 1), 0.5);
  (void)sink;
  return {what + " [" + r.kernel + ", " + std::to_string(r.threads) + "T]",
          double(trials) * double(horizon), t};
}

// The straightforward loop: one trial at a time, dynamic Eigen, the same random
// stream, OLS by LDLT (pseudo-inverse while t < d), gain by linalg's SVD.
Row Reference(const Problem& p, std::int64_t trials, std::int64_t horizon) {
  const int n = p.n(), m = p.m(), d = n + m, kappa = p.kappa;
  const StepLayout layout = StepLayout::For(n, m, true);
  const Eigen::MatrixXd L = p.Sigma_W.llt().matrixL();
  const std::vector<std::int64_t> grid = MakeGrid(horizon, 10, {}, "times");
  std::vector<double> stats(grid.size() * trials);
  const Timing t = Time([&] {
    for (std::int64_t i = 0; i < trials; ++i) {
      const TrialStream stream(p.simulation.seed, i);
      Eigen::VectorXd x = p.x0, z(d), w(n), v(m), u(m), zn(n);
      Eigen::MatrixXd G = Eigen::MatrixXd::Zero(d, d), S = Eigen::MatrixXd::Zero(n, d), g;
      Eigen::VectorXd ubar;
      std::vector<std::uint32_t> words(4 * layout.blocks);
      std::size_t gi = 1;
      stats[i] = x.norm();
      for (std::int64_t s = 0; s < horizon; ++s) {
        if (s % kappa == 0) {
          if (s == 0) {
            g = DeadbeatGain(p.A0, p.B0, kappa);
          } else {
            const Eigen::MatrixXd theta = s >= d ? Eigen::MatrixXd(G.ldlt().solve(S.transpose()).transpose())
                                                 : Eigen::MatrixXd(S * PseudoInverse(G));
            g = DeadbeatGain(theta.leftCols(n), theta.rightCols(m), kappa);
          }
          ubar = Sat(-g * x, p.D());
        }
        stream.MainWords(s, layout.blocks, words.data());
        StandardNormalsFromWords(words.data(), n, zn.data());
        w = L * zn;
        ExcitationFromWords(words.data(), layout, p.C, v.data());
        u = ubar.segment((kappa - 1 - s % kappa) * m, m) + v;
        z << x, u;
        x = p.A * x + p.B * u + w;
        G += z * z.transpose();
        S += x * z.transpose();
        if (gi < grid.size() && grid[gi] == s + 1) stats[gi++ * trials + i] = x.norm();
      }
    }
  });
  return {"reference loop (dynamic Eigen, 1 trial at a time)", double(trials) * double(horizon), t};
}

// Random numbers alone, as the fixed kernel draws them (16 trials per pack:
// packed Philox, Box-Muller, V; lib/sim/detail/variates_lanes.h).
template <int kPairs, int kM>
Row RngOnly(std::int64_t trials, std::int64_t horizon) {
  using namespace boundcheck::sim::detail;
  constexpr int L = kPackLanes;
  constexpr int kWords = 3 * kPairs + kM;
  constexpr int kBlocks = (kWords + 3) / 4;
  double acc = 0.0;
  const Timing t = Time([&] {
    for (std::int64_t g = 0; g < trials; g += L) {
      alignas(64) std::uint64_t lo[L], hi[L];
      for (int l = 0; l < L; ++l) lo[l] = static_cast<std::uint64_t>(g + l), hi[l] = 0;
      const PackPhilox philox(1, 0, lo, hi);
      Pd sum = Zero();
      for (std::int64_t s = 0; s < horizon; ++s) {
        Pu words[4 * kBlocks];
        for (int j = 0; j < kBlocks; ++j) {
          philox.Block(CounterWord0(s), CounterWord1(s, static_cast<std::uint32_t>(j)), &words[4 * j]);
        }
        for (int q = 0; q < kPairs; ++q) {
          Pd z0, z1;
          PackBoxMuller(words[3 * q], words[3 * q + 1], words[3 * q + 2], &z0, &z1);
          sum = sum + z0 + z1;
        }
        if constexpr (kM == 1) {
          sum = sum + PackExcitationM1(words[3 * kPairs], 0.4);
        } else {
          Pd v0, v1;
          PackExcitationM2(words[3 * kPairs], words[3 * kPairs + 1], 0.4, &v0, &v1);
          sum = sum + v0 + v1;
        }
      }
      for (int l = 0; l < L; ++l) acc += Lanes(sum)[l];
    }
  });
  volatile double keep = acc;
  (void)keep;
  return {"random numbers only (Philox + Box-Muller + V)", double(trials) * double(horizon), t};
}

// The machine's available parallelism in the same run: a trivially parallel
// loop on 1 and 2 threads, wall-time ratio. `fp` = false: a latency-bound spin
// (a dependent add through memory); true: FP-throughput-bound (8 independent
// chains of 512-bit FMAs, like the kernel). If the two vCPUs share one core's
// FP units (SMT) or another job runs, the FP loop shows it: 2.0x means two free
// cores for the kernel, ~1.3x a shared core.
double ParallelCapacity(bool fp) {
  using namespace boundcheck::sim::detail;
  auto run = [fp](int threads) {
    return Time([&] {
      std::vector<std::thread> pool;
      for (int k = 0; k < threads; ++k) {
        pool.emplace_back([fp] {
          if (fp) {
            Pd a[4] = {Splat(1.0), Splat(1.1), Splat(1.2), Splat(1.3)};
            const Pd m = Splat(0.999999999), c = Splat(1e-9);
            for (long j = 0; j < 50000000; ++j) {
              for (Pd& x : a) x = Fma(x, m, c);
            }
            volatile double keep = Lanes(a[0])[0] + Lanes(a[3])[15];
            (void)keep;
          } else {
            volatile double x = 0.0;
            for (long j = 0; j < 100000000; ++j) x = x + 1.0;
          }
        });
      }
      for (auto& t : pool) t.join();
    }).wall;
  };
  const double one = run(1), two = run(2);
  return 2.0 * one / two;
}

// The 1- and 2-thread engine runs alternate (1T, 2T, 1T, 2T, ...), so that load from
// other jobs on this shared machine hits both alike; each row keeps its best run.
constexpr int kPairReps = 5;
struct ThreadPair {
  Row one, two;
  double ratio_min = 0.0, ratio_max = 0.0;  // 2T/1T wall rate within each back-to-back pair
};
ThreadPair EngineOneAndTwoThreads(const Problem& p, std::int64_t trials, std::int64_t horizon) {
  ThreadPair out;
  std::string name[2];
  Timing best[2] = {{1e300, 1e300}, {1e300, 1e300}};
  out.ratio_min = 1e300;
  for (int r = 0; r < kPairReps; ++r) {
    double wall[2];
    for (int k = 0; k < 2; ++k) {
      const Options o = EngineOptions(trials, horizon, k + 1, Kernel::kAuto);
      Result res;
      const Timing t = Time([&] { res = Simulate(p, o); }, 1);
      volatile double sink = Quantile(res.StateNormAt(res.t_grid.size() - 1), 0.5);
      (void)sink;
      name[k] = "engine [" + res.kernel + ", " + std::to_string(res.threads) + "T]";
      best[k].wall = std::min(best[k].wall, t.wall);
      best[k].cpu = std::min(best[k].cpu, t.cpu);
      wall[k] = t.wall;
    }
    out.ratio_min = std::min(out.ratio_min, wall[0] / wall[1]);
    out.ratio_max = std::max(out.ratio_max, wall[0] / wall[1]);
  }
  const double steps = double(trials) * double(horizon);
  out.one = {name[0], steps, best[0], kPairReps};
  out.two = {name[1], steps, best[1], kPairReps};
  return out;
}

void Case(const char* title, const Problem& p, std::int64_t trials, std::int64_t horizon,
          std::int64_t slow_trials, std::int64_t slow_horizon, bool plant1) {
  std::printf("\n%s: n = %d, m = %d, kappa = %d\n", title, p.n(), p.m(), p.kappa);
  const Row rng = plant1 ? RngOnly<1, 1>(trials, horizon) : RngOnly<2, 2>(trials, horizon);
  const ThreadPair pair = EngineOneAndTwoThreads(p, trials, horizon);
  const Row& f1 = pair.one;
  const Row& f2 = pair.two;
  const Row gen = Engine(p, "engine", slow_trials, slow_horizon, 1, Kernel::kGeneral);
  const Row ref = Reference(p, slow_trials, slow_horizon);
  for (const Row* r : {&rng, &f1, &f2, &gen, &ref}) Print(*r);
  std::printf("  ratios (same run):\n");
  std::printf("    fixed 1T / reference          %8.1fx (wall)  %8.1fx (cpu)\n",
              f1.wall_rate() / ref.wall_rate(), f1.cpu_rate() / ref.cpu_rate());
  std::printf("    fixed 1T / general 1T         %8.1fx (wall)  %8.1fx (cpu)\n",
              f1.wall_rate() / gen.wall_rate(), f1.cpu_rate() / gen.cpu_rate());
  const double fp_capacity = ParallelCapacity(true);
  std::printf("    fixed 2T / fixed 1T           %8.2fx (wall); FP-throughput loop now: %.2fx\n",
              f2.wall_rate() / f1.wall_rate(), fp_capacity);
  std::printf("    steps per CPU-second, 2T / 1T %8.2f  (parallel efficiency per thread)\n",
              f2.cpu_rate() / f1.cpu_rate());
  std::printf("    2T / 1T of each of the %d back-to-back pairs: %.2fx to %.2fx\n", kPairReps,
              pair.ratio_min, pair.ratio_max);
  std::printf("  target >= 1.8x from 1 to 2 threads: %.2fx (%s)\n", f2.wall_rate() / f1.wall_rate(),
              f2.wall_rate() / f1.wall_rate() >= 1.8 ? "met" : "NOT met");
  std::printf("    share of RNG in a fixed step  %8.0f%%  (cpu)\n", 100.0 * f1.cpu_rate() / rng.cpu_rate());
  if (plant1) {
    std::printf("  target >= 1e8 plant steps/s per core: %.3g steps/cpu-s on 1 thread, %.3g on 2 (%s)\n",
                f1.cpu_rate(), f2.cpu_rate(), f1.cpu_rate() >= 1e8 ? "met" : "NOT met");
  }
}

// The cost model of one plant step (docs/simulator.md, "Cost model"), with the
// bench's statistics (one estimation-error curve: the E sums are on).
struct StepCost {
  double fma = 0.0;      // multiply-adds per step (block-start work divided by kappa)
  double divsqrt = 0.0;  // divisions and square roots per step outside the variates
  int philox = 0;        // Philox4x32-10 blocks per step
  int pairs = 0;         // Box-Muller pairs per step (W, and V for m >= 3)
};
StepCost ModelCost(int n, int m, int kappa) {
  const int d = n + m, P = kappa * m;
  StepCost c;
  const int v_words = m == 1 ? 1 : m == 2 ? 2 : 3 * ((m + 1) / 2) + 1;
  c.philox = (3 * ((n + 1) / 2) + v_words + 3) / 4;
  c.pairs = (n + 1) / 2 + (m >= 3 ? (m + 1) / 2 : 0);
  // W = L z, the plant step, |U|^2, the Gram sums G, S, E, |X|^2.
  const double step = n * (n + 1) / 2.0 + n * (n + m) + m + d * (d + 1) / 2.0 + 2.0 * n * d + n;
  // Block start: ubar = -g X; the estimate (adjugate for d <= 3, else LDL^T, L^{-1} and
  // the solve); the gain (R, A^kappa, then the 2x2 adjugate or Gram-Schmidt and T^{-1}).
  double block = P * n;
  double block_div = 1.0;  // the saturation's D / |ubar| (when saturated)
  if (d <= 3) {
    block += 3.0 * d * d + n * d * d;
    block_div += 1;
  } else {
    block += d * d * d / 3.0 + n * d * d;
    block_div += d;
  }
  block += (kappa - 1) * (n * m * n + n * n * n);
  if (n == P && n <= 2) {
    block += 3.0 * n * n;
    block_div += 1;
  } else {
    block += n * n * P + n * n * n / 6.0 + n * n * n / 2.0 + P * n * n;
    block_div += 2.0 * n;
  }
  c.fma = step + block / kappa;
  c.divsqrt = block_div / kappa;
  return c;
}

void PrintCost(int n, int m, int kappa, const Row& r) {
  const StepCost c = ModelCost(n, m, kappa);
  std::printf("    model per step: %.0f fma + %.1f div/sqrt + %d Philox blocks + %d Box-Muller pairs;"
              " achieved %.2g fma/cpu-s\n",
              c.fma, c.divsqrt, c.philox, c.pairs, c.fma * r.cpu_rate());
}

// Lanes for every size (issue targets): one thread, the engine options above, each
// size against plant 1 in the same run.
void EverySize(double scale) {
  const auto S = [&](double v) { return static_cast<std::int64_t>(std::max(16.0, v * scale)); };
  std::printf("\nlane kernels for every size (1 thread, steps/cpu-s; ratios to plant 1 in this run):\n");
  const Row plant1 = Engine(Plant1Problem(), "plant 1 (2,1,2)", S(2048), S(20000), 1, Kernel::kAuto);
  Print(plant1);
  PrintCost(2, 1, 2, plant1);
  struct Target {
    int n, m, kappa;
    double target;  // minimum ratio to plant 1 (0: none)
  };
  // The targets of the issue, then sizes without a fixed-size instantiation (each with
  // kappa m >= n: R_kappa of full row rank, so the certified fast gain applies).
  for (const Target& c : {Target{3, 2, 2, 0.25}, Target{5, 2, 3, 0.1}, Target{3, 3, 1, 0.0},
                          Target{4, 1, 4, 0.0}, Target{6, 3, 2, 0.0}, Target{8, 2, 4, 0.0}}) {
    const Problem p = SizedProblem(c.n, c.m, c.kappa);
    const Row r = Engine(p, fmt::format("{}x{} kappa={}", c.n, c.m, c.kappa), S(1024), S(10000), 1,
                         Kernel::kAuto);
    Print(r);
    PrintCost(c.n, c.m, c.kappa, r);
    const double ratio = r.cpu_rate() / plant1.cpu_rate();
    if (c.target > 0.0) {
      std::printf("    target >= %.2fx plant 1: %.3fx (%s)\n", c.target, ratio,
                  ratio >= c.target ? "met" : "NOT met");
    } else {
      std::printf("    %.3fx plant 1\n", ratio);
    }
  }
  std::printf("  the same source with run-time sizes where a fixed-size instantiation exists:\n");
  for (const Problem& p : {Plant1Problem(), LargerProblem(), SizedProblem(3, 2, 2)}) {
    const Row fixed = Engine(p, "fixed-size", S(1024), S(20000), 1, Kernel::kFixedSize);
    const Row runtime = Engine(p, "run-time sizes", S(1024), S(20000), 1, Kernel::kRuntimeLanes);
    Print(fixed);
    Print(runtime);
    std::printf("    fixed-size / run-time-sized: %.2fx\n", fixed.cpu_rate() / runtime.cpu_rate());
  }
}

// CPU seconds (user + system) of the children this process has waited for.
double ChildCpuSeconds() {
  rusage ru;
  getrusage(RUSAGE_CHILDREN, &ru);
  return ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec + ru.ru_stime.tv_sec + 1e-6 * ru.ru_stime.tv_usec;
}

// Short horizons (issue target): the whole `boundcheck simulate` process for plant 1,
// 200 000 trials x 1000 steps on one thread, against the engine's steady-state rate
// (same options as the command: no estimation error, no bound curves) on long trials.
// Also, in this process, the parts of the whole: Simulate itself on the short trials,
// and the grid quantiles the command takes (median and p90 of |X_t| per grid time).
void ShortHorizon(double scale) {
  const std::int64_t trials = static_cast<std::int64_t>(std::max(1000.0, 200000 * scale));
  const std::string cmd = fmt::format("{} simulate --example plant1 --trials {} --horizon 1000 --threads 1 "
                                      "--json > /dev/null",
                                      BOUNDCHECK_BINARY, trials);
  std::printf("\nshort horizons: `boundcheck simulate --example plant1 --trials %lld --horizon 1000 "
              "--threads 1`\n", static_cast<long long>(trials));
  Options o;
  o.trials = static_cast<std::int64_t>(std::max(64.0, 2048 * scale));
  o.horizon = 100000;
  o.threads = 1;
  o.estimation_error = false;
  const Problem p = Plant1Problem();
  Options short_o = o;
  short_o.trials = trials;
  short_o.horizon = 1000;
  Result short_r = Simulate(p, short_o);
  const double ps[2] = {0.5, 0.9};
  double keep = 0.0;
  const Timing quantiles = Time([&] {
    for (std::size_t g = 0; g < short_r.t_grid.size(); ++g) keep += Quantiles(short_r.StateNormAt(g), ps)[1];
  });
  volatile double sink = keep;
  (void)sink;
  // The steady-state run, Simulate on the short trials and the whole process
  // alternate (as the 1- and 2-thread runs above), so that other jobs' load hits
  // them alike; best of each, and the range of the whole / steady ratio within each
  // back-to-back pair.
  int rc = 0;
  Timing steady{1e300, 1e300}, engine{1e300, 1e300}, whole{1e300, 1e300};
  double pair_min = 1e300, pair_max = 0.0;
  for (int r = 0; r < kPairReps && rc == 0; ++r) {
    const Timing st = Time([&] { Simulate(p, o); }, 1);
    short_r = Result();  // its memory is returned first, as in a fresh process
    const Timing en = Time([&] { short_r = Simulate(p, short_o); }, 1);
    engine.wall = std::min(engine.wall, en.wall);
    engine.cpu = std::min(engine.cpu, en.cpu);
    const double c0 = ChildCpuSeconds();
    const auto w0 = std::chrono::steady_clock::now();
    rc = std::system(cmd.c_str());
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double cpu = ChildCpuSeconds() - c0;
    steady.wall = std::min(steady.wall, st.wall);
    steady.cpu = std::min(steady.cpu, st.cpu);
    whole.wall = std::min(whole.wall, wall);
    whole.cpu = std::min(whole.cpu, cpu);
    const double ratio = (double(trials) * 1000.0 / wall) / (double(o.trials) * double(o.horizon) / st.wall);
    pair_min = std::min(pair_min, ratio);
    pair_max = std::max(pair_max, ratio);
  }
  const double steps = double(trials) * 1000.0;
  const double steady_steps = double(o.trials) * double(o.horizon);
  const double steady_rate = steady_steps / steady.wall, steady_cpu = steady_steps / steady.cpu;
  std::printf("  steady state (%lld trials x %lld steps, in process) %10.3g steps/s wall %10.3g steps/cpu-s\n",
              static_cast<long long>(o.trials), static_cast<long long>(o.horizon), steady_rate, steady_cpu);
  std::printf("  Simulate alone, 1000 steps per trial (in process)  %10.3g steps/s wall %10.3g steps/cpu-s (%.3fx cpu)\n",
              steps / engine.wall, steps / engine.cpu, steps / engine.cpu / steady_cpu);
  std::printf("  grid quantiles (%zu times x %lld trials, in process): %.3f cpu-s (%.1f%% of the steady-state time)\n",
              short_r.t_grid.size(), static_cast<long long>(trials), quantiles.cpu,
              100.0 * quantiles.cpu * steady_cpu / steps);
  std::printf("  whole process, 1000 steps per trial                %10.3g steps/s wall %10.3g steps/cpu-s (%.2f s)\n",
              steps / whole.wall, steps / whole.cpu, whole.wall);
  const double ratio = steps / whole.wall / steady_rate, ratio_cpu = steps / whole.cpu / steady_cpu;
  std::printf("  whole / steady of each of the %d back-to-back pairs: %.3fx to %.3fx (wall)\n", kPairReps,
              pair_min, pair_max);
  std::printf("  target >= 0.9x of the steady state: %.3fx wall, %.3fx cpu (%s)\n", ratio, ratio_cpu,
              ratio >= 0.9 ? "met" : "NOT met");
}

// Issue 29, item 1 (native speed from the one build users install): the whole
// `boundcheck simulate` process of plant 1, TRIALS x 1000 steps on one thread, from this
// (default, dispatching) build against (a) the independent 8-lane kernel of
// bench/independent/ (compiled -march=native, run in this process: no start-up, no
// quantiles) and (b) the same command of a -DBOUNDCHECK_NATIVE=ON build at
// $BOUNDCHECK_NATIVE_BINARY, if set; also this build with BOUNDCHECK_ISA=v3. The runs
// alternate, best of kPairReps each. Targets: >= 1.0x (a), >= 0.9x (b).
struct CommandRun {
  Timing best{1e300, 1e300};
  std::string isa, numbers;  // "isa" of its JSON; the JSON without the timing keys
  int rc = 0;
};
void RunCommandOnce(const std::string& env, const std::string& binary, std::int64_t trials, CommandRun& out) {
  const std::string json = "/tmp/bench_sim_native_" + std::to_string(::getpid()) + ".json";
  const std::string cmd = fmt::format("{}{} simulate --example plant1 --trials {} --horizon 1000 --threads 1 "
                                      "--json > {}", env, binary, trials, json);
  const double c0 = ChildCpuSeconds();
  const auto w0 = std::chrono::steady_clock::now();
  out.rc = std::system(cmd.c_str());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  out.best.wall = std::min(out.best.wall, wall);
  out.best.cpu = std::min(out.best.cpu, ChildCpuSeconds() - c0);
  std::ifstream in(json);
  std::stringstream text;
  text << in.rdbuf();
  std::remove(json.c_str());
  if (out.rc != 0) return;
  nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded()) {
    out.rc = -1;
    return;
  }
  out.isa = j.value("isa", "(no isa key)");
  for (const char* key : {"seconds", "steps_per_second", "isa", "threads", "boundcheck_version"}) j.erase(key);
  out.numbers = j.dump();
}

void NativeSpeed(double scale) {
  const std::int64_t trials = static_cast<std::int64_t>(std::max(1024.0, 200000 * scale));
  const std::int64_t horizon = 1000;
  const double steps = double(trials) * double(horizon);
  const char* native_env = std::getenv("BOUNDCHECK_NATIVE_BINARY");
  const std::string native = native_env != nullptr ? native_env : "";
  std::printf("\nnative speed (issue 29 item 1): `boundcheck simulate --example plant1 --trials %lld --horizon "
              "1000 --threads 1`, whole process\n", static_cast<long long>(trials));
  const Problem p = Plant1Problem();
  bench_independent::Plant1 ip;
  const Eigen::MatrixXd L = p.Sigma_W.llt().matrixL();
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) ip.A[i][j] = p.A(i, j), ip.A0[i][j] = p.A0(i, j), ip.L[i][j] = L(i, j);
    ip.B[i] = p.B(i, 0), ip.B0[i] = p.B0(i, 0), ip.x0[i] = p.x0(i);
  }
  ip.C = p.C;
  ip.D = p.D();
  ip.seed = p.simulation.seed;
  const std::vector<std::int64_t> grid = MakeGrid(horizon, 10, {}, "times");
  std::vector<double> norms(grid.size() * static_cast<std::size_t>(trials)), max_u(static_cast<std::size_t>(trials));
  CommandRun dflt, v3, nat;
  Timing indep{1e300, 1e300};
  for (int r = 0; r < kPairReps; ++r) {
    RunCommandOnce("", BOUNDCHECK_BINARY, trials, dflt);
    RunCommandOnce("BOUNDCHECK_ISA=v3 ", BOUNDCHECK_BINARY, trials, v3);
    if (!native.empty()) RunCommandOnce("", native, trials, nat);
    const Timing t = Time([&] {
      bench_independent::RunPlant1Lanes8(ip, trials, horizon, grid.data(), static_cast<int>(grid.size()),
                                         norms.data(), max_u.data());
    }, 1);
    indep.wall = std::min(indep.wall, t.wall);
    indep.cpu = std::min(indep.cpu, t.cpu);
    if (dflt.rc != 0 || v3.rc != 0 || nat.rc != 0) break;
  }
  if (dflt.rc != 0 || v3.rc != 0) {
    std::printf("  the command failed (exit %d / %d)\n", dflt.rc, v3.rc);
    return;
  }
  const std::span<const double> last(norms.data() + (grid.size() - 1) * static_cast<std::size_t>(trials),
                                     static_cast<std::size_t>(trials));
  const auto row = [&](const char* what, const Timing& t) {
    std::printf("  %-58s %10.3g steps/s wall %10.3g steps/cpu-s (%.2f s)\n", what, steps / t.wall, steps / t.cpu,
                t.wall);
  };
  row(fmt::format("this build, dispatched ({})", dflt.isa).c_str(), dflt.best);
  row(fmt::format("this build, BOUNDCHECK_ISA=v3 ({})", v3.isa).c_str(), v3.best);
  row(fmt::format("independent 8-lane kernel, -march=native ({}), in process", bench_independent::Plant1Lanes8Target()).c_str(), indep);
  if (!native.empty()) row(fmt::format("-DBOUNDCHECK_NATIVE=ON build ({})", nat.isa).c_str(), nat.best);
  std::printf("  median |X_T| of the independent kernel: %.4g (its own random numbers: a sanity check)\n",
              Quantile(last, 0.5));
  std::printf("  JSON without timings: dispatched %s v3%s\n", dflt.numbers == v3.numbers ? "==" : "DIFFERS FROM",
              native.empty() ? "" : (nat.numbers == dflt.numbers ? " == native" : ", DIFFERS FROM native"));
  const double vs_indep = indep.wall / dflt.best.wall;
  std::printf("  ISA this machine ran: %s\n", dflt.isa.c_str());
  std::printf("  dispatched / v3: %.2fx (wall)\n", v3.best.wall / dflt.best.wall);
  std::printf("  target >= 1.0x the independent kernel: %.3fx wall, %.3fx cpu (%s)\n", vs_indep,
              indep.cpu / dflt.best.cpu, vs_indep >= 1.0 ? "met" : "NOT met");
  if (native.empty()) {
    std::printf("  target >= 0.9x the -DBOUNDCHECK_NATIVE=ON build: not measured (set BOUNDCHECK_NATIVE_BINARY "
                "to its boundcheck)\n");
  } else if (nat.rc != 0) {
    std::printf("  target >= 0.9x the -DBOUNDCHECK_NATIVE=ON build: its command failed (exit %d)\n", nat.rc);
  } else {
    const double vs_native = nat.best.wall / dflt.best.wall;
    std::printf("  target >= 0.9x the -DBOUNDCHECK_NATIVE=ON build: %.3fx wall, %.3fx cpu (%s)\n", vs_native,
                nat.best.cpu / dflt.best.cpu, vs_native >= 0.9 ? "met" : "NOT met");
  }
}

}  // namespace

int main(int argc, char** argv) {
  const double scale = argc > 1 ? std::atof(argv[1]) : 1.0;  // shorter runs: bench_sim 0.2
  // `bench_sim SCALE short` runs the short-horizon part alone.
  if (argc > 2 && std::string(argv[2]) == "short") {
    ShortHorizon(scale);
    return 0;
  }
  if (argc > 2 && std::string(argv[2]) == "native") {
    NativeSpeed(scale);
    return 0;
  }
  const auto S = [&](double v) { return static_cast<std::int64_t>(std::max(8.0, v * scale)); };
  std::printf("bench_sim: plant steps per second (statistics on: grid |X_t|, ||thetahat - theta*||,\n"
              "one bound curve of each kind checked every step)\n");
  std::printf("load average at start: %s", [] {
    static char buf[128] = "?\n";
    if (FILE* f = std::fopen("/proc/loadavg", "r")) {
      if (!std::fgets(buf, sizeof buf, f)) buf[0] = 0;
      std::fclose(f);
    }
    return buf;
  }());
  std::printf("parallel capacity: a trivially parallel loop runs %.2fx (latency-bound) / %.2fx\n"
              "(FP-throughput-bound) faster on 2 threads than on 1\n",
              ParallelCapacity(false), ParallelCapacity(true));
  Case("plant 1 of sec:sim", Plant1Problem(), S(4096), S(20000), S(64), S(4000), true);
  Case("larger case", LargerProblem(), S(1024), S(20000), S(32), S(4000), false);
  // Linearity in trials x horizon.
  std::printf("\nlinearity (plant 1, fixed kernel, 1 thread):\n");
  const Problem p = Plant1Problem();
  for (auto [tr, h] : {std::pair{S(256), S(20000)}, std::pair{S(1024), S(20000)}, std::pair{S(256), S(80000)}}) {
    Print(Engine(p, fmt::format("trials {} x horizon {}", tr, h), tr, h, 1, Kernel::kAuto));
  }
  EverySize(scale);
  ShortHorizon(scale);
  NativeSpeed(scale);
  return 0;
}
