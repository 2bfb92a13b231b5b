#pragma once
// The fixed-size kernel: templated on (n, m, kappa), 16 trials ("lanes") in
// lockstep, every per-trial quantity stored lane-innermost ([...][lane]) so the
// loops over lanes vectorise. The arithmetic of one lane is the arithmetic of
// the general kernel (same variates, same fma order for the plant step, the
// Gram sums and the saturation); the estimate and gain at block starts use
// certified fast formulas (LDL^T of G, modified Gram-Schmidt on the rows of R)
// and fall back, per lane, to the general exact routines when a certificate
// fails (rank-deficient or ill-conditioned G or R; see lib/sim/estimator.h).
// Lanes never interact, so a trial's numbers do not depend on which group or
// lane it runs in: results are bit-identical across thread counts and shards.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "lib/linalg.h"
#include "lib/sim/engine_internal.h"
#include "lib/sim/estimator.h"
#include "lib/sim/philox.h"
#include "lib/sim/variates.h"

namespace boundcheck::sim::detail {

// Largest certified bound ||R||_F ||T^{-1}||_F on cond(R) for the Gram-Schmidt
// gain (MGS loses orthogonality ~ cond eps; 1e8 keeps the gain to ~1e-8).
inline constexpr double kFastReachConditionLimit = 1e8;

// BC_LANES: a loop over lanes, kept rolled so that GCC's loop vectoriser (not
// the straight-line SLP one, which shuffles a lot here) vectorises it; the small
// constant loops inside are fully unrolled (BC_UNROLL).
#define BC_LANES _Pragma("GCC ivdep") _Pragma("GCC unroll 1") for (int l = 0; l < L; ++l)
#define BC_LANES_LOOP _Pragma("GCC ivdep") _Pragma("GCC unroll 1") for (int l = 0; l < L; ++l)
#define BC_UNROLL _Pragma("GCC unroll 64")

template <int N, int M, int K>
class FixedKernel {
 public:
  static constexpr int kLanes = kFixedLanes;
  static constexpr int L = kLanes;
  static constexpr int D = N + M;
  static constexpr int P = K * M;
  static constexpr int NG = D * (D + 1) / 2;
  static constexpr int kPairs = (N + 1) / 2;
  static constexpr int kWWords = 3 * kPairs;
  static_assert(M == 1 || M == 2, "fixed kernel: m must be 1 or 2");
  static constexpr int kVWords = M == 1 ? 1 : 2;
  static constexpr int kBlocks = (kWWords + kVWords + 3) / 4;
  static constexpr int kBlocksW = (kWWords + 3) / 4;
  static constexpr int Gi(int i, int j) { return i * D - i * (i - 1) / 2 + (j - i); }

  struct alignas(64) Group {
    double x[N][L];
    double G[NG][L];
    double S[N][D][L];
    double E[N][D][L];
    double gain[P][N][L];
    double ubar[P][L];
    double lam_low[L];
    double max_u2[L];
    std::uint32_t tlo[L], thi[L];
    std::int64_t first_trial = 0;
    int active = 0;
    std::int64_t t = 0;
    std::size_t grid_next = 0, tau_next = 0;
    std::vector<std::int64_t> first;  // [curve * L + lane]
  };

