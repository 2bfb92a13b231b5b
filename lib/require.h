#pragma once
// The one validation helper of the library layers (lib, bounds, checks) and its
// one message shape for an argument outside its domain:
//
//   "<function>: <name> is <value>, but must be <requirement> (<label>)"
//
// where the label, a LaTeX label of the paper (or of an equation) that defines
// the domain, is left out with its parentheses when empty. Every function here
// throws InputError (exit code 2 at the command boundary, lib/errors.h). The
// plant-file reader has a shape of its own that names the file and the key
// (lib/plant_file.cc); the command line names the option (app/cli/options.h).
//
// A property of a matrix reads "<function>: <name> has <property> <v>, but must be
// <requirement> (<label>)" ("Sigma has asymmetry 0.5, but must be symmetric").
//
// Doubles print as fmt's shortest round-trip form ("0.1", "1e+300", "inf",
// "nan"), integers as integers, shapes as "2x3". The typed Require* helpers below
// say their requirement in one wording each, so that "finite and > 0" is written
// once, and the symmetry and definiteness of a matrix are decided by one rule each.
//
// Where an input is checked: every public function of lib/ and bounds/ checks its
// own arguments with these helpers, at its top, with its own name as <function>. A
// caller's bug (an empty callable, an index or size the caller computed, a state
// no input can reach) is not input: it is a BOUNDCHECK_ASSERT (lib/errors.h), which
// aborts, never an InputError.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <Eigen/Core>
#include <fmt/format.h>

#include "lib/errors.h"

