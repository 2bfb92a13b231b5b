// The lane kernel: 16 trials ("lanes") in lockstep, every per-trial quantity a
// pack of 16 lanes (lib/sim/detail/lanes.h, explicit AVX-512 when available), sizes given
// by Dims (lib/sim/detail/lane_dims.h). This file is the one source of both variants:
// lib/sim/detail/kernel_fixed.h includes it with loops unrolled for compile-time sizes,
// lib/sim/detail/kernel_runtime.h with plain loops for run-time sizes; each variant lives
// in its own namespace, so the two are distinct templates. Include only from those
// two headers (no include guard, no includes: the includer provides both, and
// BC_UNROLL).
//
// The arithmetic of one lane is the arithmetic of the general kernel (same
// variates bit for bit, same fma order for the plant step, the Gram sums and the
// saturation; the same certified fast formulas for the estimate and the gain at
// block starts, which fall back, per lane, to the exact routines when a
// certificate fails: rank-deficient or ill-conditioned G or R):
//   estimate, d <= 3: adjugate of G with Kahan 2x2 minors, one division;
//             d >= 4: unpivoted LDL^T of G;
//             t < d (G singular): unpivoted LDL^T of K = Z Z^T from the t kept samples;
//   gain, n = kappa m <= 2 (R square): adjugate of R, one division;
//         otherwise: modified Gram-Schmidt on the rows of R.
// (Certificates: lib/sim/estimator.h and docs/simulator.md.) Lanes never
// interact: a lane's numbers depend only on its own data, never on which other
// lanes share the group or take a fallback, so results are bit-identical across
// thread counts and shards. Every multiply-add is an explicit Fma (or has no add
// after the product), so the compiler's contraction choices (GCC contracts by
// default in C++) cannot differ between the unrolled and the looped variant, nor
// between the instruction sets (lib/sim/detail/lanes.h); the kernel files compile with
// -ffp-contract=off besides (cmake/BoundcheckArch.cmake). (The one product it fused
// elsewhere is PackUniformSigned32's scaling by 2^-31, exact: fused or not, the same.)

#define BC_LANE_DIMS(dims)                                                           \
  const int N = (dims).n, M = (dims).m, K = (dims).kappa, D = (dims).d, P = (dims).P; \
  (void)N, (void)M, (void)K, (void)D, (void)P

template <class Dims>
class LaneKernel {
 public:
  static constexpr int kLanes = kFixedLanes;
  static constexpr int L = kLanes;
  static_assert(L == kPackLanes, "lane kernel: one pack per group");
  static constexpr int kN = Dims::kN, kM = Dims::kM, kD = Dims::kD, kP = Dims::kP;
  static constexpr int kNG = Dims::kNG;
  static constexpr int kBlocks = Dims::kBlocks;
  static constexpr int kS = kD - 1;  // samples kept while G is singular (t < d)

  static int Gi(const Dims& dims, int i, int j) { return i * dims.d - i * (i - 1) / 2 + (j - i); }
  static constexpr int Gi(int i, int j)
    requires Dims::kFixed
  {
    return i * Dims::d - i * (i - 1) / 2 + (j - i);
  }

  struct alignas(64) Group {
    Pd x[kN];
    Pd G[kNG];
    Pd S[kN][kD];
    Pd E[kN][kD];
    Pd gain[kP][kN];
    Pd ubar[kP];
    Pd lam_low;
    Pd max_u2;
    PackPhilox rng;
    std::int64_t first_trial = 0;
    int active = 0;
    std::int64_t t = 0;
    std::size_t grid_next = 0, tau_next = 0, control_next = 0;
    std::vector<std::int64_t> first;  // [curve * L + lane]
    std::vector<LaneMask> open;       // per curve: lanes without a violation so far
    // The first d - 1 samples (zs[s - 1] = Z_s = (X_{s-1}, U_{s-1}), xs[s - 1] = X_s):
    // while t < d, G_t is singular and the estimate is computed from them
    // (FastEstimate). Written by Step for t < d - 1, read only at such times.
    Pd zs[kS][kD];
    Pd xs[kS][kN];
  };