  FixedKernel(const Plan& plan, Sinks& sinks, TrajectorySink* trajectory)
      : plan_(plan), sinks_(sinks), trajectory_(trajectory) {
    BOUNDCHECK_ASSERT(plan.n == N && plan.m == M && plan.kappa == K, "FixedKernel: sizes");
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < N; ++j) A_[i][j] = plan.A(i, j), LW_[i][j] = plan.L_W(i, j);
      BC_UNROLL for (int j = 0; j < M; ++j) B_[i][j] = plan.B(i, j);
    }
    BC_UNROLL for (int r = 0; r < P; ++r) {
      BC_UNROLL for (int j = 0; j < N; ++j) gfix_[r][j] = plan.g_fixed.size() ? plan.g_fixed(r, j) : 0.0;
    }
    key0_ = static_cast<std::uint32_t>(plan.seed);
    key1_ = static_cast<std::uint32_t>(plan.seed >> 32);
    ncurves_ = plan.curves ? plan.curves->size() : 0;
  }

  void Start(Group& g, std::int64_t first_trial, std::int64_t lanes, const ChunkTables& tables) {
    g.first_trial = first_trial;
    g.active = static_cast<int>(lanes);
    for (int l = 0; l < L; ++l) {
      const std::uint64_t trial = static_cast<std::uint64_t>(first_trial + l);
      g.tlo[l] = static_cast<std::uint32_t>(trial);
      g.thi[l] = static_cast<std::uint32_t>(trial >> 32);
      BC_UNROLL for (int i = 0; i < N; ++i) g.x[i][l] = plan_.x0(i);
      BC_UNROLL for (int i = 0; i < NG; ++i) g.G[i][l] = 0.0;
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int j = 0; j < D; ++j) g.S[i][j][l] = 0.0, g.E[i][j][l] = 0.0;
      }
      BC_UNROLL for (int r = 0; r < P; ++r) {
        g.ubar[r][l] = 0.0;
        BC_UNROLL for (int j = 0; j < N; ++j) g.gain[r][j][l] = gfix_[r][j];
      }
      g.lam_low[l] = 0.0;
      g.max_u2[l] = 0.0;
    }
    g.t = 0;
    g.grid_next = 0;
    g.tau_next = 0;
    g.first.assign(ncurves_ * L, -1);
    double x2[L];
    SquaredNorms(g, x2);
    BC_UNROLL for (int c : plan_.state_curves) CheckSquared(g, c, x2, tables.Initial(c), 0);
    BC_UNROLL for (int c : plan_.tau_curves) CheckSquared(g, c, x2, tables.Initial(c), 0);
    RecordTime(g, x2);
    RecordTau(g, 0, x2);
  }

  void Run(Group& g, std::int64_t t0, std::int64_t t1, const ChunkTables& tables) {
    for (std::int64_t t = t0; t < t1; ++t) {
      const int k = static_cast<int>(t % K);
      if (k == 0 && plan_.controlled) BlockStart(g, t / K);
      Step(g, t, k, tables);
    }
  }

  void Finish(Group& g) {
    for (int l = 0; l < g.active; ++l) {
      const std::size_t i = static_cast<std::size_t>(g.first_trial + l - sinks_.from);
      sinks_.max_control[i] = std::sqrt(g.max_u2[l]);
      for (std::size_t c = 0; c < ncurves_; ++c) sinks_.first_violation[c][i] = g.first[c * L + l];
    }
  }

 private:
  void SquaredNorms(const Group& g, double* x2) const {
    BC_LANES {
      double s = 0.0;
      BC_UNROLL for (int i = 0; i < N; ++i) s = std::fma(g.x[i][l], g.x[i][l], s);
      x2[l] = s;
    }
  }

  void CheckSquared(Group& g, int c, const double* x2, double bsq, std::int64_t when) {
    std::int64_t* first = g.first.data() + static_cast<std::size_t>(c) * L;
    bool any = false;
    BC_LANES { any |= !(x2[l] <= bsq); }
    if (!any) return;
    for (int l = 0; l < L; ++l) {
      if (first[l] < 0 && !(x2[l] <= bsq)) first[l] = when;
    }
  }

  void Step(Group& g, std::int64_t t, int k, const ChunkTables& tables) {
    alignas(64) std::uint32_t words[4 * kBlocks][L];
    const int nb = plan_.controlled ? kBlocks : kBlocksW;
    const std::uint32_t c0 = CounterWord0(t);
    BC_UNROLL for (int j = 0; j < nb; ++j) {
      PhiloxLanes<L>(c0, CounterWord1(t, static_cast<std::uint32_t>(j)), g.tlo, g.thi, key0_, key1_,
                     &words[4 * j]);
    }
    alignas(64) double w[N][L];
    if (plan_.no_w) {
      BC_UNROLL for (int i = 0; i < N; ++i) BC_LANES { w[i][l] = 0.0; }
    } else {
      alignas(64) double z[2 * kPairs][L];
      BC_UNROLL for (int p = 0; p < kPairs; ++p) {
        BC_LANES {
          double z0, z1;
          BoxMuller(words[3 * p][l], words[3 * p + 1][l], words[3 * p + 2][l], &z0, &z1);
          z[2 * p][l] = z0;
          z[2 * p + 1][l] = z1;
        }
      }
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_LANES {
          double acc = 0.0;
          BC_UNROLL for (int j = 0; j <= i; ++j) acc = std::fma(LW_[i][j], z[j][l], acc);
          w[i][l] = acc;
        }
      }
      if (plan_.student_t) {
        for (int l = 0; l < L; ++l) {
          const double f = StudentTFactor(TrialStream(plan_.seed, g.first_trial + l), t, plan_.dof);
          BC_UNROLL for (int i = 0; i < N; ++i) w[i][l] *= f;
        }
      }
    }
    alignas(64) double u[M][L];
    if (plan_.controlled) {
      alignas(64) double v[M][L];
      if (plan_.no_v) {
        BC_UNROLL for (int i = 0; i < M; ++i) BC_LANES { v[i][l] = 0.0; }
      } else if constexpr (M == 1) {
        BC_LANES { v[0][l] = ExcitationM1(words[kWWords][l], plan_.C); }
      } else {
        BC_LANES {
          double v0, v1;
          ExcitationM2(words[kWWords][l], words[kWWords + 1][l], plan_.C, &v0, &v1);
          v[0][l] = v0;
          v[1][l] = v1;
        }
      }
      const int off = (K - 1 - k) * M;
      BC_UNROLL for (int i = 0; i < M; ++i) BC_LANES { u[i][l] = g.ubar[off + i][l] + v[i][l]; }
      if (trajectory_ != nullptr) EmitV(v);
    } else {
      BC_UNROLL for (int i = 0; i < M; ++i) BC_LANES { u[i][l] = 0.0; }
    }
    BC_LANES {
      double s = 0.0;
      BC_UNROLL for (int i = 0; i < M; ++i) s = std::fma(u[i][l], u[i][l], s);
      g.max_u2[l] = std::max(g.max_u2[l], s);
    }
    alignas(64) double xn[N][L];
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_LANES {
        double acc = w[i][l];
        BC_UNROLL for (int j = 0; j < N; ++j) acc = std::fma(A_[i][j], g.x[j][l], acc);
        BC_UNROLL for (int j = 0; j < M; ++j) acc = std::fma(B_[i][j], u[j][l], acc);
        xn[i][l] = acc;
      }
    }
    if (plan_.need_gram) {
      BC_UNROLL for (int j = 0; j < D; ++j) {
        BC_UNROLL for (int i = 0; i <= j; ++i) {
          const double* zi = i < N ? g.x[i] : u[i - N];
          const double* zj = j < N ? g.x[j] : u[j - N];
          double* Gij = g.G[Gi(i, j)];
          BC_LANES { Gij[l] = std::fma(zi[l], zj[l], Gij[l]); }
        }
      }
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int j = 0; j < D; ++j) {
          const double* zj = j < N ? g.x[j] : u[j - N];
          BC_LANES { g.S[i][j][l] = std::fma(xn[i][l], zj[l], g.S[i][j][l]); }
        }
      }
      if (plan_.need_noise_corr) {
        BC_UNROLL for (int i = 0; i < N; ++i) {
          BC_UNROLL for (int j = 0; j < D; ++j) {
            const double* zj = j < N ? g.x[j] : u[j - N];
            BC_LANES { g.E[i][j][l] = std::fma(w[i][l], zj[l], g.E[i][j][l]); }
          }
        }
      }
    }
    if (trajectory_ != nullptr) EmitStep(g, t, u, w, xn);
    BC_UNROLL for (int i = 0; i < N; ++i) BC_LANES { g.x[i][l] = xn[i][l]; }
    g.t = t + 1;
    alignas(64) double x2[L];
    SquaredNorms(g, x2);
    BC_UNROLL for (int c : plan_.state_curves) CheckSquared(g, c, x2, tables.AtTime(c, g.t), g.t);
    BC_UNROLL for (int c : plan_.theta_curves) CheckTheta(g, c, tables.AtTime(c, g.t));
    RecordTime(g, x2);
    if (g.t % K == 0) {
      const std::int64_t tau = g.t / K;
      BC_UNROLL for (int c : plan_.tau_curves) CheckSquared(g, c, x2, tables.AtTau(c, tau), tau);
      RecordTau(g, tau, x2);
    }
  }

  void CheckTheta(Group& g, int c, double b) {
    if (b == std::numeric_limits<double>::infinity()) return;
    std::int64_t* first = g.first.data() + static_cast<std::size_t>(c) * L;
    alignas(64) double ef2[L];
    BC_LANES {
      double s = 0.0;
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int j = 0; j < D; ++j) s = std::fma(g.E[i][j][l], g.E[i][j][l], s);
      }
      ef2[l] = s;
    }
    for (int l = 0; l < L; ++l) {
      if (first[l] >= 0) continue;
      const double lim = b * g.lam_low[l] * kCertificateMargin;
      if (b >= 0.0 && g.lam_low[l] > 0.0 && ef2[l] <= lim * lim) continue;
      double lam = 0.0;
      const double err = ExactError(g, l, &lam);
      g.lam_low[l] = std::max(g.lam_low[l], lam);
      if (!(err <= b)) first[l] = g.t;
    }
  }

  double ExactError(const Group& g, int l, double* lam) const {
    Eigen::MatrixXd G(D, D), S(N, D);
    LaneGram(g, l, G, S);
    return EstimationError(G, S, g.t, plan_.theta_star, lam);
  }

  void LaneGram(const Group& g, int l, Eigen::MatrixXd& G, Eigen::MatrixXd& S) const {
    BC_UNROLL for (int i = 0; i < D; ++i) {
      BC_UNROLL for (int j = i; j < D; ++j) G(i, j) = G(j, i) = g.G[Gi(i, j)][l];
    }
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < D; ++j) S(i, j) = g.S[i][j][l];
    }
  }

  void RecordTime(Group& g, const double* x2) {
    if (g.grid_next >= plan_.t_grid.size() || plan_.t_grid[g.grid_next] != g.t) return;
    for (int l = 0; l < g.active; ++l) {
      const std::size_t slot = sinks_.GridSlot(g.grid_next, g.first_trial + l);
      sinks_.state_norm[slot] = std::sqrt(x2[l]);
      if (sinks_.estimation_error != nullptr) {
        double lam = 0.0;
        sinks_.estimation_error[slot] = g.t == 0 ? std::numeric_limits<double>::quiet_NaN()
                                                 : ExactError(g, l, &lam);
        g.lam_low[l] = std::max(g.lam_low[l], lam);
      }
    }
    ++g.grid_next;
  }

  void RecordTau(Group& g, std::int64_t tau, const double* x2) {
    if (g.tau_next >= plan_.tau_grid.size() || plan_.tau_grid[g.tau_next] != tau) return;
    for (int l = 0; l < g.active; ++l) {
      sinks_.subsampled_norm[sinks_.GridSlot(g.tau_next, g.first_trial + l)] = std::sqrt(x2[l]);
    }
    ++g.tau_next;
  }

  // thetabar_tau = thetahat_t and g(Abar, Bbar) for every lane (t = g.t = kappa tau >= kappa).
  void LearnGain(Group& g) {
    const std::int64_t t = g.t;
    alignas(64) double Lf[D][D][L] = {};
    alignas(64) double piv[D][L], rinv[D][L];
    alignas(64) bool ok[L];
    BC_LANES_LOOP { ok[l] = true; }
    BC_UNROLL for (int j = 0; j < D; ++j) {
      BC_LANES_LOOP {
        double p = g.G[Gi(j, j)][l];
        BC_UNROLL for (int k = 0; k < j; ++k) p -= Lf[j][k][l] * Lf[j][k][l] * piv[k][l];
        piv[j][l] = p;
        ok[l] = ok[l] && (p > 0.0);
        rinv[j][l] = 1.0 / p;
      }
      BC_UNROLL for (int i = j + 1; i < D; ++i) {
        BC_LANES_LOOP {
          double q = g.G[Gi(j, i)][l];
          BC_UNROLL for (int k = 0; k < j; ++k) q -= Lf[i][k][l] * Lf[j][k][l] * piv[k][l];
          Lf[i][j][l] = q * rinv[j][l];
        }
      }
    }
    // Mi = L^{-1} (unit lower), stored for i > j.
    alignas(64) double Mi[D][D][L];
    BC_UNROLL for (int i = 1; i < D; ++i) {
      BC_UNROLL for (int j = 0; j < i; ++j) {
        BC_LANES_LOOP {
          double s = -Lf[i][j][l];
          BC_UNROLL for (int k = j + 1; k < i; ++k) s -= Lf[i][k][l] * Mi[k][j][l];
          Mi[i][j][l] = s;
        }
      }
    }
    const double cond_bound = FastGramConditionBound(D, t);
    alignas(64) double trace_inv[L];
    BC_LANES_LOOP {
      double trace = 0.0;
      BC_UNROLL for (int i = 0; i < D; ++i) trace += g.G[Gi(i, i)][l];
      double ti = 0.0;
      BC_UNROLL for (int k = 0; k < D; ++k) {
        double row = 1.0;  // Mi[k][k] = 1
        BC_UNROLL for (int j = 0; j < k; ++j) row += Mi[k][j][l] * Mi[k][j][l];
        ti += row * rinv[k][l];
      }
      trace_inv[l] = ti;
      ok[l] = ok[l] && (trace * ti < cond_bound);
    }
    // theta^T = Mi^T D^{-1} Mi S^T, row r of theta at a time.
    alignas(64) double th[N][D][L];
    BC_UNROLL for (int r = 0; r < N; ++r) {
      alignas(64) double y[D][L];
      BC_UNROLL for (int k = 0; k < D; ++k) {
        BC_LANES_LOOP {
          double s = g.S[r][k][l];
          BC_UNROLL for (int j = 0; j < k; ++j) s += Mi[k][j][l] * g.S[r][j][l];
          y[k][l] = s * rinv[k][l];
        }
      }
      BC_UNROLL for (int c = 0; c < D; ++c) {
        BC_LANES_LOOP {
          double s = y[c][l];
          BC_UNROLL for (int k = c + 1; k < D; ++k) s += Mi[k][c][l] * y[k][l];
          th[r][c][l] = s;
        }
      }
    }
    // R = [Bbar, Abar Bbar, ..., Abar^{K-1} Bbar] (N x P), Ak = Abar^K.
    alignas(64) double R[N][P][L];
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int c = 0; c < M; ++c) BC_LANES_LOOP { R[i][c][l] = th[i][N + c][l]; }
    }
    BC_UNROLL for (int q = 1; q < K; ++q) {
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int c = 0; c < M; ++c) {
          BC_LANES_LOOP {
            double s = 0.0;
            BC_UNROLL for (int j = 0; j < N; ++j) s += th[i][j][l] * R[j][(q - 1) * M + c][l];
            R[i][q * M + c][l] = s;
          }
        }
      }
    }
    alignas(64) double Ak[N][N][L];
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < N; ++j) BC_LANES_LOOP { Ak[i][j][l] = th[i][j][l]; }
    }
    BC_UNROLL for (int q = 1; q < K; ++q) {
      alignas(64) double tmp[N][N][L];
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int j = 0; j < N; ++j) {
          BC_LANES_LOOP {
            double s = 0.0;
            BC_UNROLL for (int k = 0; k < N; ++k) s += Ak[i][k][l] * th[k][j][l];
            tmp[i][j][l] = s;
          }
        }
      }
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int j = 0; j < N; ++j) BC_LANES_LOOP { Ak[i][j][l] = tmp[i][j][l]; }
      }
    }
    // Modified Gram-Schmidt on the rows of R: R = T Q, T lower triangular, Q Q^T = I.
    alignas(64) double Q[N][P][L];
    alignas(64) double T[N][N][L];
    alignas(64) double Ti[N][N][L];  // T^{-1} (lower), diagonal set during MGS
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int p = 0; p < P; ++p) BC_LANES_LOOP { Q[i][p][l] = R[i][p][l]; }
      BC_UNROLL for (int j = 0; j < i; ++j) {
        BC_LANES_LOOP {
          double c = 0.0;
          BC_UNROLL for (int p = 0; p < P; ++p) c += Q[j][p][l] * Q[i][p][l];
          T[i][j][l] = c;
          BC_UNROLL for (int p = 0; p < P; ++p) Q[i][p][l] -= c * Q[j][p][l];
        }
      }
      BC_LANES_LOOP {
        double s = 0.0;
        BC_UNROLL for (int p = 0; p < P; ++p) s += Q[i][p][l] * Q[i][p][l];
        const double nrm = std::sqrt(s);
        T[i][i][l] = nrm;
        ok[l] = ok[l] && (nrm > 0.0);
        const double inv = 1.0 / nrm;
        Ti[i][i][l] = inv;
        BC_UNROLL for (int p = 0; p < P; ++p) Q[i][p][l] *= inv;
      }
    }
    // Ti = T^{-1} (lower), certificate ||R||_F ||T^{-1}||_F < bound.
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < i; ++j) {
        BC_LANES_LOOP {
          double s = 0.0;
          BC_UNROLL for (int k = j; k < i; ++k) s += T[i][k][l] * Ti[k][j][l];
          Ti[i][j][l] = -s * Ti[i][i][l];
        }
      }
    }
    const double reach_bound =
        std::min(kFastReachConditionLimit,
                 1.0 / (2.0 * std::max(N, P) * std::numeric_limits<double>::epsilon()));
    BC_LANES_LOOP {
      double rf = 0.0, tf = 0.0;
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int p = 0; p < P; ++p) rf += R[i][p][l] * R[i][p][l];
        BC_UNROLL for (int j = 0; j <= i; ++j) tf += Ti[i][j][l] * Ti[i][j][l];
      }
      ok[l] = ok[l] && (rf * tf < reach_bound * reach_bound);
    }
    // gain = Q^T (T^{-1} Ak).
    alignas(64) double Y[N][N][L];
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < N; ++j) {
        BC_LANES_LOOP {
          double s = 0.0;
          BC_UNROLL for (int k = 0; k <= i; ++k) s += Ti[i][k][l] * Ak[k][j][l];
          Y[i][j][l] = s;
        }
      }
    }
    BC_UNROLL for (int p = 0; p < P; ++p) {
      BC_UNROLL for (int j = 0; j < N; ++j) {
        BC_LANES_LOOP {
          double s = 0.0;
          BC_UNROLL for (int i = 0; i < N; ++i) s += Q[i][p][l] * Y[i][j][l];
          g.gain[p][j][l] = s;
        }
      }
    }
    if (plan_.need_noise_corr) {  // lambda_low is used only by estimation-error curves
      BC_LANES_LOOP {
        if (ok[l]) g.lam_low[l] = std::max(g.lam_low[l], 1.0 / trace_inv[l]);
      }
    }
    bool lane0_exact = false;
    for (int l = 0; l < L; ++l) {
      if (ok[l]) continue;
      Eigen::MatrixXd Gd(D, D), Sd(N, D);
      LaneGram(g, l, Gd, Sd);
      const ThetaEstimate est = EstimateTheta(Gd, Sd, t);
      g.lam_low[l] = std::max(g.lam_low[l], est.lambda_min_lower);
      const Eigen::MatrixXd gain = DeadbeatGain(est.theta.leftCols(N), est.theta.rightCols(M), K);
      BC_UNROLL for (int p = 0; p < P; ++p) {
        BC_UNROLL for (int j = 0; j < N; ++j) g.gain[p][j][l] = gain(p, j);
      }
      if (l < g.active && sinks_.fallbacks != nullptr) sinks_.fallbacks->fetch_add(1);
      if (l == 0) {
        lane0_exact = true;
        theta0_ = est.theta;
      }
    }
    if (trajectory_ != nullptr && !lane0_exact) {
      theta0_.resize(N, D);
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int j = 0; j < D; ++j) theta0_(i, j) = th[i][j][0];
      }
    }
  }

  void BlockStart(Group& g, std::int64_t tau) {
    const bool learn = plan_.learning && tau >= 1;
    if (learn) LearnGain(g);
    const double D2 = plan_.D * plan_.D;
    alignas(64) double n2[L];
    BC_LANES { n2[l] = 0.0; }
    BC_UNROLL for (int r = 0; r < P; ++r) {
      BC_LANES {
        double acc = 0.0;
        BC_UNROLL for (int j = 0; j < N; ++j) acc = std::fma(g.gain[r][j][l], g.x[j][l], acc);
        g.ubar[r][l] = -acc;
        n2[l] = std::fma(g.ubar[r][l], g.ubar[r][l], n2[l]);
      }
    }
    BC_LANES {
      const double s = n2[l] > D2 ? plan_.D / std::sqrt(n2[l]) : 1.0;
      BC_UNROLL for (int r = 0; r < P; ++r) g.ubar[r][l] *= s;
    }
    if (trajectory_ != nullptr) {
      BlockRecord rec;
      rec.tau = tau;
      rec.x.resize(N);
      BC_UNROLL for (int i = 0; i < N; ++i) rec.x(i) = g.x[i][0];
      if (learn) {
        rec.A_bar = theta0_.leftCols(N);
        rec.B_bar = theta0_.rightCols(M);
      } else {
        rec.A_bar = plan_.A_first;
        rec.B_bar = plan_.B_first;
      }
      rec.u_bar.resize(P);
      BC_UNROLL for (int r = 0; r < P; ++r) rec.u_bar(r) = g.ubar[r][0];
      trajectory_->OnBlock(rec);
    }
  }

  void EmitV(const double (&v)[M][L]) {
    vlane0_.resize(M);
    BC_UNROLL for (int i = 0; i < M; ++i) vlane0_(i) = v[i][0];
  }

  void EmitStep(const Group& g, std::int64_t t, const double (&u)[M][L], const double (&w)[N][L],
                const double (&xn)[N][L]) {
    StepRecord r;
    r.t = t;
    r.x.resize(N);
    r.w.resize(N);
    r.x_next.resize(N);
    r.u.resize(M);
    BC_UNROLL for (int i = 0; i < N; ++i) r.x(i) = g.x[i][0], r.w(i) = w[i][0], r.x_next(i) = xn[i][0];
    BC_UNROLL for (int i = 0; i < M; ++i) r.u(i) = u[i][0];
    if (plan_.controlled) r.v = vlane0_;
    trajectory_->OnStep(r);
  }

  const Plan& plan_;
  Sinks& sinks_;
  TrajectorySink* trajectory_;
  double A_[N][N], B_[N][M], LW_[N][N], gfix_[P][N];
  std::uint32_t key0_ = 0, key1_ = 0;
  std::size_t ncurves_ = 0;
  Eigen::MatrixXd theta0_;
  Eigen::VectorXd vlane0_;
};

#undef BC_LANES
#undef BC_LANES_LOOP
#undef BC_UNROLL

}  // namespace boundcheck::sim::detail
