#include "app/report/trajectories.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace boundcheck::report {
namespace {

// The drawn times: 0..kEveryStepUpTo, then round(10^(k / per_decade)) up to T.
std::vector<std::int64_t> DrawnTimes(std::int64_t horizon) {
  std::vector<std::int64_t> out;
  for (std::int64_t t = 0; t <= std::min(kEveryStepUpTo, horizon); ++t) out.push_back(t);
  const double top = std::log10(static_cast<double>(std::max<std::int64_t>(horizon, 1)));
  for (int k = 0; static_cast<double>(k) / kTrajectoryPointsPerDecade <= top; ++k) {
    const auto t = static_cast<std::int64_t>(
        std::llround(std::pow(10.0, static_cast<double>(k) / kTrajectoryPointsPerDecade)));
    if (t > kEveryStepUpTo && t <= horizon) out.push_back(t);
  }
  out.push_back(horizon);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

class SampleSink : public sim::TrajectorySink {
 public:
  SampleSink(const std::vector<std::int64_t>& times, const std::vector<std::int64_t>& block_times,
             double D, SampleTrajectory& out)
      : times_(times), block_times_(block_times), D_(D), out_(out) {}
  void OnBlock(const sim::BlockRecord& block) override {
    ++out_.blocks;
    if (block.u_bar.size() > 0 && block.u_bar.norm() >= (1.0 - kSaturatedRelativeTolerance) * D_)
      ++out_.saturated_blocks;
    while (next_block_ < block_times_.size() && block_times_[next_block_] < block.tau) ++next_block_;
    if (next_block_ < block_times_.size() && block_times_[next_block_] == block.tau) {
      out_.tau.push_back(static_cast<double>(block.tau));
      out_.saturated_fraction.push_back(static_cast<double>(out_.saturated_blocks) /
                                        static_cast<double>(out_.blocks));
    }
  }
  void OnStep(const sim::StepRecord& step) override {
    Keep(step.t, step.x, step.u);
    last_t_ = step.t + 1;
    last_x_ = step.x_next;
  }
  void Finish() {
    if (last_x_.size() > 0) Keep(last_t_, last_x_, Eigen::VectorXd());
  }

 private:
  void Keep(std::int64_t t, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    while (next_ < times_.size() && times_[next_] < t) ++next_;
    if (next_ >= times_.size() || times_[next_] != t) return;
    if (out_.x.empty()) out_.x.resize(static_cast<std::size_t>(x.size()));
    out_.t.push_back(static_cast<double>(t));
    for (Eigen::Index i = 0; i < x.size(); ++i) out_.x[static_cast<std::size_t>(i)].push_back(x(i));
    if (out_.u.empty() && u.size() > 0) out_.u.resize(static_cast<std::size_t>(u.size()));
    for (std::size_t j = 0; j < out_.u.size(); ++j) {
      out_.u[j].push_back(static_cast<Eigen::Index>(j) < u.size()
                              ? u(static_cast<Eigen::Index>(j))
                              : std::numeric_limits<double>::quiet_NaN());
    }
  }
  const std::vector<std::int64_t>& times_;
  const std::vector<std::int64_t>& block_times_;
  double D_;
  SampleTrajectory& out_;
  std::size_t next_ = 0, next_block_ = 0;
  std::int64_t last_t_ = 0;
  Eigen::VectorXd last_x_;
};

}  // namespace

std::vector<SampleTrajectory> ReplaySampleTrajectories(const Problem& problem,
                                                       const sim::Options& options, int count) {
  sim::Options one = options;
  one.progress = nullptr;
  one.threads = 1;
  one.bounds.clear();
  const std::int64_t trials = options.trials < 0 ? problem.simulation.trials : options.trials;
  const std::int64_t horizon = options.horizon < 0 ? problem.simulation.horizon : options.horizon;
  const std::vector<std::int64_t> times = DrawnTimes(horizon);
  // The block starts kappa tau < T: tau <= (T - 1) / kappa.
  const std::vector<std::int64_t> block_times =
      DrawnTimes(std::max<std::int64_t>(horizon - 1, 0) / problem.kappa);
  std::vector<SampleTrajectory> out;
  for (std::int64_t i = 0; i < std::min<std::int64_t>(count, trials); ++i) {
    SampleTrajectory s;
    s.trial = i;
    SampleSink sink(times, block_times, problem.D(), s);
    sim::ReplayTrial(problem, one, i, &sink);
    sink.Finish();
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace boundcheck::report
