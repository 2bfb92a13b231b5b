#include "lib/sim/estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lib/errors.h"
#include "lib/linalg.h"

namespace boundcheck::sim {

Eigen::MatrixXd MinNormEstimate(const Eigen::Ref<const Eigen::MatrixXd>& G,
                                const Eigen::Ref<const Eigen::MatrixXd>& S, double tolerance,
                                int* rank) {
  BOUNDCHECK_ASSERT(G.rows() == G.cols() && S.cols() == G.rows(), "MinNormEstimate: shapes");
  const Eigen::MatrixXd Gs = G.selfadjointView<Eigen::Upper>();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Gs);
  const Eigen::VectorXd& lam = es.eigenvalues();
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(lam.size());
  int r = 0;
  for (Eigen::Index i = 0; i < lam.size(); ++i) {
    const bool keep = tolerance < 0.0 ? lam(i) != 0.0 : lam(i) > tolerance;
    if (keep) {
      inv(i) = 1.0 / lam(i);
      ++r;
    }
  }
  if (rank != nullptr) *rank = r;
  const Eigen::MatrixXd& V = es.eigenvectors();
  return ((S * V) * inv.asDiagonal()) * V.transpose();
}

ThetaEstimate EstimateTheta(const Eigen::Ref<const Eigen::MatrixXd>& G,
                            const Eigen::Ref<const Eigen::MatrixXd>& S, std::int64_t t) {
  const int d = static_cast<int>(G.rows());
  BOUNDCHECK_ASSERT(G.cols() == d && S.cols() == d, "EstimateTheta: shapes");
  ThetaEstimate out;
  double trace = 0.0;
  for (int i = 0; i < d; ++i) trace += G(i, i);
  // Unpivoted LDL^T (upper triangle of G), then M = L^{-1} (unit lower).
  Eigen::MatrixXd Lf = Eigen::MatrixXd::Identity(d, d);
  Eigen::VectorXd piv(d), rinv(d);
  bool positive = true;
  for (int j = 0; j < d && positive; ++j) {
    double p = G(j, j);
    for (int k = 0; k < j; ++k) p -= Lf(j, k) * Lf(j, k) * piv(k);
    piv(j) = p;
    if (!(p > 0.0)) {
      positive = false;
      break;
    }
    rinv(j) = 1.0 / p;
    for (int i = j + 1; i < d; ++i) {
      double q = G(j, i);
      for (int k = 0; k < j; ++k) q -= Lf(i, k) * Lf(j, k) * piv(k);
      Lf(i, j) = q * rinv(j);
    }
  }
  if (positive && t >= d) {
    Eigen::MatrixXd Mi = Eigen::MatrixXd::Identity(d, d);
    for (int i = 1; i < d; ++i) {
      for (int j = 0; j < i; ++j) {
        double s = -Lf(i, j);
        for (int k = j + 1; k < i; ++k) s -= Lf(i, k) * Mi(k, j);
        Mi(i, j) = s;
      }
    }
    double trace_inv = 0.0;
    for (int k = 0; k < d; ++k) {
      double row = 0.0;
      for (int j = 0; j <= k; ++j) row += Mi(k, j) * Mi(k, j);
      trace_inv += row * rinv(k);
    }
    if (trace * trace_inv < FastGramConditionBound(d, t)) {
      // theta^T = G^{-1} S^T = M^T D^{-1} M S^T.
      Eigen::MatrixXd Y = Mi * S.transpose();
      for (int k = 0; k < d; ++k) Y.row(k) *= rinv(k);
      out.theta = (Mi.transpose() * Y).transpose();
      out.rank = d;
      out.certified_fast = true;
      out.lambda_min_lower = 1.0 / trace_inv;
      return out;
    }
  }
  const double tol = GramRankTolerance(trace, d, t);
  out.theta = MinNormEstimate(G, S, tol, &out.rank);
  if (out.rank == d) {
    out.lambda_min_lower = SymmetricEigenvalues(Eigen::MatrixXd(G.selfadjointView<Eigen::Upper>()))(0);
  }
  return out;
}

double EstimationError(const Eigen::Ref<const Eigen::MatrixXd>& G,
                       const Eigen::Ref<const Eigen::MatrixXd>& S, std::int64_t t,
                       const Eigen::Ref<const Eigen::MatrixXd>& theta_star, double* lambda_min) {
  const ThetaEstimate e = EstimateTheta(G, S, t);
  if (lambda_min != nullptr) *lambda_min = e.lambda_min_lower;
  return SpectralNorm(e.theta - theta_star);
}

}  // namespace boundcheck::sim
