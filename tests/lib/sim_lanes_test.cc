// The 16-lane packs of the fixed-size kernel (lib/sim/detail/lanes.h,
// lib/sim/detail/variates_lanes.h) against their scalar twins, bit for bit, and the
// kernel's certified fast estimate and gain (lib/sim/detail/kernel_fixed.h) against
// the exact routines, with their certificates rejecting ill-conditioned cases.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "lib/linalg.h"
#include "lib/sim/estimator.h"
#include "tests/support/example_plants.h"
#include "lib/sim/detail/kernel_fixed.h"
#include "lib/sim/detail/lanes.h"
#include "lib/sim/philox.h"
#include "lib/sim/random_stream.h"
#include "lib/sim/simulator.h"
#include "lib/sim/variates.h"
#include "lib/sim/detail/variates_lanes.h"

namespace boundcheck::sim::detail {
namespace sim_lanes_test {
namespace {

constexpr int L = kPackLanes;
// Relative agreement of the fast and the exact estimate / gain per unit of the
// certified condition bound: both are backward-stable-like solves whose forward
// errors are a few cond * eps (eps = 2.2e-16); 1e-13 leaves a factor ~500.
constexpr double kSolveRelTolPerCond = 1e-13;

// Absolute accuracy of a computed eigenvalue of a symmetric matrix, per unit
// of lambda_max: a small multiple of d eps (d <= 6).
constexpr double kEigenAbsTolPerLambdaMax = 1e-14;

bool SameBits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

// Words a stream would produce, plus the corner cases of the conversions:
// 0, all ones, quadrant boundaries of the angle, the sqrt(2) mantissa split.
std::vector<std::uint32_t> TestWords(int count) {
  std::vector<std::uint32_t> w = {0u,          1u,          0x1FFFFFFFu, 0x20000000u, 0x3FFFFFFFu,
                                  0x40000000u, 0x5FFFFFFFu, 0x60000000u, 0x7FFFFFFFu, 0x80000000u,
                                  0xBFFFFFFFu, 0xC0000000u, 0xDFFFFFFFu, 0xE0000000u, 0xFFFFFFFEu,
                                  0xFFFFFFFFu, 0x6A09E667u, 0x6A09E668u, 0x3504F333u, 0xB504F334u};
  const TrialStream s(77, 3);
  for (int k = 0; static_cast<int>(w.size()) < count; ++k) {
    std::uint32_t b[4];
    s.Block(k, 0, b);
    w.insert(w.end(), b, b + 4);
  }
  w.resize(static_cast<std::size_t>(count));
  return w;
}

Pu PackOfWords(const std::vector<std::uint32_t>& w, std::size_t first) {
  alignas(64) std::uint64_t v[L];
  for (int l = 0; l < L; ++l) v[l] = w[(first + static_cast<std::size_t>(l)) % w.size()];
  return LoadU(v);
}

TEST_CASE("PackedPhiloxEqualsScalarPhiloxInEveryLane", "[sim][random]") {
  const std::uint64_t seeds[] = {0u, 1u, 0xDEADBEEF12345678ull};
  const std::int64_t first_trials[] = {0, 5, (std::int64_t{1} << 32) - 3, (std::int64_t{1} << 40) + 7};
  const std::int64_t steps[] = {0, 1, 12345, (std::int64_t{1} << 32) + 5, std::int64_t{1} << 44};
  const std::uint32_t blocks[] = {0u, 1u, kAuxBlockBegin, kBlocksPerStep - 1};
  int compared = 0;
  for (std::uint64_t seed : seeds) {
    for (std::int64_t first : first_trials) {
      alignas(64) std::uint64_t lo[L], hi[L];
      for (int l = 0; l < L; ++l) {
        const std::uint64_t trial = static_cast<std::uint64_t>(first + l);
        lo[l] = static_cast<std::uint32_t>(trial);
        hi[l] = static_cast<std::uint32_t>(trial >> 32);
      }
      const PackPhilox pack(static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), lo, hi);
      for (std::int64_t t : steps) {
        for (std::uint32_t j : blocks) {
          Pu out[4];
          pack.Block(CounterWord0(t), CounterWord1(t, j), out);
          for (int l = 0; l < L; ++l) {
            std::uint32_t ref[4];
            TrialStream(seed, first + l).Block(t, j, ref);
            for (int r = 0; r < 4; ++r) {
              CHECK(LanesU(out[r])[l] == ref[r]);  // upper 32 bits must be 0 too
              ++compared;
            }
          }
        }
      }
    }
  }
  CHECK(compared == 3 * 4 * 5 * 4 * L * 4);
}

TEST_CASE("PackedVariatesEqualScalarVariatesBitForBit", "[sim][random]") {
  const std::vector<std::uint32_t> w = TestWords(4096);
  const double C = 0.4;
  long mismatches = 0, compared = 0;
  for (std::size_t i = 0; i < w.size(); i += L) {
    const Pu a = PackOfWords(w, i), b = PackOfWords(w, i + 1000), c = PackOfWords(w, i + 2000);
    Pd z0, z1, v0, v1;
    PackBoxMuller(a, b, c, &z0, &z1);
    PackExcitationM2(a, c, C, &v0, &v1);
    const Pd v = PackExcitationM1(b, C);
    const Pd u = PackUniform53(a, b);
    const Pd lg = PackLogPositive(u);
    for (int l = 0; l < L; ++l) {
      const std::uint32_t wa = static_cast<std::uint32_t>(LanesU(a)[l]), wb = static_cast<std::uint32_t>(LanesU(b)[l]),
                          wc = static_cast<std::uint32_t>(LanesU(c)[l]);
      double s0, s1, e0, e1;
      BoxMuller(wa, wb, wc, &s0, &s1);
      ExcitationM2(wa, wc, C, &e0, &e1);
      const double refs[] = {s0, s1, e0, e1, ExcitationM1(wb, C), Uniform53(wa, wb), LogPositive(Uniform53(wa, wb))};
      const double got[] = {Lanes(z0)[l], Lanes(z1)[l], Lanes(v0)[l], Lanes(v1)[l], Lanes(v)[l], Lanes(u)[l], Lanes(lg)[l]};
      for (int k = 0; k < 7; ++k) {
        mismatches += SameBits(refs[k], got[k]) ? 0 : 1;
        ++compared;
      }
    }
  }
  CHECK(compared == 7 * 4096);
  CHECK(mismatches == 0);
  // The log over the whole range of its use (and beyond: exponents -1022..1023).
  const TrialStream s(5, 9);
  for (int k = 0; k < 256; ++k) {
    alignas(64) double x[L];
    for (int l = 0; l < L; ++l) {
      std::uint32_t b4[4];
      s.Block(k * L + l, 0, b4);
      x[l] = std::ldexp(Uniform53(b4[0], b4[1]), static_cast<int>(b4[2] % 2045) - 1021);
    }
    const Pd lg = PackLogPositive(Load(x));
    for (int l = 0; l < L; ++l) CHECK(SameBits(Lanes(lg)[l], LogPositive(x[l])));
  }
}

TEST_CASE("PackOperationsKeepScalarSemanticsForNanAndSignedZero", "[sim]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double as[] = {1.0, nan, 2.0, nan, 0.0, -0.0, 3.0, -1.0};
  const double bs[] = {2.0, 1.0, nan, nan, -0.0, 0.0, 3.0, -2.0};
  alignas(64) double a[L], b[L];
  for (int l = 0; l < L; ++l) a[l] = as[l % 8], b[l] = bs[l % 8];
  const Pd pa = Load(a), pb = Load(b);
  const Pd mx = Max(pa, pb);
  const LaneMask nle = NotLessEq(pa, pb), le = LessEq(pa, pb), lt = Less(pa, pb), gt = Greater(pa, pb);
  const Pd sel = Select(lt, pa, pb);
  for (int l = 0; l < L; ++l) {
    CHECK(SameBits(Lanes(mx)[l], std::max(a[l], b[l])));
    CHECK(((nle >> l) & 1u) == static_cast<LaneMask>(!(a[l] <= b[l])));
    CHECK(((le >> l) & 1u) == static_cast<LaneMask>(a[l] <= b[l]));
    CHECK(((lt >> l) & 1u) == static_cast<LaneMask>(a[l] < b[l]));
    CHECK(((gt >> l) & 1u) == static_cast<LaneMask>(a[l] > b[l]));
    CHECK(SameBits(Lanes(sel)[l], a[l] < b[l] ? a[l] : b[l]));
  }
  // Fma is fused: (1 + 2^-30)^2 - (1 + 2^-29) = 2^-60 exactly.
  const Pd x = Splat(1.0 + 0x1p-30);
  CHECK(Lanes(Fma(x, x, Splat(-(1.0 + 0x1p-29))))[3] == 0x1p-60);
}

// The integer operations and the int64 -> double conversion on every backend
// (AVX-512, AVX2, loops) equal the scalar operations, including the conversions
// that round (|a| > 2^53, ties to even) and the ends of the range.
TEST_CASE("PackIntegerOperationsAndConversionEqualTheScalarOnes", "[sim]") {
  std::vector<std::uint64_t> values = {0u, 1u, 0xFFFFFFFFu, 0x100000000u, (1ull << 53) + 1u,
                                       (1ull << 53) + 3u, (1ull << 54) + 2u, (1ull << 63) - 1u,
                                       1ull << 63, (1ull << 63) + 1u, ~0ull, ~0ull - 0x7FFu,
                                       0x8000000080000000ull, 0x7FFFFFFF80000000ull};
  std::uint64_t x = 0x9E3779B97F4A7C15ull;  // and a splitmix-style sequence
  while (values.size() < 8 * L) {
    x += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    values.push_back((z ^ (z >> 31)) >> (z % 40));  // magnitudes from 2^24 to 2^64
  }
  for (std::size_t base = 0; base + 2 * L <= values.size(); base += L) {
    alignas(64) std::uint64_t a[L], b[L];
    for (int l = 0; l < L; ++l) a[l] = values[base + l], b[l] = values[base + L + l];
    const Pu pa = LoadU(a), pb = LoadU(b);
    const Pd conv = ToDouble(pa);
    const Pu prod = MulLow32(pa, pb), sum = pa + pb, diff = pa - pb, x3 = Xor3(pa, pb, sum);
    const Pu shifted = Shr<11>(pa) | Shl<7>(pb);
    const LaneMask gt = GreaterU(pa, pb);
    const Pu sel = SelectU(gt, pa, pb);
    const Pu neg = AsBits(-FromBits(pa)), ab = AsBits(Abs(FromBits(pb)));
    for (int l = 0; l < L; ++l) {
      INFO("a = " << a[l] << ", b = " << b[l]);
      CHECK(SameBits(Lanes(conv)[l], static_cast<double>(static_cast<std::int64_t>(a[l]))));
      CHECK(LanesU(prod)[l] == (a[l] & 0xFFFFFFFFu) * (b[l] & 0xFFFFFFFFu));
      CHECK(LanesU(sum)[l] == a[l] + b[l]);
      CHECK(LanesU(diff)[l] == a[l] - b[l]);
      CHECK(LanesU(x3)[l] == (a[l] ^ b[l] ^ (a[l] + b[l])));
      CHECK(LanesU(shifted)[l] == ((a[l] >> 11) | (b[l] << 7)));
      CHECK(((gt >> l) & 1u) == static_cast<LaneMask>(a[l] > b[l]));
      CHECK(LanesU(sel)[l] == std::max(a[l], b[l]));
      CHECK(LanesU(neg)[l] == (a[l] ^ (1ull << 63)));
      CHECK(LanesU(ab)[l] == (b[l] & ~(1ull << 63)));
    }
  }
}

// Random orthogonal d x d matrix (QR of a Gaussian matrix from a fixed stream).
Eigen::MatrixXd RandomOrthogonal(int d, std::int64_t trial) {
  const TrialStream s(2718, trial);
  Eigen::MatrixXd M(d, d);
  for (int i = 0; i < d * d; ++i) {
    std::uint32_t b[4];
    s.Block(i, 0, b);
    double z0, z1;
    BoxMuller(b[0], b[1], b[2], &z0, &z1);
    M(i / d, i % d) = z0;
  }
  return Eigen::HouseholderQR<Eigen::MatrixXd>(M).householderQ();
}

// Lane l of an R x C matrix of packs, as a matrix.
template <int R, int C>
Eigen::MatrixXd LaneMatrix(const Pd (&packs)[R][C], int l) {
  Eigen::MatrixXd out(R, C);
  for (int i = 0; i < R; ++i) {
    for (int j = 0; j < C; ++j) out(i, j) = Lanes(packs[i][j])[l];
  }
  return out;
}

// The verdict of a certificate (fast path taken or not) on a lane whose condition
// bound is COND, against the certificate's LIMIT: a clearly good lane
// (cond < limit / 2) is taken, a clearly bad one (cond > 2 limit) rejected; in
// between, either.
void CheckCertificateVerdict(bool fast, double cond, double limit) {
  if (cond < 0.5 * limit) CHECK(fast);
  if (cond > 2.0 * limit) CHECK(!fast);
}

// Lane l: G = Q diag(lambda) Q^T with lambda from 1 down to 10^(-l * step),
// S = theta G + a small residual; then the fast estimate against EstimateTheta.
template <int N, int M, int K>
void CheckFastEstimate(double decades_per_lane) {
  using Kern = FixedKernel<N, M, K>;
  constexpr int D = N + M;
  const std::int64_t t = 1000;  // FastGramConditionBound(D, 1000) = 1e10
  typename Kern::Group g;
  std::vector<Eigen::MatrixXd> Gs, Ss;
  for (int l = 0; l < L; ++l) {
    const Eigen::MatrixXd Q = RandomOrthogonal(D, l);
    Eigen::VectorXd lam(D);
    for (int i = 0; i < D; ++i) lam(i) = std::pow(10.0, -decades_per_lane * l * i / (D - 1.0)) * 1e3;
    const Eigen::MatrixXd G = Q * lam.asDiagonal() * Q.transpose();
    Eigen::MatrixXd theta = RandomOrthogonal(std::max(N, D), 100 + l).topLeftCorner(N, D);
    const Eigen::MatrixXd S = theta * G + 1e-3 * RandomOrthogonal(std::max(N, D), 200 + l).topLeftCorner(N, D);
    for (int i = 0; i < D; ++i) {
      for (int j = i; j < D; ++j) Lanes(g.G[Kern::Gi(i, j)])[l] = G(i, j);
    }
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < D; ++j) Lanes(g.S[i][j])[l] = S(i, j);
    }
    Gs.push_back(G.template selfadjointView<Eigen::Upper>());
    Ss.push_back(S);
  }
  Pd th[N][D], lam;
  const LaneMask ok = Kern::FastEstimate(g, t, th, &lam);
  int accepted = 0, rejected = 0;
  for (int l = 0; l < L; ++l) {
    const double cond_bound = Gs[l].trace() * Gs[l].inverse().trace();
    const bool fast = (ok >> l) & 1u;
    CheckCertificateVerdict(fast, cond_bound, FastGramConditionBound(D, t));
    if (!fast) {
      ++rejected;
      continue;
    }
    ++accepted;
    const ThetaEstimate exact = EstimateTheta(Gs[l], Ss[l], t);
    const Eigen::MatrixXd mine = LaneMatrix(th, l);
    CHECK((mine - exact.theta).norm() <= kSolveRelTolPerCond * cond_bound * exact.theta.norm());
    // lambda_min(G) >= lam = 1 / tr(G^{-1}) >= lambda_min(G) / d, up to the
    // eigen-solver's absolute error (a few eps lambda_max) and the relative
    // error of lam (cond eps).
    const Eigen::VectorXd ev = SymmetricEigenvalues(Gs[l]);
    const double slack = kEigenAbsTolPerLambdaMax * ev(D - 1) + kSolveRelTolPerCond * cond_bound * ev(0);
    CHECK(Lanes(lam)[l] <= ev(0) + slack);
    CHECK(Lanes(lam)[l] >= ev(0) / D - slack);
  }
  CHECK(accepted >= 4);  // the test covers both outcomes
  CHECK(rejected >= 2);
}

