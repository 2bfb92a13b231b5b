// The general (dynamic-size) kernel: one trial at a time, plain loops with an
// explicit fma order (shared with BlockMap). For n <= 8 and m <= 8 the estimate
// and the gain at block starts and the estimation errors are those of the lane
// kernels (their certified fast formulas with the exact fallback, evaluated on a
// group whose 16 lanes all hold this trial), so every lane kernel reproduces this
// one bit for bit; for larger sizes the exact estimator of lib/sim/estimator.h and
// the SVD deadbeat gain of lib/linalg.h.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "lib/linalg.h"
#include "lib/sim/detail/engine_internal.h"
#include "lib/sim/estimator.h"
#include "lib/sim/detail/kernel_runtime.h"

namespace boundcheck::sim::detail {

void DrawStep(const StepContext& ctx, const TrialStream& stream, std::int64_t t,
              std::uint32_t* words, double* w, double* v) {
  const int n = ctx.layout.n, m = ctx.layout.m;
  stream.MainWords(t, ctx.layout.blocks, words);
  if (ctx.no_w) {
    for (int i = 0; i < n; ++i) w[i] = 0.0;
  } else {
    double z[256];
    StandardNormalsFromWords(words, n, z);
    const double f = ctx.student_t ? StudentTFactor(stream, t, ctx.dof) : 1.0;
    const Eigen::MatrixXd& L = *ctx.L_W;
    for (int i = 0; i < n; ++i) {
      double acc = 0.0;
      for (int j = 0; j <= i; ++j) acc = std::fma(L(i, j), z[j], acc);
      w[i] = ctx.student_t ? acc * f : acc;
    }
  }
  if (ctx.layout.draw_v) {
    if (ctx.no_v) {
      for (int i = 0; i < m; ++i) v[i] = 0.0;
    } else {
      ExcitationFromWords(words, ctx.layout, ctx.C, v);
    }
  }
}

void SaturatedDeadbeat(const Eigen::MatrixXd& g, const double* x, double D, double* ubar) {
  const Eigen::Index P = g.rows(), n = g.cols();
  double n2 = 0.0;
  for (Eigen::Index r = 0; r < P; ++r) {
    double acc = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) acc = std::fma(g(r, j), x[j], acc);
    ubar[r] = -acc;
    n2 = std::fma(ubar[r], ubar[r], n2);
  }
  if (n2 > D * D) {
    const double s = D / std::sqrt(n2);
    for (Eigen::Index r = 0; r < P; ++r) ubar[r] *= s;
  }
}

void PlantStep(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const double* x,
               const double* u, const double* w, double* x_next) {
  const Eigen::Index n = A.rows(), m = B.cols();
  for (Eigen::Index i = 0; i < n; ++i) {
    double acc = w[i];
    for (Eigen::Index j = 0; j < n; ++j) acc = std::fma(A(i, j), x[j], acc);
    for (Eigen::Index j = 0; j < m; ++j) acc = std::fma(B(i, j), u[j], acc);
    x_next[i] = acc;
  }
}

namespace {

double SquaredNorm(const double* x, int n) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) s = std::fma(x[i], x[i], s);
  return s;
}

class GeneralKernel {
 public:
  static constexpr int kLanes = 1;
  struct Group {
    std::int64_t trial = 0;
    bool active = false;
    std::int64_t t = 0;
    std::size_t grid_next = 0, tau_next = 0, control_next = 0;
    std::vector<double> x, x_next, u, w, v, ubar, z;
    std::vector<std::uint32_t> words;
    Eigen::MatrixXd G, S, E, gain;
    std::vector<double> zs, xs;  // the first d - 1 samples Z_s, X_s (row s - 1)
    double lam_low = 0.0;
    double max_u2 = 0.0;
    std::vector<std::int64_t> first;
  };

  GeneralKernel(const Plan& plan, Sinks& sinks, TrajectorySink* trajectory)
      : plan_(plan), sinks_(sinks), trajectory_(trajectory) {
    ctx_.A = &plan.A;
    ctx_.B = &plan.B;
    ctx_.L_W = &plan.L_W;
    ctx_.layout = plan.layout;
    ctx_.C = plan.C;
    ctx_.student_t = plan.student_t;
    ctx_.dof = plan.dof;
    ctx_.no_w = plan.no_w;
    ctx_.no_v = plan.no_v;
    if (HasRuntimeKernel(plan.n, plan.m)) {
      lanes_ = std::make_unique<RuntimeKernel>(plan, sinks, trajectory);
      scratch_ = std::make_unique<RuntimeKernel::Group>();
      scratch_->active = 1;
      const std::size_t nc = plan.curves ? plan.curves->size() : 0;
      scratch_->first.assign(nc * RuntimeKernel::kLanes, -1);
      scratch_->open.assign(nc, 0u);
    }
  }

