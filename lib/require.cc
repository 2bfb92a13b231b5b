#include "lib/require.h"

#include <cmath>

#include <Eigen/Cholesky>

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

Eigen::MatrixXd RequireSymmetricPositiveDefinite(std::string_view function, std::string_view name,
                                                 const Eigen::MatrixXd& M,
                                                 std::string_view label) {
  constexpr std::string_view kRule = "symmetric positive definite";
  if (M.rows() != M.cols() || M.rows() == 0) {
    RejectArgument(function, name, fmt::format("{} x {}", M.rows(), M.cols()), kRule, label);
  }
  if (!M.allFinite() || !M.isApprox(M.transpose())) {
    RejectArgument(function, name, "not symmetric", kRule, label);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(M);
  if (llt.info() != Eigen::Success) {
    RejectArgument(function, name, "not positive definite", kRule, label);
  }
  return llt.matrixL();
}

}  // namespace boundcheck