TEST_CASE("FastEstimateAgreesWithEstimateThetaAndRejectsIllConditionedGram", "[sim][eqn:parameter-estimate]") {
  SECTION("adjugate, d = 3") { CheckFastEstimate<2, 1, 2>(0.9); }
  SECTION("LDL^T, d = 6") { CheckFastEstimate<4, 2, 2>(0.9); }
  SECTION("adjugate, d = 2") { CheckFastEstimate<1, 1, 1>(0.9); }
}

// Lane l: Abar = block rotations by phi_l (||Abar|| = 1), Bbar = [e1, e3, ...]
// columns; R = [Bbar, Abar Bbar] has cond ~ 1/|sin phi_l|, phi_l = 10^(-l step).
template <int N, int M, int K>
void CheckFastGain(double decades_per_lane) {
  using Kern = FixedKernel<N, M, K>;
  constexpr int D = N + M, P = K * M;
  Pd th[N][D], gain[P][N];
  std::vector<Eigen::MatrixXd> As, Bs;
  for (int l = 0; l < L; ++l) {
    const double phi = std::pow(10.0, -decades_per_lane * l);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(N, N), B = Eigen::MatrixXd::Zero(N, M);
    for (int b = 0; b + 1 < N; b += 2) {
      const double c = std::cos(phi * (1 + b)), s = std::sin(phi * (1 + b));
      A.block(b, b, 2, 2) << c, s, -s, c;
      B(b, b / 2) = 1.0;
    }
    if (N == 1) A(0, 0) = 0.5, B(0, 0) = phi;
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < N; ++j) Lanes(th[i][j])[l] = A(i, j);
      for (int j = 0; j < M; ++j) Lanes(th[i][N + j])[l] = B(i, j);
    }
    As.push_back(A);
    Bs.push_back(B);
  }
  const LaneMask ok = Kern::FastGain(th, gain);
  int accepted = 0, rejected = 0;
  for (int l = 0; l < L; ++l) {
    const Eigen::MatrixXd R = ReachabilityMatrix(As[l], Bs[l], K);
    const double cond_bound = R.norm() * PseudoInverse(R).norm();  // Frobenius norms
    const bool fast = (ok >> l) & 1u;
    CheckCertificateVerdict(fast, cond_bound, kFastReachConditionLimit);
    if (!fast) {
      ++rejected;
      continue;
    }
    ++accepted;
    const Eigen::MatrixXd exact = DeadbeatGain(As[l], Bs[l], K);
    const Eigen::MatrixXd mine = LaneMatrix(gain, l);
    CHECK((mine - exact).norm() <= kSolveRelTolPerCond * cond_bound * exact.norm());
  }
  CHECK(accepted >= 4);
  if (N > 1) CHECK(rejected >= 2);
}

