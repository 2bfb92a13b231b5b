#pragma once
// The kappa-step reachability quantities of the true plant (A, B) that every
// perturbation and stability constant of the paper is built from.
//
//   R      = R_kappa(A, B) = [B, AB, ..., A^{kappa-1} B]  (n x kappa m, assump:reachable)
//   g      = R^dagger A^kappa                              (kappa m x n, eqn:control-strategy)
//
// Symbols: n states, m inputs, kappa the block length of alg:control-algorithm.
// All norms are induced 2-norms (largest singular value).

#include <Eigen/Dense>

namespace boundcheck::bounds {

// assump:reachable/norm is ||A|| <= 1; a computed spectral norm this close above 1 counts
// as 1 (rounding of the SVD of an orthogonal or contractive A).
inline constexpr double kNormAOneTolerance = 1e-12;
inline bool NormAtMostOne(double norm_A) { return norm_A <= 1.0 + kNormAOneTolerance; }

struct Reachability {
  int n = 0;      // states (A is n x n)
  int m = 0;      // inputs (B is n x m)
  int kappa = 0;  // block length, >= 1

  Eigen::MatrixXd R;        // R_kappa(A, B), n x (kappa m)
  Eigen::MatrixXd R_pinv;   // R^dagger, (kappa m) x n, singular values <= rank_tolerance dropped
  Eigen::MatrixXd A_kappa;  // A^kappa
  Eigen::MatrixXd g;        // g(A, B) = R^dagger A^kappa, (kappa m) x n

  // rank R, decided against the absolute SVD threshold
  // rank_tolerance = max(n, kappa m) * machine epsilon * ||R|| (lib/linalg.h RankTolerance).
  int rank = 0;
  double rank_tolerance = 0.0;
  int controllability_index = 0;  // smallest k in 1..n with rank R_k = n; 0 if not controllable
  bool reachable = false;         // rank == n (assump:reachable, without the ||A|| <= 1 part)

  double norm_R = 0.0;       // ||R||
  double norm_R_pinv = 0.0;  // ||R^dagger|| (= 1/sigma_n(R) when reachable)
  // sigma_min(R R^T) = sigma_n(R)^2; 0 when rank < n. Computed from the SVD of R,
  // not of the product, so it keeps full relative accuracy.
  double sigma_min_RRt = 0.0;
  // ||(R R^T)^{-1}|| = 1/sigma_min(R R^T), +inf when rank < n (the form used by
  // the proof, eqn:lemma-control-error-7; ERRATA E2).
  double norm_RRt_inv = 0.0;
  // ||(R^T R)^{-1}|| = 1/sigma_{kappa m}(R)^2, the form printed in def:q_7; +inf
  // whenever R^T R is singular, in particular whenever kappa m > n (ERRATA E2).
  // Equal to norm_RRt_inv when kappa m = n.
  double norm_RtR_inv = 0.0;

  // sigma_min(g) = min_{|x| = 1} |g x| over x in R^n (the n-th singular value of g).
  // Exactly 0 when A_singular or not reachable: g then has rank < n and the
  // computed n-th singular value would only be rounding noise (ERRATA F5).
  double sigma_min_g = 0.0;
  double norm_A_kappa = 0.0;       // ||A^kappa||
  double norm_A = 0.0;             // ||A|| (assump:reachable asks ||A|| <= 1; not enforced here)
  double spectral_radius_A = 0.0;  // rho(A)

  // ERRATA F5: A singular => A^kappa singular => sigma_min(g) = 0, q_4 and m_q,
  // M_q of lemma:control-error-simplified are undefined. A counts as singular
  // when sigma_min(A) <= singular_tolerance = n * machine epsilon * ||A||
  // (the same relative rank convention as rank_tolerance).
  bool A_singular = false;
  double sigma_min_A = 0.0;
  double singular_tolerance = 0.0;
};

// Computes every field above for the plant (A, B) and block length kappa
// (assump:reachable, eqn:control-strategy). Never throws for an unreachable or
// singular plant: it reports them (reachable == false, A_singular == true).
// Throws InputError when A is not square or empty, B does not have n rows or
// has no column, kappa < 1, or an entry of A or B is not finite.
Reachability ComputeReachability(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, int kappa);

}  // namespace boundcheck::bounds