  LaneKernel(const Plan& plan, Sinks& sinks, TrajectorySink* trajectory)
      : plan_(plan), sinks_(sinks), trajectory_(trajectory), dims_(plan.n, plan.m, plan.kappa) {
    BC_LANE_DIMS(dims_);
    BOUNDCHECK_ASSERT(plan.n == N && plan.m == M && plan.kappa == K && N <= kN && M <= kM,
                      "LaneKernel: sizes");
    BOUNDCHECK_ASSERT(plan.layout.blocks <= kBlocks, "LaneKernel: words per step");
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < N; ++j) A_[i][j] = plan.A(i, j), LW_[i][j] = plan.L_W(i, j);
      BC_UNROLL for (int j = 0; j < M; ++j) B_[i][j] = plan.B(i, j);
      BC_UNROLL for (int j = 0; j < D; ++j) theta_star_[i][j] = plan.theta_star(i, j);
    }
    BC_UNROLL for (int r = 0; r < P; ++r) {
      BC_UNROLL for (int j = 0; j < N; ++j) gfix_[r][j] = plan.g_fixed.size() ? plan.g_fixed(r, j) : 0.0;
    }
    key0_ = static_cast<std::uint32_t>(plan.seed);
    key1_ = static_cast<std::uint32_t>(plan.seed >> 32);
    ncurves_ = plan.curves ? plan.curves->size() : 0;
  }

  const Dims& dims() const { return dims_; }

  void Start(Group& g, std::int64_t first_trial, std::int64_t lanes, const ChunkTables& tables) {
    BC_LANE_DIMS(dims_);
    g.first_trial = first_trial;
    g.active = static_cast<int>(lanes);
    alignas(64) std::uint64_t tlo[L], thi[L];
    for (int l = 0; l < L; ++l) {
      const std::uint64_t trial = static_cast<std::uint64_t>(first_trial + l);
      tlo[l] = static_cast<std::uint32_t>(trial);
      thi[l] = static_cast<std::uint32_t>(trial >> 32);
    }
    g.rng = PackPhilox(key0_, key1_, tlo, thi);
    BC_UNROLL for (int i = 0; i < N; ++i) g.x[i] = Splat(plan_.x0(i));
    const int ng = D * (D + 1) / 2;
    BC_UNROLL for (int i = 0; i < ng; ++i) g.G[i] = Zero();
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < D; ++j) g.S[i][j] = Zero(), g.E[i][j] = Zero();
    }
    BC_UNROLL for (int r = 0; r < P; ++r) {
      g.ubar[r] = Zero();
      BC_UNROLL for (int j = 0; j < N; ++j) g.gain[r][j] = Splat(gfix_[r][j]);
    }
    g.lam_low = Zero();
    g.max_u2 = Zero();
    g.t = 0;
    g.grid_next = 0;
    g.tau_next = 0;
    g.control_next = 0;
    g.first.assign(ncurves_ * L, -1);
    g.open.assign(ncurves_, kAllLanes);
    const Pd x2 = SquaredNorm(g);
    for (int c : plan_.state_curves) CheckSquared(g, c, x2, tables.Initial(c), 0);
    for (int c : plan_.tau_curves) CheckSquared(g, c, x2, tables.Initial(c), 0);
    RecordTime(g, x2);
    RecordTau(g, 0, x2);
  }

  // The random numbers of kDrawAhead steps are drawn first (independent work
  // that the CPU overlaps: the Box-Muller chains are long), then the steps run.
  static constexpr int kDrawAhead = 8;

  void Run(Group& g, std::int64_t t0, std::int64_t t1, const ChunkTables& tables) {
    Pd w[kDrawAhead][kN], v[kDrawAhead][kM];
    const int K = dims_.kappa;
    for (std::int64_t tb = t0; tb < t1; tb += kDrawAhead) {
      const int nb = static_cast<int>(std::min<std::int64_t>(kDrawAhead, t1 - tb));
      if (nb == kDrawAhead) {
        BC_UNROLL for (int b = 0; b < kDrawAhead; ++b) Draw(g, tb + b, w[b], v[b]);
      } else {
        for (int b = 0; b < nb; ++b) Draw(g, tb + b, w[b], v[b]);
      }
      for (int b = 0; b < nb; ++b) {
        const std::int64_t t = tb + b;
        const int k = static_cast<int>(t % K);
        if (k == 0 && plan_.controlled) BlockStart(g, t / K);
        Step(g, t, k, w[b], v[b], tables);
      }
    }
  }

  void Finish(Group& g) {
    const double* mu = Lanes(g.max_u2);
    for (int l = 0; l < g.active; ++l) {
      const std::size_t i = static_cast<std::size_t>(g.first_trial + l - sinks_.from);
      sinks_.max_control[i] = std::sqrt(mu[l]);
      for (std::size_t c = 0; c < ncurves_; ++c) sinks_.first_violation[c][i] = g.first[c * L + l];
    }
  }

  // ---- The certified fast formulas (public for tests and the general kernel) ----

  // Unpivoted LDL^T of the symmetric q x q matrix a(i, j) (read for i <= j):
  // rinv = 1 / the pivots, M = L^{-1} (unit lower triangular, Mi[i][j] for j < i),
  // *ti = tr(a^{-1}) = sum_k (M^T M)_kk / pivot_k. Returns the lanes whose pivots
  // are all > 0 (the others: garbage).
  template <class At>
  static LaneMask Ldl(int q, const At& a, Pd (&rinv)[kD], Pd (&Mi)[kD][kD], Pd* ti) {
    Pd Lf[kD][kD], piv[kD];
    LaneMask ok = kAllLanes;
    BC_UNROLL for (int j = 0; j < kD; ++j) {
      if (j >= q) break;
      Pd p = a(j, j);
      BC_UNROLL for (int k = 0; k < j; ++k) p = Fma(-(Lf[j][k] * Lf[j][k]), piv[k], p);
      piv[j] = p;
      ok &= Greater(p, Zero());
      rinv[j] = Splat(1.0) / p;
      BC_UNROLL for (int i = j + 1; i < kD; ++i) {
        if (i >= q) break;
        Pd r = a(j, i);
        BC_UNROLL for (int k = 0; k < j; ++k) r = Fma(-(Lf[i][k] * Lf[j][k]), piv[k], r);
        Lf[i][j] = r * rinv[j];
      }
    }
    BC_UNROLL for (int i = 1; i < kD; ++i) {
      if (i >= q) break;
      BC_UNROLL for (int j = 0; j < i; ++j) {
        Pd s = -Lf[i][j];
        BC_UNROLL for (int k = j + 1; k < i; ++k) s = Fma(-Lf[i][k], Mi[k][j], s);
        Mi[i][j] = s;
      }
    }
    *ti = Zero();
    BC_UNROLL for (int k = 0; k < kD; ++k) {
      if (k >= q) break;
      Pd row = Splat(1.0);
      BC_UNROLL for (int j = 0; j < k; ++j) row = Fma(Mi[k][j], Mi[k][j], row);
      *ti = Fma(row, rinv[k], *ti);
    }
    return ok;
  }

  // thetahat_t for 1 <= t < d, where G_t = Z^T Z (Z the t x d matrix of the samples
  // Z_s^T) is singular: with K = Z Z^T (t x t) nonsingular, G_t has rank t, its
  // nonzero eigenvalues are those of K, and the minimum-norm solution is
  // S G^+ = Xs^T K^{-1} Z (Xs the t x n matrix of the X_s^T). Certified as the
  // estimate for t >= d: pivots of K > 0 and tr(K) tr(K^{-1}) <
  // FastGramConditionBound(d, t), so that lambda_t(G) >= 1 / tr(K^{-1}) > 2
  // GramRankTolerance (tr K = tr G): the rank tolerance's rule gives rank t, and
  // this is the estimate EstimateTheta defines, up to rounding. Other lanes:
  // garbage (the exact routine decides). lam: 0 (G is singular).
  static LaneMask FewSamplesEstimate(const Dims& dims, const Group& g, std::int64_t t,
                                     Pd (&th)[kN][kD], Pd* lam) {
    BC_LANE_DIMS(dims);
    const int q = static_cast<int>(t);
    BOUNDCHECK_ASSERT(q >= 1 && q <= kS, "FewSamplesEstimate: 1 <= t < d");
    Pd ks[kD][kD];  // K = Z Z^T, upper triangle (capacity kD: Ldl's bound)
    Pd trace = Zero();
    BC_UNROLL for (int i = 0; i < kS; ++i) {
      if (i >= q) break;
      BC_UNROLL for (int j = i; j < kS; ++j) {
        if (j >= q) break;
        Pd s = g.zs[i][0] * g.zs[j][0];
        BC_UNROLL for (int c = 1; c < D; ++c) s = Fma(g.zs[i][c], g.zs[j][c], s);
        ks[i][j] = s;
      }
      trace = trace + ks[i][i];
    }
    Pd rinv[kD], Mi[kD][kD], ti;
    LaneMask ok = Ldl(q, [&](int i, int j) { return ks[i][j]; }, rinv, Mi, &ti);
    ok &= Less(trace * ti, Splat(FastGramConditionBound(D, t)));
    // theta = (M Xs)^T D^{-1} (M Z).
    Pd y[kS][kN], zt[kS][kD];
    BC_UNROLL for (int k = 0; k < kS; ++k) {
      if (k >= q) break;
      BC_UNROLL for (int r = 0; r < N; ++r) {
        Pd s = g.xs[k][r];
        BC_UNROLL for (int j = 0; j < k; ++j) s = Fma(Mi[k][j], g.xs[j][r], s);
        y[k][r] = s * rinv[k];
      }
      BC_UNROLL for (int c = 0; c < D; ++c) {
        Pd s = g.zs[k][c];
        BC_UNROLL for (int j = 0; j < k; ++j) s = Fma(Mi[k][j], g.zs[j][c], s);
        zt[k][c] = s;
      }
    }
    BC_UNROLL for (int r = 0; r < N; ++r) {
      BC_UNROLL for (int c = 0; c < D; ++c) {
        Pd s = y[0][r] * zt[0][c];
        BC_UNROLL for (int k = 1; k < kS; ++k) {
          if (k >= q) break;
          s = Fma(y[k][r], zt[k][c], s);
        }
        th[r][c] = s;
      }
    }
    if (lam != nullptr) *lam = Zero();
    return ok;
  }

  // thetahat_t (eqn:parameter-estimate) for every lane by the certified fast
  // formula; returns the lanes where the certificate holds (others: garbage).
  // lam: a lower bound on lambda_min(G) (1 / tr(G^{-1})) on those lanes.
  static LaneMask FastEstimate(const Dims& dims, const Group& g, std::int64_t t, Pd (&th)[kN][kD],
                               Pd* lam) {
    BC_LANE_DIMS(dims);
    if (t < D) return FewSamplesEstimate(dims, g, t, th, lam);
    const double cond_bound = FastGramConditionBound(D, t);
    constexpr double kMax = std::numeric_limits<double>::max();
    if (D == 2 || D == 3) {
      Pd adj[3][3], det, tradj, trace;
      LaneMask ok;
      if (D == 2) {
        const Pd a = g.G[Gi(dims, 0, 0)], b = g.G[Gi(dims, 0, 1)], c = g.G[Gi(dims, 1, 1)];
        adj[0][0] = c;
        adj[0][1] = adj[1][0] = -b;
        adj[1][1] = a;
        det = KahanDet(a, b, b, c);
        trace = a + c;
        tradj = trace;
        ok = Greater(a, Zero());
      } else {
        const Pd a = g.G[Gi(dims, 0, 0)], b = g.G[Gi(dims, 0, 1)], c = g.G[Gi(dims, 0, 2)];
        const Pd d = g.G[Gi(dims, 1, 1)], e = g.G[Gi(dims, 1, 2)], f = g.G[Gi(dims, 2, 2)];
        adj[0][0] = KahanDet(d, e, e, f);
        adj[0][1] = adj[1][0] = KahanDet(c, b, f, e);
        adj[0][2] = adj[2][0] = KahanDet(b, c, d, e);
        adj[1][1] = KahanDet(a, c, c, f);
        adj[1][2] = adj[2][1] = KahanDet(b, a, e, c);
        adj[2][2] = KahanDet(a, b, b, d);
        det = Fma(a, adj[0][0], Fma(b, adj[0][1], c * adj[0][2]));
        trace = a + d + f;
        tradj = adj[0][0] + adj[1][1] + adj[2][2];
        // Leading principal minors > 0 (Sylvester): G positive definite.
        ok = Greater(a, Zero()) & Greater(adj[2][2], Zero());
      }
      const Pd rdet = Splat(1.0) / det;
      // tr(G) tr(G^{-1}) = tr(G) tr(adj G) / det G.
      ok &= Greater(det, Zero()) & LessEq(det, Splat(kMax)) & LessEq(tradj, Splat(kMax)) &
            Less(trace * tradj * rdet, Splat(cond_bound));
      BC_UNROLL for (int r = 0; r < N; ++r) {
        BC_UNROLL for (int col = 0; col < D; ++col) {
          Pd s = g.S[r][0] * adj[0][col];
          BC_UNROLL for (int k = 1; k < D; ++k) s = Fma(g.S[r][k], adj[k][col], s);
          th[r][col] = s * rdet;
        }
      }
      if (lam != nullptr) *lam = det / tradj;
      return ok;
    }
    // Unpivoted LDL^T, M = L^{-1} (unit lower), theta^T = M^T D^{-1} M S^T.
    Pd rinv[kD], Mi[kD][kD], ti;
    LaneMask ok = Ldl(D, [&](int i, int j) { return g.G[Gi(dims, i, j)]; }, rinv, Mi, &ti);
    Pd trace = Zero();
    BC_UNROLL for (int i = 0; i < D; ++i) trace = trace + g.G[Gi(dims, i, i)];
    ok &= Less(trace * ti, Splat(cond_bound));
    BC_UNROLL for (int r = 0; r < N; ++r) {
      Pd y[kD];
      BC_UNROLL for (int k = 0; k < D; ++k) {
        Pd s = g.S[r][k];
        BC_UNROLL for (int j = 0; j < k; ++j) s = Fma(Mi[k][j], g.S[r][j], s);
        y[k] = s * rinv[k];
      }
      BC_UNROLL for (int c = 0; c < D; ++c) {
        Pd s = y[c];
        BC_UNROLL for (int k = c + 1; k < D; ++k) s = Fma(Mi[k][c], y[k], s);
        th[r][c] = s;
      }
    }
    if (lam != nullptr) *lam = Splat(1.0) / ti;
    return ok;
  }
  static LaneMask FastEstimate(const Group& g, std::int64_t t, Pd (&th)[kN][kD], Pd* lam)
    requires Dims::kFixed
  {
    return FastEstimate(Dims(), g, t, th, lam);
  }

  // g(Abar, Bbar) = R^+ Abar^K from theta = [Abar, Bbar] for every lane;
  // returns the lanes where the certificate ||R||_F ||R^+||_F < bound holds.
  static LaneMask FastGain(const Dims& dims, const Pd (&th)[kN][kD], Pd (&gain)[kP][kN]) {
    BC_LANE_DIMS(dims);
    // R = [Bbar, Abar Bbar, ..., Abar^{K-1} Bbar] (N x P), Ak = Abar^K.
    Pd R[kN][kP];
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int c = 0; c < M; ++c) R[i][c] = th[i][N + c];
    }
    BC_UNROLL for (int q = 1; q < K; ++q) {
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int c = 0; c < M; ++c) {
          Pd s = th[i][0] * R[0][(q - 1) * M + c];
          BC_UNROLL for (int j = 1; j < N; ++j) s = Fma(th[i][j], R[j][(q - 1) * M + c], s);
          R[i][q * M + c] = s;
        }
      }
    }
    Pd Ak[kN][kN];
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < N; ++j) Ak[i][j] = th[i][j];
    }
    BC_UNROLL for (int q = 1; q < K; ++q) {
      Pd tmp[kN][kN];
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int j = 0; j < N; ++j) {
          Pd s = Ak[i][0] * th[0][j];
          BC_UNROLL for (int k = 1; k < N; ++k) s = Fma(Ak[i][k], th[k][j], s);
          tmp[i][j] = s;
        }
      }
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int j = 0; j < N; ++j) Ak[i][j] = tmp[i][j];
      }
    }
    const double reach_bound =
        std::min(kFastReachConditionLimit,
                 1.0 / (2.0 * std::max(N, P) * std::numeric_limits<double>::epsilon()));
    constexpr double kMax = std::numeric_limits<double>::max();
    if (N == P && N == 1) {
      const Pd rinv = Splat(1.0) / R[0][0];
      gain[0][0] = Ak[0][0] * rinv;
      // ||R||_F ||R^{-1}||_F = 1: only R != 0 and finite are needed.
      return Less(Abs(R[0][0]) * Abs(rinv), Splat(reach_bound));
    }
    if (N == P && N == 2) {
      const Pd det = KahanDet(R[0][0], R[0][1], R[1][0], R[1][1]);
      const Pd rdet = Splat(1.0) / det;
      const Pd adj[2][2] = {{R[1][1], -R[0][1]}, {-R[1][0], R[0][0]}};
      BC_UNROLL for (int p = 0; p < 2; ++p) {
        BC_UNROLL for (int j = 0; j < 2; ++j) {
          gain[p][j] = Fma(adj[p][0], Ak[0][j], adj[p][1] * Ak[1][j]) * rdet;
        }
      }
      // ||R^{-1}||_F = ||adj R||_F / |det R| = ||R||_F / |det R|.
      Pd rf = Zero();
      BC_UNROLL for (int i = 0; i < 2; ++i) {
        BC_UNROLL for (int j = 0; j < 2; ++j) rf = Fma(R[i][j], R[i][j], rf);
      }
      return LessEq(Abs(det), Splat(kMax)) & Less(rf * Abs(rdet), Splat(reach_bound));
    }
    // Modified Gram-Schmidt on the rows of R: R = T Q, T lower triangular,
    // Q Q^T = I, R^+ = Q^T T^{-1}.
    Pd Q[kN][kP], T[kN][kN], Ti[kN][kN];
    LaneMask ok = kAllLanes;
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int p = 0; p < P; ++p) Q[i][p] = R[i][p];
      BC_UNROLL for (int j = 0; j < i; ++j) {
        Pd c = Q[j][0] * Q[i][0];
        BC_UNROLL for (int p = 1; p < P; ++p) c = Fma(Q[j][p], Q[i][p], c);
        T[i][j] = c;
        BC_UNROLL for (int p = 0; p < P; ++p) Q[i][p] = Fma(-c, Q[j][p], Q[i][p]);
      }
      Pd s = Q[i][0] * Q[i][0];
      BC_UNROLL for (int p = 1; p < P; ++p) s = Fma(Q[i][p], Q[i][p], s);
      const Pd nrm = Sqrt(s);
      T[i][i] = nrm;
      ok &= Greater(nrm, Zero());
      const Pd inv = Splat(1.0) / nrm;
      Ti[i][i] = inv;
      BC_UNROLL for (int p = 0; p < P; ++p) Q[i][p] = Q[i][p] * inv;
    }
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < i; ++j) {
        Pd s = T[i][j] * Ti[j][j];
        BC_UNROLL for (int k = j + 1; k < i; ++k) s = Fma(T[i][k], Ti[k][j], s);
        Ti[i][j] = -s * Ti[i][i];
      }
    }
    Pd rf = Zero(), tf = Zero();
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int p = 0; p < P; ++p) rf = Fma(R[i][p], R[i][p], rf);
      BC_UNROLL for (int j = 0; j <= i; ++j) tf = Fma(Ti[i][j], Ti[i][j], tf);
    }
    ok &= Less(rf * tf, Splat(reach_bound * reach_bound));
    // gain = Q^T (T^{-1} Ak).
    Pd Y[kN][kN];
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < N; ++j) {
        Pd s = Ti[i][0] * Ak[0][j];
        BC_UNROLL for (int k = 1; k <= i; ++k) s = Fma(Ti[i][k], Ak[k][j], s);
        Y[i][j] = s;
      }
    }
    BC_UNROLL for (int p = 0; p < P; ++p) {
      BC_UNROLL for (int j = 0; j < N; ++j) {
        Pd s = Q[0][p] * Y[0][j];
        BC_UNROLL for (int i = 1; i < N; ++i) s = Fma(Q[i][p], Y[i][j], s);
        gain[p][j] = s;
      }
    }
    return ok;
  }
  static LaneMask FastGain(const Pd (&th)[kN][kD], Pd (&gain)[kP][kN])
    requires Dims::kFixed
  {
    return FastGain(Dims(), th, gain);
  }

  // Lanes of the group that are real trials of this range (the others pad it).
  static LaneMask ActiveLanes(const Group& g) {
    return g.active >= L ? kAllLanes : ((1u << g.active) - 1u);
  }

  // The estimation-error check of curve c at g.t with bound b for every open lane.
  void CheckTheta(Group& g, int c, double b) {
    BC_LANE_DIMS(dims_);
    if (b == std::numeric_limits<double>::infinity()) return;
    const LaneMask open = g.open[c];
    if (open == 0) return;
    Pd ef2 = Zero();
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < D; ++j) ef2 = Fma(g.E[i][j], g.E[i][j], ef2);
    }
    // Certified: ||thetahat - theta*|| <= ||E||_F / lambda_low <= b (1 - 1e-9).
    const Pd lim = Splat(b) * g.lam_low * kCertificateMargin;
    const LaneMask cert = b >= 0.0 ? (Greater(g.lam_low, Zero()) & LessEq(ef2, lim * lim)) : 0u;
    const LaneMask need = open & ~cert & ActiveLanes(g);
    if (need == 0) return;
    Pd err, lam;
    ExactErrors(g, need, &err, &lam, &b);
    g.lam_low = Select(need, Max(g.lam_low, lam), g.lam_low);
    Violate(g, c, need & NotLessEq(err, Splat(b)), g.t);
  }

  // ||thetahat_t - theta_*|| (spectral norm) and a lower bound on lambda_min(G_t)
  // for the lanes in `want` (others: unspecified): the fast estimate where
  // certified, EstimateTheta otherwise. With `decide` (n >= 3 only): a lane whose
  // Frobenius norm F decides the comparison with *decide (F (1 + 1e-12) <= b, or
  // F / sqrt(min(n, d)) (1 - 1e-12) > b; ||.||_F / sqrt(rank) <= ||.||_2 <= ||.||_F)
  // gets that bound instead of the spectral norm: a value on the same side of b.
  void ExactErrors(const Group& g, LaneMask want, Pd* err, Pd* lam, const double* decide = nullptr) const {
    BC_LANE_DIMS(dims_);
    Pd th[kN][kD];
    LaneMask ok = FastEstimate(dims_, g, g.t, th, lam);
    Pd dm[kN][kD];
    BC_UNROLL for (int i = 0; i < N; ++i) {
      BC_UNROLL for (int j = 0; j < D; ++j) dm[i][j] = th[i][j] - Splat(theta_star_[i][j]);
    }
    if (N == 1) {
      Pd s = Zero();
      BC_UNROLL for (int j = 0; j < D; ++j) s = Fma(dm[0][j], dm[0][j], s);
      *err = Sqrt(s);
    } else if (N == 2) {
      // lambda_max of the 2x2 matrix dm dm^T in closed form.
      Pd p00 = Zero(), p01 = Zero(), p11 = Zero();
      BC_UNROLL for (int j = 0; j < D; ++j) {
        p00 = Fma(dm[0][j], dm[0][j], p00);
        p01 = Fma(dm[0][j], dm[1][j], p01);
        p11 = Fma(dm[1][j], dm[1][j], p11);
      }
      // h + sqrt(dd^2 + p01^2) with h = (p00 + p11) / 2 in one fma (what GCC's
      // contraction made of the written h + ...; explicit since the kernel files
      // compile with -ffp-contract=off, cmake/BoundcheckArch.cmake).
      const Pd dd = (p00 - p11) * 0.5;
      *err = Sqrt(Fma(p00 + p11, Splat(0.5), Sqrt(Fma(dd, dd, p01 * p01))));
    } else {
      *err = Zero();
      // sqrt(lambda_max(dm dm^T)) per lane (the eigenvalue is backward stable:
      // relative error ~ eps, as the SVD's).
      Pd P2[kN][kN];
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int j = 0; j <= i; ++j) {
          Pd s = dm[i][0] * dm[j][0];
          BC_UNROLL for (int k = 1; k < D; ++k) s = Fma(dm[i][k], dm[j][k], s);
          P2[i][j] = s;
        }
      }
      LaneMask spectral = ok & want;
      if (decide != nullptr) {
        constexpr double kRel = 1e-12;  // >> the rounding of F (~d eps)
        Pd f2 = Zero();
        BC_UNROLL for (int i = 0; i < N; ++i) f2 = f2 + P2[i][i];
        const double b2 = *decide * *decide;
        const LaneMask below = LessEq(f2 * ((1.0 + kRel) * (1.0 + kRel)), Splat(b2));
        const LaneMask above =
            Greater(f2 * ((1.0 - kRel) * (1.0 - kRel) / std::min(N, D)), Splat(b2)) & ~below;
        *err = Select(below, Sqrt(f2), Select(above, Sqrt(f2 * (1.0 / std::min(N, D))), *err));
        if (*decide >= 0.0) spectral &= ~(below | above);
      }
      for (int l = 0; l < L; ++l) {
        if (!(spectral >> l & 1u)) continue;
        double Pl[kN * kN];
        for (int i = 0; i < N; ++i) {
          for (int j = 0; j <= i; ++j) Pl[i * N + j] = Pl[j * N + i] = Lanes(P2[i][j])[l];
        }
        Lanes(*err)[l] = SqrtLargestEigenvalue(Pl, N);
      }
    }
    ok &= LessEq(*err, Splat(std::numeric_limits<double>::max()));  // overflow: exact routine
    const LaneMask exact = want & ~ok;
    for (int l = 0; l < L; ++l) {
      if (!((exact >> l) & 1u)) continue;
      Eigen::MatrixXd Gd(D, D), Sd(N, D);
      LaneGram(g, l, Gd, Sd);
      double lam_l = 0.0;
      Lanes(*err)[l] = EstimationError(Gd, Sd, g.t, plan_.theta_star, &lam_l);
      Lanes(*lam)[l] = lam_l;
    }
  }

  void LaneGram(const Group& g, int l, Eigen::MatrixXd& G, Eigen::MatrixXd& S) const {
    BC_LANE_DIMS(dims_);
    for (int i = 0; i < D; ++i) {
      for (int j = i; j < D; ++j) G(i, j) = G(j, i) = Lanes(g.G[Gi(dims_, i, j)])[l];
    }
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < D; ++j) S(i, j) = Lanes(g.S[i][j])[l];
    }
  }

  // thetabar_tau and ubar_tau = sat_D(-g(thetabar_tau) X) for every lane at the
  // start of block tau (t = g.t = kappa tau); emits the block of lane 0.
  void BlockStart(Group& g, std::int64_t tau) {
    BC_LANE_DIMS(dims_);
    const bool learn = plan_.learning && tau >= 1;
    if (learn) LearnGain(g);
    Pd n2 = Zero();
    BC_UNROLL for (int r = 0; r < P; ++r) {
      Pd acc = Zero();
      BC_UNROLL for (int j = 0; j < N; ++j) acc = Fma(g.gain[r][j], g.x[j], acc);
      g.ubar[r] = -acc;
      n2 = Fma(g.ubar[r], g.ubar[r], n2);
    }
    const LaneMask sat = Greater(n2, Splat(plan_.D * plan_.D));
    if (sat != 0) {
      const Pd s = Select(sat, Splat(plan_.D) / Sqrt(n2), Splat(1.0));
      BC_UNROLL for (int r = 0; r < P; ++r) g.ubar[r] = Select(sat, g.ubar[r] * s, g.ubar[r]);
    }
    if (trajectory_ != nullptr) {
      BlockRecord rec;
      rec.tau = tau;
      rec.x.resize(N);
      for (int i = 0; i < N; ++i) rec.x(i) = Lanes(g.x[i])[0];
      if (learn) {
        rec.A_bar = theta0_.leftCols(N);
        rec.B_bar = theta0_.rightCols(M);
      } else {
        rec.A_bar = plan_.A_first;
        rec.B_bar = plan_.B_first;
      }
      rec.u_bar.resize(P);
      for (int r = 0; r < P; ++r) rec.u_bar(r) = Lanes(g.ubar[r])[0];
      trajectory_->OnBlock(rec);
    }
  }

  // ||thetahat_t - theta_*|| of every active lane at a t-grid time (NaN at t = 0).
  void GridErrors(Group& g, Pd* err) {
    *err = Splat(std::numeric_limits<double>::quiet_NaN());
    if (g.t == 0) return;
    // The active lanes (padding lanes are dropped; the grid is common to all
    // trials, so the update below does not depend on the group's make-up).
    const LaneMask active = ActiveLanes(g);
    Pd lam;
    ExactErrors(g, active, err, &lam);
    g.lam_low = Select(active, Max(g.lam_low, lam), g.lam_low);
  }

 private:
  Pd SquaredNorm(const Group& g) const {
    const int N = dims_.n;
    Pd s = Zero();
    BC_UNROLL for (int i = 0; i < N; ++i) s = Fma(g.x[i], g.x[i], s);
    return s;
  }

  // Marks lanes still open whose squared value exceeds bsq (or is NaN).
  static void Violate(Group& g, int c, LaneMask viol, std::int64_t when) {
    viol &= g.open[c];
    if (viol == 0) return;
    g.open[c] &= ~viol;
    for (int l = 0; l < L; ++l) {
      if ((viol >> l) & 1u) g.first[static_cast<std::size_t>(c) * L + l] = when;
    }
  }

  static void CheckSquared(Group& g, int c, Pd x2, double bsq, std::int64_t when) {
    Violate(g, c, NotLessEq(x2, Splat(bsq)), when);
  }

  // W_t and V_t of step t for every lane (V only when controlled).
  BC_PACK_INLINE void Draw(const Group& g, std::int64_t t, Pd* w, Pd* v) const {
    BC_LANE_DIMS(dims_);
    const int pairs = (N + 1) / 2;
    const int w_words = 3 * pairs;
    Pu words[4 * kBlocks];
    const std::uint32_t c0 = CounterWord0(t);
    const int nb = plan_.layout.blocks;
    BC_UNROLL for (int j = 0; j < kBlocks; ++j) {
      if (j < nb) g.rng.Block(c0, CounterWord1(t, static_cast<std::uint32_t>(j)), &words[4 * j]);
    }
    if (plan_.no_w) {
      BC_UNROLL for (int i = 0; i < N; ++i) w[i] = Zero();
    } else {
      Pd z[kN + 1];
      BC_UNROLL for (int p = 0; p < pairs; ++p) {
        PackBoxMuller(words[3 * p], words[3 * p + 1], words[3 * p + 2], &z[2 * p], &z[2 * p + 1]);
      }
      BC_UNROLL for (int i = 0; i < N; ++i) {
        Pd acc = Zero();
        BC_UNROLL for (int j = 0; j <= i; ++j) acc = Fma(LW_[i][j], z[j], acc);
        w[i] = acc;
      }
      if (plan_.student_t) {
        for (int l = 0; l < L; ++l) {
          const double f = StudentTFactor(TrialStream(plan_.seed, g.first_trial + l), t, plan_.dof);
          for (int i = 0; i < N; ++i) Lanes(w[i])[l] *= f;
        }
      }
    }
    if (!plan_.controlled) return;
    if (plan_.no_v) {
      BC_UNROLL for (int i = 0; i < M; ++i) v[i] = Zero();
    } else if (M == 1) {
      v[0] = PackExcitationM1(words[w_words], plan_.C);
    } else if (M == 2) {
      PackExcitationM2(words[w_words], words[w_words + 1], plan_.C, &v[0], &v[1]);
    } else {
      // m >= 3 (a direction and u^{1/m}): the scalar routine lane by lane.
      for (int l = 0; l < L; ++l) {
        std::uint32_t lw[4 * kBlocks];
        for (int k = 0; k < 4 * nb; ++k) lw[k] = static_cast<std::uint32_t>(LanesU(words[k])[l]);
        double vl[kM];
        ExcitationFromWords(lw, plan_.layout, plan_.C, vl);
        for (int i = 0; i < M; ++i) Lanes(v[i])[l] = vl[i];
      }
    }
  }

  // One plant step from X_t to X_{t+1} with the drawn W_t, V_t, then the checks.
  BC_PACK_INLINE void Step(Group& g, std::int64_t t, int k, const Pd* w, const Pd* v, const ChunkTables& tables) {
    BC_LANE_DIMS(dims_);
    Pd u[kM];
    if (plan_.controlled) {
      const int off = (K - 1 - k) * M;
      BC_UNROLL for (int i = 0; i < M; ++i) u[i] = g.ubar[off + i] + v[i];
    } else {
      BC_UNROLL for (int i = 0; i < M; ++i) u[i] = Zero();
    }
    {
      Pd s = Zero();
      BC_UNROLL for (int i = 0; i < M; ++i) s = Fma(u[i], u[i], s);
      g.max_u2 = Max(g.max_u2, s);
    }
    if (sinks_.control != nullptr) [[unlikely]] RecordControl(g, t, u);
    Pd xn[kN];
    BC_UNROLL for (int i = 0; i < N; ++i) {
      Pd acc = w[i];
      BC_UNROLL for (int j = 0; j < N; ++j) acc = Fma(A_[i][j], g.x[j], acc);
      BC_UNROLL for (int j = 0; j < M; ++j) acc = Fma(B_[i][j], u[j], acc);
      xn[i] = acc;
    }
    if (plan_.need_gram) {
      Pd z[kD];
      BC_UNROLL for (int i = 0; i < N; ++i) z[i] = g.x[i];
      BC_UNROLL for (int i = 0; i < M; ++i) z[N + i] = u[i];
      BC_UNROLL for (int j = 0; j < D; ++j) {
        BC_UNROLL for (int i = 0; i <= j; ++i) g.G[Gi(dims_, i, j)] = Fma(z[i], z[j], g.G[Gi(dims_, i, j)]);
      }
      BC_UNROLL for (int i = 0; i < N; ++i) {
        BC_UNROLL for (int j = 0; j < D; ++j) g.S[i][j] = Fma(xn[i], z[j], g.S[i][j]);
      }
      if (t < D - 1) [[unlikely]] {
        BC_UNROLL for (int j = 0; j < D; ++j) g.zs[t][j] = z[j];
        BC_UNROLL for (int i = 0; i < N; ++i) g.xs[t][i] = xn[i];
      }
      if (plan_.need_noise_corr) {
        BC_UNROLL for (int i = 0; i < N; ++i) {
          BC_UNROLL for (int j = 0; j < D; ++j) g.E[i][j] = Fma(w[i], z[j], g.E[i][j]);
        }
      }
    }
    if (trajectory_ != nullptr) EmitStep(g, t, u, v, w, xn);
    BC_UNROLL for (int i = 0; i < N; ++i) g.x[i] = xn[i];
    g.t = t + 1;
    const Pd x2 = SquaredNorm(g);
    for (int c : plan_.state_curves) CheckSquared(g, c, x2, tables.AtTime(c, g.t), g.t);
    for (int c : plan_.theta_curves) CheckTheta(g, c, tables.AtTime(c, g.t));
    RecordTime(g, x2);
    if (g.t % K == 0) {
      const std::int64_t tau = g.t / K;
      for (int c : plan_.tau_curves) CheckSquared(g, c, x2, tables.AtTau(c, tau), tau);
      RecordTau(g, tau, x2);
    }
  }

  void RecordTime(Group& g, Pd x2) {
    if (g.grid_next >= plan_.t_grid.size() || plan_.t_grid[g.grid_next] != g.t) return;
    const Pd xn = Sqrt(x2);
    Pd err = Splat(std::numeric_limits<double>::quiet_NaN());
    if (sinks_.estimation_error != nullptr) GridErrors(g, &err);
    for (int l = 0; l < g.active; ++l) {
      const std::size_t slot = sinks_.GridSlot(g.grid_next, g.first_trial + l);
      sinks_.state_norm[slot] = Lanes(xn)[l];
      if (sinks_.estimation_error != nullptr) sinks_.estimation_error[slot] = Lanes(err)[l];
    }
    ++g.grid_next;
  }

  void RecordControl(Group& g, std::int64_t t, const Pd* u) {
    BC_LANE_DIMS(dims_);
    if (g.control_next >= plan_.control_times.size() || plan_.control_times[g.control_next] != t) return;
    for (int l = 0; l < g.active; ++l) {
      for (int j = 0; j < M; ++j) {
        sinks_.control[sinks_.GridSlot(g.control_next * M + j, g.first_trial + l)] = Lanes(u[j])[l];
      }
    }
    ++g.control_next;
  }

  void RecordTau(Group& g, std::int64_t tau, Pd x2) {
    if (g.tau_next >= plan_.tau_grid.size() || plan_.tau_grid[g.tau_next] != tau) return;
    const Pd xn = Sqrt(x2);
    for (int l = 0; l < g.active; ++l) {
      sinks_.subsampled_norm[sinks_.GridSlot(g.tau_next, g.first_trial + l)] = Lanes(xn)[l];
    }
    ++g.tau_next;
  }

  // thetabar_tau = thetahat_t and g(Abar, Bbar) for every lane (t = g.t = kappa tau >= kappa).
  void LearnGain(Group& g) {
    BC_LANE_DIMS(dims_);
    const std::int64_t t = g.t;
    Pd th[kN][kD];
    Pd lam;
    const bool want_lam = plan_.need_noise_corr;  // lambda_low is used only by estimation-error curves
    LaneMask ok = FastEstimate(dims_, g, t, th, want_lam ? &lam : nullptr);
    ok &= FastGain(dims_, th, g.gain);
    if (want_lam) g.lam_low = Select(ok, Max(g.lam_low, lam), g.lam_low);
    bool lane0_exact = false;
    // Padding lanes (beyond g.active) keep the fast result: their numbers are dropped.
    const LaneMask bad = ~ok & ActiveLanes(g);
    if (bad != 0) {
      for (int l = 0; l < L; ++l) {
        if (!((bad >> l) & 1u)) continue;
        Eigen::MatrixXd Gd(D, D), Sd(N, D);
        LaneGram(g, l, Gd, Sd);
        const ThetaEstimate est = EstimateTheta(Gd, Sd, t);
        Lanes(g.lam_low)[l] = std::max(Lanes(g.lam_low)[l], est.lambda_min_lower);
        const Eigen::MatrixXd gain = DeadbeatGain(est.theta.leftCols(N), est.theta.rightCols(M), K);
        for (int p = 0; p < P; ++p) {
          for (int j = 0; j < N; ++j) Lanes(g.gain[p][j])[l] = gain(p, j);
        }
        if (sinks_.fallbacks != nullptr) sinks_.fallbacks->fetch_add(1);
        if (l == 0) {
          lane0_exact = true;
          theta0_ = est.theta;
        }
      }
    }
    if (trajectory_ != nullptr && !lane0_exact) {
      theta0_.resize(N, D);
      for (int i = 0; i < N; ++i) {
        for (int j = 0; j < D; ++j) theta0_(i, j) = Lanes(th[i][j])[0];
      }
    }
  }

  void EmitStep(const Group& g, std::int64_t t, const Pd* u, const Pd* v, const Pd* w, const Pd* xn) {
    BC_LANE_DIMS(dims_);
    StepRecord r;
    r.t = t;
    r.x.resize(N);
    r.w.resize(N);
    r.x_next.resize(N);
    r.u.resize(M);
    for (int i = 0; i < N; ++i) {
      r.x(i) = Lanes(g.x[i])[0], r.w(i) = Lanes(w[i])[0], r.x_next(i) = Lanes(xn[i])[0];
    }
    for (int i = 0; i < M; ++i) r.u(i) = Lanes(u[i])[0];
    if (plan_.controlled) {
      r.v.resize(M);
      for (int i = 0; i < M; ++i) r.v(i) = Lanes(v[i])[0];
    }
    trajectory_->OnStep(r);
  }

  const Plan& plan_;
  Sinks& sinks_;
  TrajectorySink* trajectory_;
  Dims dims_;
  double A_[kN][kN], B_[kN][kM], LW_[kN][kN], gfix_[kP][kN], theta_star_[kN][kD];
  std::uint32_t key0_ = 0, key1_ = 0;
  std::size_t ncurves_ = 0;
  Eigen::MatrixXd theta0_;
};

#undef BC_LANE_DIMS