TEST_CASE("FastGainAgreesWithDeadbeatGainAndRejectsNearlyUncontrollablePairs", "[sim][eqn:control-strategy]") {
  SECTION("adjugate, n = 2, m = 1, kappa = 2") { CheckFastGain<2, 1, 2>(0.8); }
  SECTION("Gram-Schmidt, n = 4, m = 2, kappa = 2") { CheckFastGain<4, 2, 2>(0.8); }
  SECTION("n = m = kappa = 1") { CheckFastGain<1, 1, 1>(0.8); }
}

// While t < d the Gram matrix is singular and the estimate comes from the samples
// (FewSamplesEstimate: K = Z Z^T, t x t). Lane l has t samples Z = U diag(sigma) V^T
// with singular values 10^(-l step i / (t - 1)) (cond K = 10^(2 l step)); lane 14 repeats
// its first sample (rank t - 1 when t >= 2), lane 15 has Z = 0. Compared with
// EstimateTheta (the eigendecomposition with the rank tolerance) on the same sums.
template <int N, int M, int K>
void CheckFewSamplesEstimate(double decades_per_lane) {
  using Kern = FixedKernel<N, M, K>;
  constexpr int D = N + M;
  for (int t = 1; t < D; ++t) {
    CAPTURE(t);
    typename Kern::Group g;
    for (int i = 0; i < D * (D + 1) / 2; ++i) g.G[i] = Zero();
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < D; ++j) g.S[i][j] = Zero();
    }
    std::vector<Eigen::MatrixXd> Gs, Ss;
    std::vector<double> conds;
    for (int l = 0; l < L; ++l) {
      const Eigen::MatrixXd U = RandomOrthogonal(t, 300 + l);
      const Eigen::MatrixXd V = RandomOrthogonal(D, 400 + l).leftCols(t);
      Eigen::VectorXd sigma(t);
      for (int i = 0; i < t; ++i) sigma(i) = 3.0 * std::pow(10.0, -decades_per_lane * l * i / std::max(1, t - 1));
      Eigen::MatrixXd Z = U * sigma.asDiagonal() * V.transpose();  // t x d, row s - 1 = Z_s^T
      if (l == L - 2) Z.row(t - 1) = Z.row(0);
      if (l == L - 1) Z.setZero();
      const Eigen::MatrixXd theta = RandomOrthogonal(std::max(N, D), 500 + l).topLeftCorner(N, D);
      const Eigen::MatrixXd X = Z * theta.transpose() + 0.1 * RandomOrthogonal(std::max(t, N), 600 + l).topLeftCorner(t, N);
      Eigen::MatrixXd G = Eigen::MatrixXd::Zero(D, D), S = Eigen::MatrixXd::Zero(N, D);
      for (int s = 0; s < t; ++s) {
        for (int j = 0; j < D; ++j) Lanes(g.zs[s][j])[l] = Z(s, j);
        for (int i = 0; i < N; ++i) Lanes(g.xs[s][i])[l] = X(s, i);
        G += Z.row(s).transpose() * Z.row(s);
        S += X.row(s).transpose() * Z.row(s);
      }
      for (int i = 0; i < D; ++i) {
        for (int j = i; j < D; ++j) Lanes(g.G[Kern::Gi(i, j)])[l] = G(i, j);
      }
      for (int i = 0; i < N; ++i) {
        for (int j = 0; j < D; ++j) Lanes(g.S[i][j])[l] = S(i, j);
      }
      const Eigen::MatrixXd Kt = Z * Z.transpose();
      const Eigen::FullPivLU<Eigen::MatrixXd> lu(Kt);
      conds.push_back(lu.isInvertible() ? Kt.trace() * Kt.inverse().trace()
                                        : std::numeric_limits<double>::infinity());
      Gs.push_back(G);
      Ss.push_back(S);
    }
    Pd th[N][D], lam;
    const LaneMask ok = Kern::FastEstimate(g, t, th, &lam);
    int accepted = 0, rejected = 0;
    for (int l = 0; l < L; ++l) {
      CAPTURE(l, conds[l]);
      const bool fast = (ok >> l) & 1u;
      CheckCertificateVerdict(fast, conds[l], FastGramConditionBound(D, t));
      const ThetaEstimate exact = EstimateTheta(Gs[l], Ss[l], t);
      if (l == L - 1 || (l == L - 2 && t >= 2)) {
        CHECK(!fast);  // dependent samples: the exact routine decides
        CHECK(exact.rank < t);
      }
      if (!fast) {
        ++rejected;
        continue;
      }
      ++accepted;
      CHECK(exact.rank == t);  // the rank tolerance's rule agrees with the certificate
      const Eigen::MatrixXd mine = LaneMatrix(th, l);
      CHECK((mine - exact.theta).norm() <= kSolveRelTolPerCond * conds[l] * exact.theta.norm());
      CHECK(Lanes(lam)[l] == 0.0);  // G_t is singular
    }
    CHECK(accepted >= 4);  // the test covers both outcomes
    CHECK(rejected >= (t >= 2 ? 2 : 1));
  }
}