namespace boundcheck {

// Throws InputError("<function>: <name> is <value>, but must be <requirement> (<label>)").
[[noreturn]] void RejectArgument(std::string_view function, std::string_view name,
                                 std::string_view value, std::string_view requirement,
                                 std::string_view label = {});

// The same with the value formatted by fmt ("{}").
template <class T>
[[noreturn]] void RejectValue(std::string_view function, std::string_view name, const T& value,
                              std::string_view requirement, std::string_view label = {}) {
  RejectArgument(function, name, fmt::format("{}", value), requirement, label);
}

// Throws InputError("<function>: <what> (<label>)") for a requirement that is not
// about one value (two arguments that must agree, a combination of options).
[[noreturn]] void RejectArguments(std::string_view function, std::string_view what,
                                  std::string_view label = {});

// v is finite and > 0:  "... is v, but must be finite and > 0 (label)".
void RequireFinitePositive(std::string_view function, std::string_view name, double v,
                           std::string_view label = {});

// v is finite and >= 0:  "... but must be finite and >= 0 (label)".
void RequireFiniteNonnegative(std::string_view function, std::string_view name, double v,
                              std::string_view label = {});

// v is finite and >= lo:  "... but must be finite and >= lo (label)".
void RequireFiniteAtLeast(std::string_view function, std::string_view name, double v, double lo,
                          std::string_view label = {});

// lo <= v <= hi, each end open when asked:  "... but must be in [lo, hi)". An
// infinite end prints as "inf"; NaN is always outside.
struct Interval {
  double lo = 0.0;
  double hi = 0.0;
  bool lo_open = false;
  bool hi_open = false;
};
void RequireInInterval(std::string_view function, std::string_view name, double v,
                       const Interval& domain, std::string_view label = {});

// A count or index: v >= lo:  "... is v, but must be >= lo (label)".
void RequireAtLeast(std::string_view function, std::string_view name, std::int64_t v,
                    std::int64_t lo, std::string_view label = {});

// A count or index: lo <= v <= hi:  "... is v, but must be in [lo, hi] (label)".
void RequireInRange(std::string_view function, std::string_view name, std::int64_t v,
                    std::int64_t lo, std::int64_t hi, std::string_view label = {});

// v is not NaN (either infinity is allowed):  "... is nan, but must be a number (label)".
void RequireNumber(std::string_view function, std::string_view name, double v,
                   std::string_view label = {});

// v > lo (NaN refused):  "... is v, but must be > lo (label)".
void RequireGreater(std::string_view function, std::string_view name, double v, double lo,
                    std::string_view label = {});

// v >= lo (NaN refused, +inf allowed):  "... is v, but must be >= lo (label)".
void RequireGreaterOrEqual(std::string_view function, std::string_view name, double v, double lo,
                           std::string_view label = {});

// A probability strictly inside (0, 1):  "... is v, but must be in (0, 1) (label)".
void RequireOpenProbability(std::string_view function, std::string_view name, double p,
                            std::string_view label = {});

// ---------------------------------------------------------------- shapes and matrices
//
// One spelling of a shape in messages: "RxC" ("2x3"; a vector of size 3 is "3x1").
std::string ShapeText(Eigen::Index rows, Eigen::Index cols);

// Throws "<function>: <name> is RxC, but must be <requirement> (<label>)".
[[noreturn]] void RejectShape(std::string_view function, std::string_view name, Eigen::Index rows,
                              Eigen::Index cols, std::string_view requirement,
                              std::string_view label = {});

// M is rows x cols:  "... is 3x2, but must be 2x2<note> (label)", where the optional note
// says where the size comes from (" like A", " = n x (kappa m)").
template <class Derived>
void RequireShape(std::string_view function, std::string_view name,
                  const Eigen::EigenBase<Derived>& M, Eigen::Index rows, Eigen::Index cols,
                  std::string_view label = {}, std::string_view note = {}) {
  if (M.rows() != rows || M.cols() != cols) {
    RejectShape(function, name, M.rows(), M.cols(), ShapeText(rows, cols) + std::string(note),
                label);
  }
}

// M has `rows` rows (any number of columns):  "... is 3x1, but must have 2 rows<note>".
template <class Derived>
void RequireRows(std::string_view function, std::string_view name,
                 const Eigen::EigenBase<Derived>& M, Eigen::Index rows,
                 std::string_view label = {}, std::string_view note = {}) {
  if (M.rows() != rows) {
    RejectArguments(function,
                    fmt::format("{} is {}, but must have {} rows{}", name,
                                ShapeText(M.rows(), M.cols()), rows, note),
                    label);
  }
}

// M is square with at least one row:  "... is 2x3, but must be square and nonempty".
template <class Derived>
void RequireSquare(std::string_view function, std::string_view name,
                   const Eigen::EigenBase<Derived>& M, std::string_view label = {}) {
  if (M.rows() != M.cols() || M.rows() == 0) {
    RejectShape(function, name, M.rows(), M.cols(), "square and nonempty", label);
  }
}

// Every entry of M is finite:  "... <name> has a non-finite entry, but must be finite".
template <class Derived>
void RequireAllFinite(std::string_view function, std::string_view name,
                      const Eigen::DenseBase<Derived>& M, std::string_view label = {}) {
  if (!M.allFinite()) {
    RejectArguments(function, fmt::format("{} has a non-finite entry, but must be finite", name),
                    label);
  }
}

// The one symmetry rule of the library for a matrix it takes as symmetric (a
// covariance, Gamma_sb): |M_ij - M_ji| <= kSymmetryRelTol * max_ij |M_ij|. A matrix
// written out from a computation with ~10 significant digits, or formed as a sum of
// products in another order, passes; a transposition typo (0.5 vs 0.4) does not. Every
// consumer then uses the symmetrised (M + M^T) / 2, which is M itself when M is exactly
// symmetric (as every matrix of a plant file is after the reader). The plant reader
// applies the same rule with a message naming the key (lib/plant_file.cc).
inline constexpr double kSymmetryRelTol = 1e-9;

// The first pair (i, j), i < j in row-major order, that breaks the symmetry rule, or
// none. M must be square and finite.
std::optional<std::pair<Eigen::Index, Eigen::Index>> AsymmetricPair(
    const Eigen::Ref<const Eigen::MatrixXd>& M);

// Positive definiteness, the one rule: the Cholesky factorisation of the symmetrised
// matrix succeeds and its smallest eigenvalue exceeds PositiveDefiniteFloor(n, lambda_max)
// = n * machine epsilon * max(lambda_max, 0), the LAPACK/NumPy rank convention (as
// RankTolerance in lib/linalg.h): below it the matrix is numerically singular and
// ln det, inverses and Cholesky factors are meaningless.
double PositiveDefiniteFloor(Eigen::Index n, double lambda_max);

// Positive semidefiniteness of a computed covariance (R Sigma R^T and sums of such,
// which rounding leaves with eigenvalues of -1e-16 lambda_max where the exact matrix has
// 0): the smallest eigenvalue is >= -kPsdRelTol * max(lambda_max, 0), and lambda_max >= 0.
inline constexpr double kPsdRelTol = 1e-10;

// Square, finite and symmetric (kSymmetryRelTol); returns S = (M + M^T) / 2. Throws
//   "<function>: <name> is RxC, but must be square and nonempty (<label>)",
//   "<function>: <name> has a non-finite entry, but must be finite (<label>)" or
//   "<function>: <name> has asymmetry a, but must be symmetric (<label>)".
Eigen::MatrixXd RequireSymmetric(std::string_view function, std::string_view name,
                                 const Eigen::MatrixXd& M, std::string_view label = {});

// Square, finite, symmetric (kSymmetryRelTol) and positive definite; returns the lower
// Cholesky factor L of S = (M + M^T) / 2 (S = L L^T). One rule for every consumer (the
// simulator, BlockMap, ClosedLoop, bounds). Otherwise throws
//   "<function>: <name> is RxC, but must be square and nonempty (<label>)",
//   "<function>: <name> has a non-finite entry, but must be finite (<label>)",
//   "<function>: <name> has asymmetry a, but must be symmetric (<label>)" or
//   "<function>: <name> has eigenvalue e, but must be positive definite (<label>)".
Eigen::MatrixXd RequireSymmetricPositiveDefinite(std::string_view function, std::string_view name,
                                                 const Eigen::MatrixXd& M,
                                                 std::string_view label = {});

// Square, finite, symmetric (kSymmetryRelTol) and positive semidefinite (kPsdRelTol), the
// same messages with "positive semidefinite"; returns the eigenvalues of S = (M + M^T) / 2
// in ascending order.
Eigen::VectorXd RequireSymmetricPositiveSemidefinite(std::string_view function,
                                                     std::string_view name,
                                                     const Eigen::MatrixXd& M,
                                                     std::string_view label = {});

}  // namespace boundcheck