  void Start(Group& g, std::int64_t first_trial, std::int64_t lanes, const ChunkTables& tables) {
    const int n = plan_.n, m = plan_.m, d = plan_.d;
    g.trial = first_trial;
    g.active = lanes > 0;
    g.t = 0;
    g.x.assign(plan_.x0.data(), plan_.x0.data() + n);
    g.x_next.assign(n, 0.0);
    g.u.assign(m, 0.0);
    g.w.assign(n, 0.0);
    g.v.assign(m, 0.0);
    g.ubar.assign(plan_.P, 0.0);
    g.words.assign(4 * static_cast<std::size_t>(plan_.layout.blocks), 0u);
    if (plan_.need_gram) {
      g.G = Eigen::MatrixXd::Zero(d, d);
      g.S = Eigen::MatrixXd::Zero(n, d);
      if (lanes_ != nullptr) {  // the lane kernels' estimate while t < d reads them
        g.zs.assign(static_cast<std::size_t>((d - 1) * d), 0.0);
        g.xs.assign(static_cast<std::size_t>((d - 1) * n), 0.0);
      }
    }
    if (plan_.need_noise_corr) g.E = Eigen::MatrixXd::Zero(n, d);
    g.gain = plan_.g_fixed;
    g.lam_low = 0.0;
    g.max_u2 = 0.0;
    g.first.assign(plan_.curves ? plan_.curves->size() : 0, -1);
    g.grid_next = 0;
    g.tau_next = 0;
    g.control_next = 0;
    // t = 0 and tau = 0.
    const double x2 = SquaredNorm(g.x.data(), n);
    for (int c : plan_.state_curves) {
      if (!(x2 <= tables.Initial(c))) g.first[c] = 0;
    }
    for (int c : plan_.tau_curves) {
      if (!(x2 <= tables.Initial(c))) g.first[c] = 0;
    }
    RecordTime(g, x2);
    RecordTau(g, 0, x2);
  }

