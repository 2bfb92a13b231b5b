#include "lib/sim/closed_loop.h"

#include <vector>

#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"
#include "lib/sim/estimator.h"
#include "lib/sim/simulator.h"

namespace boundcheck::sim {
namespace {

// Keeps the last block's u-bar and rebuilds the estimator's sums from the steps.
class StateSink : public TrajectorySink {
 public:
  explicit StateSink(ClosedLoopState& state) : state_(state) {}
  void OnBlock(const BlockRecord& block) override { state_.u_bar = block.u_bar; }
  void OnStep(const StepRecord& step) override {
    const Eigen::Index n = step.x.size(), m = step.u.size();
    Eigen::VectorXd z(n + m);
    z << step.x, step.u;
    state_.G.noalias() += z * z.transpose();
    state_.S.noalias() += step.x_next * z.transpose();
    state_.x = step.x_next;
    state_.t = step.t + 1;
  }

 private:
  ClosedLoopState& state_;
};

}  // namespace

ClosedLoopState InitialClosedLoopState(const Problem& problem) {
  const int n = problem.n(), d = problem.n() + problem.m();
  ClosedLoopState s;
  s.t = 0;
  s.x = problem.x0;
  s.G = Eigen::MatrixXd::Zero(d, d);
  s.S = Eigen::MatrixXd::Zero(n, d);
  s.u_bar = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(problem.kappa) * problem.m());
  return s;
}

ClosedLoopState ClosedLoopStateAt(const Problem& problem, std::uint64_t seed, std::int64_t trial,
                                  std::int64_t t) {
  RequireAtLeast("ClosedLoopStateAt", "t", t, 0);
  ClosedLoopState s = InitialClosedLoopState(problem);
  if (t == 0) return s;
  Options o;
  o.mode = Mode::kAlgorithm1;
  o.trials = trial + 1;
  o.horizon = t;
  o.seed = seed;
  o.estimation_error = false;
  o.grid_points_per_decade = 1;
  StateSink sink(s);
  ReplayTrial(problem, o, trial, &sink);
  BOUNDCHECK_ASSERT(s.t == t, "the replayed trajectory must end at time t");
  return s;
}

ClosedLoop::ClosedLoop(const Problem& problem)
    : A_(problem.A), B_(problem.B), A0_(problem.A0), B0_(problem.B0), kappa_(problem.kappa),
      D_(problem.D()), C_(problem.C), draws_(NoiseDrawsOf(problem, "ClosedLoop")) {
  L_W_ = RequireSymmetricPositiveDefinite("ClosedLoop", "Sigma_W", problem.Sigma_W);
  layout_ = StepLayout::For(problem.n(), problem.m(), true);
}

Eigen::VectorXd ClosedLoop::Step(ClosedLoopState& s, const TrialStream& stream) const {
  const int n = static_cast<int>(A_.rows()), m = static_cast<int>(B_.cols()), kappa = kappa_;
  const std::int64_t t = s.t;
  if (t % kappa == 0) {  // block start (eqn:parameter-estimate, eqn:control-strategy)
    Eigen::MatrixXd A_bar = A0_, B_bar = B0_;
    if (t > 0) {
      const ThetaEstimate est = EstimateTheta(s.G, s.S, t);
      A_bar = est.theta.leftCols(n);
      B_bar = est.theta.rightCols(m);
    }
    s.u_bar = Sat(-DeadbeatGain(A_bar, B_bar, kappa) * s.x, D_);
  }
  std::vector<std::uint32_t> words(4 * static_cast<std::size_t>(layout_.blocks));
  stream.MainWords(t, layout_.blocks, words.data());
  Eigen::VectorXd z(n), w(n), v(m);
  StandardNormalsFromWords(words.data(), n, z.data());
  w = L_W_ * z;
  if (draws_.student_t) w *= StudentTFactor(stream, t, draws_.dof);
  ExcitationFromWords(words.data(), layout_, C_, v.data());
  const int offset = static_cast<int>(t % kappa);
  const Eigen::VectorXd u = s.u_bar.segment(static_cast<Eigen::Index>(kappa - 1 - offset) * m, m) + v;
  Eigen::VectorXd zt(n + m);
  zt << s.x, u;
  const Eigen::VectorXd x_next = A_ * s.x + B_ * u + w;
  s.G.noalias() += zt * zt.transpose();
  s.S.noalias() += x_next * zt.transpose();
  s.x = x_next;
  s.t = t + 1;
  return zt;
}

}  // namespace boundcheck::sim
