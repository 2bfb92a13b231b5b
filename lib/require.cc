#include "lib/require.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "lib/linalg.h"

namespace boundcheck {
namespace {

std::string WithLabel(std::string message, std::string_view label) {
  if (!label.empty()) {
    message += " (";
    message += label;
    message += ')';
  }
  return message;
}

}  // namespace

void RejectArgument(std::string_view function, std::string_view name, std::string_view value,
                    std::string_view requirement, std::string_view label) {
  throw InputError(WithLabel(fmt::format("{}: {} is {}, but must be {}", function, name, value,
                                         requirement),
                             label));
}

void RejectArguments(std::string_view function, std::string_view what, std::string_view label) {
  throw InputError(WithLabel(fmt::format("{}: {}", function, what), label));
}

void RequireFinitePositive(std::string_view function, std::string_view name, double v,
                           std::string_view label) {
  if (!(std::isfinite(v) && v > 0.0)) RejectValue(function, name, v, "finite and > 0", label);
}

void RequireFiniteNonnegative(std::string_view function, std::string_view name, double v,
                              std::string_view label) {
  if (!(std::isfinite(v) && v >= 0.0)) RejectValue(function, name, v, "finite and >= 0", label);
}

void RequireFiniteAtLeast(std::string_view function, std::string_view name, double v, double lo,
                          std::string_view label) {
  if (!(std::isfinite(v) && v >= lo)) {
    RejectValue(function, name, v, fmt::format("finite and >= {}", lo), label);
  }
}

void RequireInInterval(std::string_view function, std::string_view name, double v,
                       const Interval& d, std::string_view label) {
  const bool above = d.lo_open ? v > d.lo : v >= d.lo;
  const bool below = d.hi_open ? v < d.hi : v <= d.hi;
  if (!(above && below)) {
    RejectValue(function, name, v,
                fmt::format("in {}{}, {}{}", d.lo_open ? '(' : '[', d.lo, d.hi,
                            d.hi_open ? ')' : ']'),
                label);
  }
}

void RequireAtLeast(std::string_view function, std::string_view name, std::int64_t v,
                    std::int64_t lo, std::string_view label) {
  if (v < lo) RejectValue(function, name, v, fmt::format(">= {}", lo), label);
}

void RequireInRange(std::string_view function, std::string_view name, std::int64_t v,
                    std::int64_t lo, std::int64_t hi, std::string_view label) {
  if (v < lo || v > hi) RejectValue(function, name, v, fmt::format("in [{}, {}]", lo, hi), label);
}

void RequireNumber(std::string_view function, std::string_view name, double v,
                   std::string_view label) {
  if (std::isnan(v)) RejectValue(function, name, v, "a number", label);
}

void RequireGreater(std::string_view function, std::string_view name, double v, double lo,
                    std::string_view label) {
  if (!(v > lo)) RejectValue(function, name, v, fmt::format("> {}", lo), label);
}

void RequireGreaterOrEqual(std::string_view function, std::string_view name, double v, double lo,
                           std::string_view label) {
  if (!(v >= lo)) RejectValue(function, name, v, fmt::format(">= {}", lo), label);
}

void RequireOpenProbability(std::string_view function, std::string_view name, double p,
                            std::string_view label) {
  RequireInInterval(function, name, p, Interval{0.0, 1.0, true, true}, label);
}

std::string ShapeText(Eigen::Index rows, Eigen::Index cols) {
  return fmt::format("{}x{}", rows, cols);
}

void RejectShape(std::string_view function, std::string_view name, Eigen::Index rows,
                 Eigen::Index cols, std::string_view requirement, std::string_view label) {
  RejectArgument(function, name, ShapeText(rows, cols), requirement, label);
}

std::optional<std::pair<Eigen::Index, Eigen::Index>> AsymmetricPair(
    const Eigen::Ref<const Eigen::MatrixXd>& M) {
  const double largest = M.size() == 0 ? 0.0 : M.cwiseAbs().maxCoeff();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    for (Eigen::Index j = i + 1; j < M.cols(); ++j) {
      if (std::abs(M(i, j) - M(j, i)) > kSymmetryRelTol * largest) return std::pair{i, j};
    }
  }
  return std::nullopt;
}

double PositiveDefiniteFloor(Eigen::Index n, double lambda_max) {
  return static_cast<double>(n) * std::numeric_limits<double>::epsilon() *
         std::max(lambda_max, 0.0);
}

Eigen::MatrixXd RequireSymmetric(std::string_view function, std::string_view name,
                                 const Eigen::MatrixXd& M, std::string_view label) {
  RequireSquare(function, name, M, label);
  RequireAllFinite(function, name, M, label);
  if (AsymmetricPair(M)) {
    RejectArguments(function,
                    fmt::format("{} has asymmetry {:.3g}, but must be symmetric", name,
                                (M - M.transpose()).cwiseAbs().maxCoeff()),
                    label);
  }
  return 0.5 * (M + M.transpose());
}

namespace {

[[noreturn]] void RejectEigenvalue(std::string_view function, std::string_view name,
                                   double eigenvalue, std::string_view requirement,
                                   std::string_view label) {
  RejectArguments(function,
                  fmt::format("{} has eigenvalue {:.6g}, but must be {}", name, eigenvalue,
                              requirement),
                  label);
}

}  // namespace

Eigen::MatrixXd RequireSymmetricPositiveDefinite(std::string_view function, std::string_view name,
                                                 const Eigen::MatrixXd& M,
                                                 std::string_view label) {
  const Eigen::MatrixXd S = RequireSymmetric(function, name, M, label);
  const Eigen::VectorXd eig = SymmetricEigenvalues(S);  // ascending
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (eig(0) <= PositiveDefiniteFloor(S.rows(), eig(eig.size() - 1)) ||
      llt.info() != Eigen::Success) {
    RejectEigenvalue(function, name, eig(0), "positive definite", label);
  }
  return llt.matrixL();
}

Eigen::VectorXd RequireSymmetricPositiveSemidefinite(std::string_view function,
                                                     std::string_view name,
                                                     const Eigen::MatrixXd& M,
                                                     std::string_view label) {
  const Eigen::MatrixXd S = RequireSymmetric(function, name, M, label);
  Eigen::VectorXd eig = SymmetricEigenvalues(S);  // ascending
  const double lambda_max = eig(eig.size() - 1);
  if (eig(0) < -kPsdRelTol * std::max(lambda_max, 0.0) || lambda_max < 0.0) {
    RejectEigenvalue(function, name, eig(0), "positive semidefinite", label);
  }
  return eig;
}

}  // namespace boundcheck