  void Run(Group& g, std::int64_t t0, std::int64_t t1, const ChunkTables& tables) {
    const int n = plan_.n, m = plan_.m, d = plan_.d, kappa = plan_.kappa;
    const TrialStream stream(plan_.seed, g.trial);
    for (std::int64_t t = t0; t < t1; ++t) {
      const int k = static_cast<int>(t % kappa);
      if (k == 0 && plan_.controlled) BlockStart(g, t / kappa);
      DrawStep(ctx_, stream, t, g.words.data(), g.w.data(), g.v.data());
      if (plan_.controlled) {
        const double* ce = g.ubar.data() + static_cast<std::ptrdiff_t>(kappa - 1 - k) * m;
        for (int i = 0; i < m; ++i) g.u[i] = ce[i] + g.v[i];
      }
      g.max_u2 = std::max(g.max_u2, SquaredNorm(g.u.data(), m));
      if (sinks_.control != nullptr) RecordControl(g, t);
      PlantStep(plan_.A, plan_.B, g.x.data(), g.u.data(), g.w.data(), g.x_next.data());
      if (plan_.need_gram) {
        // Z_{t+1} = (X_t, U_t).
        double z[512];
        for (int i = 0; i < n; ++i) z[i] = g.x[i];
        for (int i = 0; i < m; ++i) z[n + i] = g.u[i];
        for (int j = 0; j < d; ++j) {
          for (int i = 0; i <= j; ++i) g.G(i, j) = std::fma(z[i], z[j], g.G(i, j));
        }
        for (int i = 0; i < n; ++i) {
          for (int j = 0; j < d; ++j) g.S(i, j) = std::fma(g.x_next[i], z[j], g.S(i, j));
        }
        if (t < d - 1 && !g.zs.empty()) {
          std::copy_n(z, d, g.zs.data() + t * d);
          std::copy_n(g.x_next.data(), n, g.xs.data() + t * n);
        }
        if (plan_.need_noise_corr) {
          for (int i = 0; i < n; ++i) {
            for (int j = 0; j < d; ++j) g.E(i, j) = std::fma(g.w[i], z[j], g.E(i, j));
          }
        }
      }
      if (trajectory_ != nullptr) {
        StepRecord r;
        r.t = t;
        r.x = Eigen::Map<const Eigen::VectorXd>(g.x.data(), n);
        r.u = Eigen::Map<const Eigen::VectorXd>(g.u.data(), m);
        r.w = Eigen::Map<const Eigen::VectorXd>(g.w.data(), n);
        if (plan_.controlled) r.v = Eigen::Map<const Eigen::VectorXd>(g.v.data(), m);
        r.x_next = Eigen::Map<const Eigen::VectorXd>(g.x_next.data(), n);
        trajectory_->OnStep(r);
      }
      std::swap(g.x, g.x_next);
      g.t = t + 1;
      const double x2 = SquaredNorm(g.x.data(), n);
      for (int c : plan_.state_curves) {
        if (g.first[c] < 0 && !(x2 <= tables.AtTime(c, g.t))) g.first[c] = g.t;
      }
      for (int c : plan_.theta_curves) {
        if (g.first[c] >= 0) continue;
        const double b = tables.AtTime(c, g.t);
        if (b == std::numeric_limits<double>::infinity()) continue;
        if (lanes_ != nullptr) {
          RuntimeKernel::Group& s = LoadLanes(g);
          s.open[c] = 1u;
          lanes_->CheckTheta(s, c, b);
          g.lam_low = Lanes(s.lam_low)[0];
          if (s.open[c] == 0u) g.first[c] = s.first[static_cast<std::size_t>(c) * RuntimeKernel::kLanes];
          continue;
        }
        const double lim = b * g.lam_low * kCertificateMargin;
        if (b >= 0.0 && g.lam_low > 0.0 && g.E.squaredNorm() <= lim * lim) continue;  // certified
        double lam = 0.0;
        const double err = EstimationError(g.G, g.S, g.t, plan_.theta_star, &lam);
        g.lam_low = std::max(g.lam_low, lam);
        if (!(err <= b)) g.first[c] = g.t;
      }
      RecordTime(g, x2);
      if (g.t % kappa == 0) {
        const std::int64_t tau = g.t / kappa;
        for (int c : plan_.tau_curves) {
          if (g.first[c] < 0 && !(x2 <= tables.AtTau(c, tau))) g.first[c] = tau;
        }
        RecordTau(g, tau, x2);
      }
    }
  }

  void Finish(Group& g) {
    if (!g.active) return;
    const std::size_t i = static_cast<std::size_t>(g.trial - sinks_.from);
    sinks_.max_control[i] = std::sqrt(g.max_u2);
    for (std::size_t c = 0; c < g.first.size(); ++c) sinks_.first_violation[c][i] = g.first[c];
  }