TEST_CASE("FewSamplesEstimateAgreesWithEstimateThetaWhileTheGramMatrixIsSingular", "[sim][eqn:parameter-estimate]") {
  SECTION("d = 3 (plant 1's size), t = 1, 2") { CheckFewSamplesEstimate<2, 1, 2>(0.8); }
  SECTION("d = 6, t = 1 .. 5") { CheckFewSamplesEstimate<4, 2, 2>(0.8); }
  SECTION("d = 2, t = 1") { CheckFewSamplesEstimate<1, 1, 1>(0.8); }
}

TEST_CASE("FirstLearningBlockUsesTheSamplesAndDependentSamplesTakeTheExactRoutine", "[sim][eqn:parameter-estimate]") {
  const Problem p = Plant1Problem();  // x0 = 0
  Options o;
  o.trials = 20;
  o.kernel = Kernel::kFixedSize;
  // tau = 1 (t = 2 < d = 3 samples): certified from the two samples in every lane.
  o.horizon = 2 * p.kappa;
  CHECK(Simulate(p, o).fallback_solves == 0);
  o.horizon = 40;
  const Result normal = Simulate(p, o);
  const std::int64_t learning_blocks = o.horizon / p.kappa - 1;  // tau = 1 .. T/kappa - 1
  CHECK(normal.fallback_solves < o.trials * learning_blocks / 4);
  // No excitation and x0 = 0: Z_1 = (X_0, U_0) = 0, so K is singular at tau = 1 and
  // every lane takes the exact routine there.
  o.disable_excitation = true;
  o.horizon = 2 * p.kappa;
  CHECK(Simulate(p, o).fallback_solves == o.trials);
  // No noise either: Z_t = 0, G_t = 0 for every t, so every lane takes the exact
  // (minimum-norm) routine at every block start.
  o.horizon = 40;
  o.disable_disturbance = true;
  const Result singular = Simulate(p, o);
  CHECK(singular.fallback_solves == o.trials * learning_blocks);
  CHECK(singular.StateNormAt(singular.t_grid.size() - 1)[0] == 0.0);
}

}  // namespace
}  // namespace sim_lanes_test
}  // namespace boundcheck::sim::detail
