#include "lib/linalg.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lib/errors.h"

namespace boundcheck {

Eigen::VectorXd Sat(const Eigen::Ref<const Eigen::VectorXd>& x, double r) {
  BOUNDCHECK_ASSERT(r > 0.0, "Sat: r must be > 0");
  const double norm = x.norm();
  if (norm <= r) return x;
  return (r / norm) * x;
}

Eigen::MatrixXd MatrixPower(const Eigen::Ref<const Eigen::MatrixXd>& M, int i) {
  BOUNDCHECK_ASSERT(M.rows() == M.cols(), "MatrixPower: M must be square");
  BOUNDCHECK_ASSERT(i >= 0, "MatrixPower: i must be >= 0");
  Eigen::MatrixXd result = Eigen::MatrixXd::Identity(M.rows(), M.cols());
  for (int k = 0; k < i; ++k) result = result * M;
  return result;
}

Eigen::MatrixXd ReachabilityMatrix(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                   const Eigen::Ref<const Eigen::MatrixXd>& B, int kappa) {
  BOUNDCHECK_ASSERT(A.rows() == A.cols() && B.rows() == A.rows(),
                    "ReachabilityMatrix: shapes of A and B disagree");
  BOUNDCHECK_ASSERT(kappa >= 1, "ReachabilityMatrix: kappa must be >= 1");
  const Eigen::Index n = A.rows(), m = B.cols();
  Eigen::MatrixXd R(n, kappa * m);
  Eigen::MatrixXd block = B;
  for (int i = 0; i < kappa; ++i) {
    R.middleCols(i * m, m) = block;
    block = A * block;
  }
  return R;
}

namespace {
Eigen::VectorXd SingularValues(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  if (M.size() == 0) return Eigen::VectorXd();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(M);
  return svd.singularValues();
}
}  // namespace

double SpectralNorm(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  const Eigen::VectorXd s = SingularValues(M);
  return s.size() == 0 ? 0.0 : s(0);
}

double SigmaMin(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  const Eigen::VectorXd s = SingularValues(M);
  return s.size() == 0 ? 0.0 : s(s.size() - 1);
}

double RankTolerance(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  const double dim = static_cast<double>(std::max(M.rows(), M.cols()));
  return dim * std::numeric_limits<double>::epsilon() * SpectralNorm(M);
}

int NumericalRank(const Eigen::Ref<const Eigen::MatrixXd>& M, double tolerance) {
  if (tolerance < 0.0) tolerance = RankTolerance(M);
  const Eigen::VectorXd s = SingularValues(M);
  int rank = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i) rank += (s(i) > tolerance) ? 1 : 0;
  return rank;
}

Eigen::MatrixXd PseudoInverse(const Eigen::Ref<const Eigen::MatrixXd>& M, double tolerance) {
  if (M.size() == 0) return Eigen::MatrixXd(M.cols(), M.rows());
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  if (tolerance < 0.0) {
    tolerance = static_cast<double>(std::max(M.rows(), M.cols())) *
                std::numeric_limits<double>::epsilon() * s(0);
  }
  Eigen::VectorXd s_inv = Eigen::VectorXd::Zero(s.size());
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    if (s(i) > tolerance) s_inv(i) = 1.0 / s(i);
  }
  return svd.matrixV() * s_inv.asDiagonal() * svd.matrixU().transpose();
}

Eigen::MatrixXd DeadbeatGain(const Eigen::Ref<const Eigen::MatrixXd>& A,
                             const Eigen::Ref<const Eigen::MatrixXd>& B, int kappa) {
  return PseudoInverse(ReachabilityMatrix(A, B, kappa)) * MatrixPower(A, kappa);
}

int ControllabilityIndex(const Eigen::Ref<const Eigen::MatrixXd>& A,
                         const Eigen::Ref<const Eigen::MatrixXd>& B) {
  const int n = static_cast<int>(A.rows());
  for (int kappa = 1; kappa <= n; ++kappa) {
    if (NumericalRank(ReachabilityMatrix(A, B, kappa)) == n) return kappa;
  }
  return 0;
}

double SpectralRadius(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  if (A.size() == 0) return 0.0;
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, /*computeEigenvectors=*/false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

Eigen::VectorXd SymmetricEigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& S) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S, Eigen::EigenvaluesOnly);
  return es.eigenvalues();
}

}  // namespace boundcheck
