// Wall time of `boundcheck bounds` (bounds::ComputeQuantities as the command calls it:
// without the certified BMSB alternative and the design queries, which are opt-in) per
// plant size, with the targets of the issue beside each: < 50 ms for n <= 5, < 5 s for
// n <= 50; and beside it `bounds --all` (what certify computes). The
// plants are tests/support/example_plants.h's SizedProblem (kappa m >= n) with dense
// non-separable A(i, j) = sin(1 + 7i + 3j + 0.37 ij) scaled to ||A|| = 0.9 and
// B(i, j) = cos(2 + 5i + 11j + 0.53 ij),
// Sigma_W = 0.01 I, u_max = 10, C = 0.4, epsilon = epsilon_max/2, BMSB
// constants given (k = 2, Gamma_sb = 0.01 I, p = 0.05). The machine may be shared:
// each time is the best of `reps` runs (one for the large sizes), and the cost per
// part is in docs/bounds-cost.md. `bench_bounds 0` runs only n <= 5;
// `bench_bounds N M KAPPA [REPS] [all]` runs one size (for a profiler; `all`: as
// `bounds --all`). First line: `bounds` of bench/plants/plant3x2.toml with [bmsb]
// certify = true (the certificate search, target < 0.2 s).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

#include "bounds/quantities.h"
#include "lib/plant_source.h"
#include "tests/support/example_plants.h"

using namespace boundcheck;

namespace {

Problem BoundsPlant(int n, int m, int kappa) {
  Problem p = sim::SizedProblem(n, m, kappa);
  // SizedProblem's A has rank 2 (sin(a + b) is separable), so (A, B) is not reachable
  // for n > m + 2: a dense non-separable A instead, ||A|| = 0.9.
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) p.A(i, j) = std::sin(1.0 + 7.0 * i + 3.0 * j + 0.37 * i * j);
  }
  p.A *= 0.9 / p.A.jacobiSvd().singularValues()(0);
  // Likewise B (rank 2): B(i, j) = cos(2 + 5i + 11j + 0.53 ij).
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) p.B(i, j) = std::cos(2.0 + 5.0 * i + 11.0 * j + 0.53 * i * j);
  }
  p.Sigma_W = 0.01 * Eigen::MatrixXd::Identity(n, n);
  p.u_max = 10.0;  // large enough for assump:large-sat-level at every size
  p.C = 0.4;
  p.bmsb.k = 2;
  p.bmsb.Gamma_sb = 0.01 * Eigen::MatrixXd::Identity(n + m, n + m);
  p.bmsb.p = 0.05;
  p.delta = 0.05;  // epsilon: the default, half of epsilon_max
  return p;
}

double BestSeconds(const std::function<void()>& f, int reps) {
  double best = 1e300;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

// What was computed (a size that stops early is not a fair timing).
std::string Computed(const bounds::Quantities& q) {
  std::string s = "rank R = " + std::to_string(q.rank_R);
  s += q.T0 ? ", T_0 = " + std::to_string(*q.T0) : ", no T_0";
  s += q.tau0_prime_approx ? ", tau_0' defined" : ", no tau_0'";
  s += q.bmsb_certified ? ", certified alternative" : ", no certified alternative";
  for (const auto& note : q.notes) s += "; " + note.substr(0, 80);
  return s;
}

// What `boundcheck bounds` computes (no certified alternative, no design queries) and
// what `bounds --all` / `certify` compute.
const bounds::QuantitiesOptions kDefault{.certified_alternative = false, .design_queries = false};
const bounds::QuantitiesOptions kAll{.certified_alternative = true, .design_queries = true};

// `bounds` of bench/plants/plant3x2.toml (n = 3, m = 2) with [bmsb] certify = true: the
// BMSB certificate search (issue 29, item 3; target < 0.2 s, 1.1 s before the fast
// search of bounds/bmsb.h). Best of 3.
void CertifiedBounds() {
  // __FILE__ is relative to the build folder, where the bench binaries are.
  std::filesystem::path source = __FILE__;
  if (source.is_relative()) source = std::filesystem::read_symlink("/proc/self/exe").parent_path() / source;
  const std::string path = (source.parent_path() / "plants" / "plant3x2.toml").string();
  const Problem p = LoadPlant(path, {"bmsb.certify=true"});
  bounds::Quantities q;
  const double sec = BestSeconds([&] { q = bounds::ComputeQuantities(p, kDefault); }, 3);
  constexpr double kTarget = 0.2;
  std::printf("  n =  3, m =  2, kappa = 2, [bmsb] certify = true (plant3x2): bounds %9.4f s   "
              "target < %g s: %.2fx of the target (%s); %s\n",
              sec, kTarget, sec / kTarget, sec < kTarget ? "met" : "NOT met",
              q.bmsb_selection ? "certified" : "NOT certified");
}

}  // namespace

int main(int argc, char** argv) {
  const bool large = argc > 1 ? std::atof(argv[1]) != 0.0 : true;
  if (argc >= 4) {
    const int n = std::atoi(argv[1]), m = std::atoi(argv[2]), kappa = std::atoi(argv[3]);
    const int reps = argc > 4 ? std::atoi(argv[4]) : 1;
    const bool all = argc > 5 && std::string(argv[5]) == "all";
    const Problem p = BoundsPlant(n, m, kappa);
    bounds::Quantities q;
    const double sec =
        BestSeconds([&] { q = bounds::ComputeQuantities(p, all ? kAll : kDefault); }, reps);
    std::printf("  n = %2d, m = %2d, kappa = %d (%s): %9.4f s  (%s)\n", n, m, kappa,
                all ? "bounds --all" : "bounds", sec, Computed(q).c_str());
    return 0;
  }
  std::printf("bench_bounds: ComputeQuantities as `bounds` computes it (the target is for it), "
              "and as `bounds --all` / certify (with the certified BMSB alternative and the "
              "design queries)\n");
  struct Size {
    int n, m, kappa;
    double target_seconds;
  };
  const Size sizes[] = {{1, 1, 1, 0.05}, {2, 1, 2, 0.05}, {3, 2, 2, 0.05}, {4, 2, 2, 0.05},
                        {5, 2, 3, 0.05}, {10, 3, 4, 5.0}, {20, 5, 4, 5.0},  {50, 10, 5, 5.0}};
  CertifiedBounds();
  for (const Size& s : sizes) {
    if (!large && s.n > 5) continue;
    const Problem p = BoundsPlant(s.n, s.m, s.kappa);
    bounds::Quantities q, q_all;
    const int reps = s.n <= 5 ? 5 : 1;
    const double sec = BestSeconds([&] { q = bounds::ComputeQuantities(p, kDefault); }, reps);
    const double sec_all =
        BestSeconds([&] { q_all = bounds::ComputeQuantities(p, kAll); }, s.n <= 5 ? 3 : 1);
    std::printf("  n = %2d, m = %2d, kappa = %d: bounds %9.4f s   target < %g s: %.2fx of the "
                "target (%s);   bounds --all %9.3f s\n",
                s.n, s.m, s.kappa, sec, s.target_seconds, sec / s.target_seconds,
                sec < s.target_seconds ? "met" : "NOT met", sec_all);
    std::printf("      %s\n", Computed(q_all).c_str());
  }
  return 0;
}
