#pragma once
// Linear algebra of the model: the saturation function, the kappa-step
// reachability matrix, Moore-Penrose pseudo-inverses and the deadbeat gain g.
// Nothing here knows of the paper's proofs; bounds/ builds on these.

#include <Eigen/Dense>

namespace boundcheck {

// sat_r(x) = x if |x| <= r, r x/|x| otherwise (paper, Notation). Euclidean norm
// of the whole vector. Requires r > 0.
Eigen::VectorXd Sat(const Eigen::Ref<const Eigen::VectorXd>& x, double r);

// M^i for i >= 0 (M square).
Eigen::MatrixXd MatrixPower(const Eigen::Ref<const Eigen::MatrixXd>& M, int i);

// R_kappa(A, B) = [B, AB, ..., A^{kappa-1} B], n x (kappa m) (assump:reachable).
Eigen::MatrixXd ReachabilityMatrix(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                   const Eigen::Ref<const Eigen::MatrixXd>& B, int kappa);

// Induced 2-norm ||M|| (largest singular value); 0 for an empty matrix.
double SpectralNorm(const Eigen::Ref<const Eigen::MatrixXd>& M);

// Smallest singular value sigma_min(M) = sigma_{min(rows,cols)}; 0 for an empty matrix.
double SigmaMin(const Eigen::Ref<const Eigen::MatrixXd>& M);

// Default relative rank tolerance: a singular value s counts as nonzero when
// s > RankTolerance(M) = max(rows, cols) * machine epsilon * sigma_max(M)
// (the LAPACK/NumPy convention). The absolute threshold is returned.
double RankTolerance(const Eigen::Ref<const Eigen::MatrixXd>& M);

// Numerical rank: the number of singular values above `tolerance`
// (negative: use RankTolerance(M)).
int NumericalRank(const Eigen::Ref<const Eigen::MatrixXd>& M, double tolerance = -1.0);

// Moore-Penrose pseudo-inverse from the SVD; singular values <= tolerance are
// treated as zero (negative: RankTolerance(M)).
Eigen::MatrixXd PseudoInverse(const Eigen::Ref<const Eigen::MatrixXd>& M,
                              double tolerance = -1.0);

// g(A', B') = R_kappa(A', B')^dagger (A')^kappa (eqn:control-strategy), the
// deadbeat gain of the kappa-sub-sampled system: kappa m x n.
Eigen::MatrixXd DeadbeatGain(const Eigen::Ref<const Eigen::MatrixXd>& A,
                             const Eigen::Ref<const Eigen::MatrixXd>& B, int kappa);

// Smallest kappa in 1..n with rank R_kappa(A, B) = n, or 0 when (A, B) is not
// controllable (rank decided with RankTolerance).
int ControllabilityIndex(const Eigen::Ref<const Eigen::MatrixXd>& A,
                         const Eigen::Ref<const Eigen::MatrixXd>& B);

// Spectral radius rho(A) (largest eigenvalue modulus).
double SpectralRadius(const Eigen::Ref<const Eigen::MatrixXd>& A);

// Eigenvalues of a symmetric matrix, ascending.
Eigen::VectorXd SymmetricEigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& S);

}  // namespace boundcheck
