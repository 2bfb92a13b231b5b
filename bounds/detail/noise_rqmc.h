#pragma once
// Building blocks of the RQMC integrands of bounds/noise_constants.cc (M_Wbar and M_Vbar for
// Sigma_Wbar of rank > 3 and kappa m > 3, eqn:closed-loop-system), exposed for
// testing: they replace per-point library calls that made most of the cost of
// `boundcheck bounds` (docs/bounds-cost.md), each with a tested accuracy far below the
// RQMC standard error (~1e-5 relative) the estimates carry.

#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

#include "bounds/noise_constants.h"

namespace boundcheck::bounds {

// a -> LogMgfChi(n, a).value on [lo, hi] (0 < lo <= hi, finite), for the RQMC of
// M_Wbar over the sphere (eqn:closed-loop-system), where a = |diag(sqrt lambda) u|
// lies in [sqrt(lambda_min), sqrt(lambda_max)] and the per-point series cost most of
// the estimate (docs/bounds-cost.md). A piecewise Chebyshev interpolant of
// g(a) = ln M_n(a)/a (smooth, >= E chi_n > 0 by Jensen, so that relative accuracy of
// g is relative accuracy of ln M_n, down to a -> 0). Each piece interpolates g at its
// 33 Chebyshev-Lobatto nodes and is truncated where the dropped coefficients sum below
// kRelativeTolerance/4 of min g; it is accepted when (a) it has converged (at least
// its last four coefficients are dropped) and (b) it matches LogMgfChi to
// kRelativeTolerance relative at its two ends and the 32 points halfway (in angle)
// between its nodes, where the error of an interpolant peaks; otherwise it is halved,
// down to 2^-kMaxDepth of [lo, hi] (near a ~ 2, the complex zeros of M_n limit a
// piece to a width of a few units). If that does not suffice, every call evaluates
// LogMgfChi itself (exact()). A call is a search among the pieces (none for one) and
// Clenshaw's recurrence: a few ns, against ~1 us for the series. Outside [lo, hi]
// (rounding of a) the end pieces extrapolate. Throws InputError for n < 1 or bad
// lo, hi.
class LogMgfChiInterpolant {
 public:
  static constexpr double kRelativeTolerance = 1e-14;
  static constexpr int kNodes = 32;     // Chebyshev degree before truncation
  static constexpr int kMaxDepth = 12;  // pieces are at least 2^-12 of [lo, hi]

  LogMgfChiInterpolant(int n, double lo, double hi);

  double operator()(double a) const {
    if (exact_) return LogMgfChi(n_, a).value;
    std::size_t p = 0;
    if (pieces_.size() > 1) {
      p = static_cast<std::size_t>(std::upper_bound(edges_.begin(), edges_.end(), a) -
                                   edges_.begin());
    }
    return Evaluate(pieces_[p], a);
  }

  int pieces() const { return static_cast<int>(pieces_.size()); }
  int max_degree() const;
  bool exact() const { return exact_; }
  // The largest relative error against LogMgfChi found at the check points (<=
  // kRelativeTolerance unless exact()).
  double checked_relative_error() const { return checked_error_; }

 private:
  struct Piece {
    double mid, inv_half;  // x = (a - mid) inv_half in [-1, 1] on the piece
    int degree;
    std::array<double, kNodes + 1> c;  // Chebyshev coefficients of g
  };
  static double Evaluate(const Piece& piece, double a) {
    const double x = (a - piece.mid) * piece.inv_half;
    double b1 = 0.0, b2 = 0.0;
    for (int k = piece.degree; k >= 1; --k) {
      const double b0 = piece.c[k] + 2.0 * x * b1 - b2;
      b2 = b1;
      b1 = b0;
    }
    return a * (piece.c[0] + x * b1 - b2);
  }
  // Builds [lo, hi] at depth `depth` into pieces_ (in order); false when a piece at
  // kMaxDepth fails.
  bool Build(double lo, double hi, int depth);

  int n_;
  bool exact_ = false;
  double checked_error_ = 0.0;
  std::vector<Piece> pieces_;
  std::vector<double> edges_;  // the inner edges between pieces, ascending
};

// sin(2 pi x) and cos(2 pi x) for x in [0, 1): the angle of a uniform point of a
// 2-ball in the RQMC of M_Vbar (assump:exciting-noise). A table of 256 angles and
// short Taylor polynomials: within a few ulp of std::sin / std::cos, at a fraction of
// their cost. x outside [0, 1) is not reduced (the table index is clamped).
void SinCosTwoPi(double x, double* sin_out, double* cos_out);

}  // namespace boundcheck::bounds
