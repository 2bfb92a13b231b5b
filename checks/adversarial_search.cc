#include "checks/adversarial_search.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <nlopt.hpp>

#include "lib/errors.h"
#include "lib/linalg.h"

namespace boundcheck::checks {

std::vector<SearchPoint> BestUniformSamples(const SearchObjective& f, int dim, PortableRng& rng,
                                            std::int64_t samples, int keep) {
  BOUNDCHECK_ASSERT(dim >= 1 && keep >= 1, "BestUniformSamples: dim and keep must be >= 1");
  std::vector<SearchPoint> best;
  for (std::int64_t s = 0; s < samples; ++s) {
    Eigen::VectorXd z(dim);
    for (int i = 0; i < dim; ++i) z(i) = rng.Uniform(-1.0, 1.0);
    const double v = f(z);
    if (static_cast<int>(best.size()) < keep) {
      best.push_back({v, std::move(z)});
    } else {
      auto low = std::min_element(best.begin(), best.end(),
                                  [](const auto& a, const auto& b) { return a.value < b.value; });
      if (v > low->value) *low = {v, std::move(z)};
    }
  }
  std::stable_sort(best.begin(), best.end(),
                   [](const auto& a, const auto& b) { return a.value > b.value; });
  return best;
}

namespace {

struct ObjectiveData {
  const SearchObjective* f;
  double non_finite_value;
};

double NloptObjective(unsigned n, const double* x, double* /*grad: derivative-free*/, void* data) {
  const auto* d = static_cast<const ObjectiveData*>(data);
  const Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(x, n);
  const double v = (*d->f)(z);
  return std::isfinite(v) ? v : d->non_finite_value;
}

// One local run from `start`.
void RefineFrom(const SearchObjective& f, const Eigen::VectorXd& start,
                const LocalSearchOptions& options) {
  const auto dim = static_cast<unsigned>(start.size());
  nlopt::opt opt(options.method == LocalSearchOptions::Method::kSubplex ? nlopt::LN_SBPLX
                                                                        : nlopt::LN_NELDERMEAD,
                 dim);
  if (options.unit_box) {
    opt.set_lower_bounds(std::vector<double>(dim, -1.0));
    opt.set_upper_bounds(std::vector<double>(dim, 1.0));
  }
  ObjectiveData data{&f, options.non_finite_value};
  if (options.maximise) {
    opt.set_max_objective(NloptObjective, &data);
  } else {
    opt.set_min_objective(NloptObjective, &data);
  }
  opt.set_maxeval(options.max_evaluations);
  if (options.xtol_rel > 0.0) opt.set_xtol_rel(options.xtol_rel);
  if (options.ftol_rel > 0.0) opt.set_ftol_rel(options.ftol_rel);
  opt.set_initial_step(options.initial_step);
  std::vector<double> x(start.data(), start.data() + start.size());
  double value = 0.0;
  try {
    opt.optimize(x, value);
  } catch (const std::runtime_error&) {
    // nlopt::roundoff_limited, nlopt::forced_stop or a failed evaluation: the
    // objective has kept every point; the next start runs.
  }
}

}  // namespace

void RefineFromStarts(const SearchObjective& f, const std::vector<Eigen::VectorXd>& starts,
                      const LocalSearchOptions& options) {
  for (const Eigen::VectorXd& start : starts) RefineFrom(f, start, options);
}

void RefineFromStarts(const SearchObjective& f, const std::vector<SearchPoint>& starts,
                      const LocalSearchOptions& options) {
  for (const SearchPoint& start : starts) RefineFrom(f, start.z, options);
}

Eigen::MatrixXd PointOnSpectralSphere(const Eigen::MatrixXd& center, double radius,
                                      const Eigen::Ref<const Eigen::VectorXd>& z) {
  const Eigen::MatrixXd D =
      Eigen::Map<const Eigen::MatrixXd>(z.data(), center.rows(), center.cols());
  const double norm = SpectralNorm(D);
  if (!(norm > kMinSearchDirectionNorm)) return center;
  return center + (radius / norm) * D;
}

}  // namespace boundcheck::checks
