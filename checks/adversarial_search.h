#pragma once
// The one driver of the checks' adversarial searches: the deterministic claims'
// search over a box parametrisation (checks/adversarial_check.h, used by
// checks/matrix_lemma_checks.h and checks/deterministic_checks.h), the search over (Abar, Bbar, z) of the drift
// claims (checks/expectation_checks.cc) and the search for the least-excited
// direction of the BMSB check (checks/bmsb_checks.cc). Each search is a set of
// starting points (seeded uniform samples in [-1, 1]^dim, or points the caller
// builds) followed by one of NLopt's derivative-free local methods from each
// start. Every evaluation goes through the caller's objective, which keeps the
// best (and any violating) point it has seen itself, so a local run that NLopt
// stops early (roundoff, a failed evaluation) loses nothing.
//
// Deterministic for a given seed: the samples come from a PortableRng, and
// NLopt's Subplex and Nelder-Mead use no randomness.

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Dense>

#include "checks/random.h"

namespace boundcheck::checks {

using SearchObjective = std::function<double(const Eigen::VectorXd&)>;

// The local method and its stopping rule, stated once per search.
struct LocalSearchOptions {
  enum class Method { kSubplex, kNelderMead };
  Method method = Method::kSubplex;
  int max_evaluations = 0;  // per start; NLopt stops at this count
  double xtol_rel = 0.0;    // relative step tolerance; 0 turns it off
  double ftol_rel = 0.0;    // relative value tolerance; 0 turns it off
  double initial_step = 0.1;
  bool unit_box = true;  // search in [-1, 1]^dim; false: unbounded
  bool maximise = true;
  // What NLopt is given for a non-finite objective value (it wants finite ones):
  // a huge value when +inf is what the search looks for, a poor one otherwise.
  double non_finite_value = 0.0;
};

// A value of the objective and the point it was taken at.
struct SearchPoint {
  double value = 0.0;
  Eigen::VectorXd z;
};

// Draws `samples` points uniform in [-1, 1]^dim from `rng` (coordinates in order)
// and evaluates f at each. Returns the `keep` points with the largest values,
// largest first: a point displaces the lowest kept one only when strictly larger,
// and equal values keep their slot order (stable). Requires dim >= 1, keep >= 1.
std::vector<SearchPoint> BestUniformSamples(const SearchObjective& f, int dim, PortableRng& rng,
                                            std::int64_t samples, int keep);

// Runs the local method from each start in turn, every evaluation through f. A run
// that NLopt ends with an error (roundoff-limited, a forced stop, a failed
// evaluation) ends that run only.
void RefineFromStarts(const SearchObjective& f, const std::vector<Eigen::VectorXd>& starts,
                      const LocalSearchOptions& options);
// The same from the points BestUniformSamples kept, in their order.
void RefineFromStarts(const SearchObjective& f, const std::vector<SearchPoint>& starts,
                      const LocalSearchOptions& options);

// Below this norm a search direction is treated as absent.
inline constexpr double kMinSearchDirectionNorm = 1e-9;

// The searches' map from a direction z to a perturbed matrix: center + radius
// D / ||D||, where D is z read as a matrix of center's shape (column-major) and
// ||.|| is the spectral norm, a point ON the sphere of that radius around center;
// center itself when ||D|| <= kMinSearchDirectionNorm. z has center.size() entries.
Eigen::MatrixXd PointOnSpectralSphere(const Eigen::MatrixXd& center, double radius,
                                      const Eigen::Ref<const Eigen::VectorXd>& z);

}  // namespace boundcheck::checks