 private:
  // The lanes of *scratch_ all set to this trial's state, sums and gain.
  RuntimeKernel::Group& LoadLanes(const Group& g) {
    const int n = plan_.n, d = plan_.d;
    RuntimeKernel::Group& s = *scratch_;
    s.t = g.t;
    s.first_trial = g.trial;
    for (int i = 0; i < n; ++i) s.x[i] = Splat(g.x[i]);
    if (plan_.need_gram) {
      for (int i = 0; i < d; ++i) {
        for (int j = i; j < d; ++j) s.G[RuntimeKernel::Gi(lanes_->dims(), i, j)] = Splat(g.G(i, j));
      }
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < d; ++j) s.S[i][j] = Splat(g.S(i, j));
      }
      for (std::int64_t k = 0; k < std::min<std::int64_t>(g.t, d - 1); ++k) {
        for (int j = 0; j < d; ++j) s.zs[k][j] = Splat(g.zs[k * d + j]);
        for (int i = 0; i < n; ++i) s.xs[k][i] = Splat(g.xs[k * n + i]);
      }
    }
    if (plan_.need_noise_corr) {
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < d; ++j) s.E[i][j] = Splat(g.E(i, j));
      }
    }
    for (int r = 0; r < plan_.P; ++r) {
      for (int j = 0; j < n; ++j) s.gain[r][j] = Splat(g.gain(r, j));
    }
    s.lam_low = Splat(g.lam_low);
    return s;
  }

  void BlockStart(Group& g, std::int64_t tau) {
    const int n = plan_.n;
    if (lanes_ != nullptr) {
      RuntimeKernel::Group& s = LoadLanes(g);
      lanes_->BlockStart(s, tau);  // emits the block record
      for (int r = 0; r < plan_.P; ++r) {
        g.ubar[r] = Lanes(s.ubar[r])[0];
        for (int j = 0; j < n; ++j) g.gain(r, j) = Lanes(s.gain[r][j])[0];
      }
      g.lam_low = Lanes(s.lam_low)[0];
      return;
    }
    if (plan_.learning && tau >= 1) {
      const ThetaEstimate est = EstimateTheta(g.G, g.S, g.t);
      g.lam_low = std::max(g.lam_low, est.lambda_min_lower);
      const Eigen::MatrixXd A_bar = est.theta.leftCols(n);
      const Eigen::MatrixXd B_bar = est.theta.rightCols(plan_.m);
      g.gain = DeadbeatGain(A_bar, B_bar, plan_.kappa);
      SaturatedDeadbeat(g.gain, g.x.data(), plan_.D, g.ubar.data());
      if (trajectory_ != nullptr) EmitBlock(g, tau, A_bar, B_bar);
      return;
    }
    SaturatedDeadbeat(g.gain, g.x.data(), plan_.D, g.ubar.data());
    if (trajectory_ != nullptr) EmitBlock(g, tau, plan_.A_first, plan_.B_first);
  }

  void EmitBlock(const Group& g, std::int64_t tau, const Eigen::MatrixXd& A_bar,
                 const Eigen::MatrixXd& B_bar) {
    BlockRecord r;
    r.tau = tau;
    r.x = Eigen::Map<const Eigen::VectorXd>(g.x.data(), plan_.n);
    r.A_bar = A_bar;
    r.B_bar = B_bar;
    r.u_bar = Eigen::Map<const Eigen::VectorXd>(g.ubar.data(), plan_.P);
    trajectory_->OnBlock(r);
  }

  // U_t of the group's trial when t is the next of Options::control_times.
  void RecordControl(Group& g, std::int64_t t) {
    if (!g.active || g.control_next >= plan_.control_times.size() ||
        plan_.control_times[g.control_next] != t) {
      return;
    }
    const auto m = static_cast<std::size_t>(plan_.m);
    for (std::size_t j = 0; j < m; ++j) {
      sinks_.control[sinks_.GridSlot(g.control_next * m + j, g.trial)] = g.u[j];
    }
    ++g.control_next;
  }

  void RecordTime(Group& g, double x2) {
    if (g.grid_next >= plan_.t_grid.size() || plan_.t_grid[g.grid_next] != g.t) return;
    if (g.active) {
      const std::size_t slot = sinks_.GridSlot(g.grid_next, g.trial);
      sinks_.state_norm[slot] = std::sqrt(x2);
      if (sinks_.estimation_error != nullptr) {
        if (lanes_ != nullptr) {
          RuntimeKernel::Group& s = LoadLanes(g);
          Pd err;
          lanes_->GridErrors(s, &err);
          sinks_.estimation_error[slot] = Lanes(err)[0];
          g.lam_low = Lanes(s.lam_low)[0];
        } else {
          double lam = 0.0;
          sinks_.estimation_error[slot] =
              g.t == 0 ? std::numeric_limits<double>::quiet_NaN()
                       : EstimationError(g.G, g.S, g.t, plan_.theta_star, &lam);
          g.lam_low = std::max(g.lam_low, lam);
        }
      }
    }
    ++g.grid_next;
  }

  void RecordTau(Group& g, std::int64_t tau, double x2) {
    if (g.tau_next >= plan_.tau_grid.size() || plan_.tau_grid[g.tau_next] != tau) return;
    if (g.active) sinks_.subsampled_norm[sinks_.GridSlot(g.tau_next, g.trial)] = std::sqrt(x2);
    ++g.tau_next;
  }

  const Plan& plan_;
  Sinks& sinks_;
  TrajectorySink* trajectory_;
  StepContext ctx_;
  std::unique_ptr<RuntimeKernel> lanes_;          // n <= 8, m <= 8
  std::unique_ptr<RuntimeKernel::Group> scratch_;
};

}  // namespace

void RunGeneral(const Plan& plan, std::int64_t begin, std::int64_t end, Sinks& sinks,
                TrajectorySink* trajectory) {
  GeneralKernel kernel(plan, sinks, trajectory);
  DriveRange(kernel, plan, begin, end, sinks);
}

}  // namespace boundcheck::sim::detail
