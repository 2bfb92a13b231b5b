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
// Doubles print as fmt's shortest round-trip form ("0.1", "1e+300", "inf",
// "nan"), integers as integers. The typed Require* helpers below say their
// requirement in one wording each, so that "finite and > 0" is written once.

#include <cstdint>
#include <string>
#include <string_view>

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
// about one value (two arguments that must agree, an empty callable).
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

// A covariance (e.g. Sigma_W): square, symmetric (M.isApprox(M^T), Eigen's relative
// tolerance) and positive definite (its Cholesky factorisation succeeds), one rule for
// every consumer (the plant reader validates the file's matrix apart, with its own
// message naming the key). Returns the lower Cholesky factor L (M = L L^T). Otherwise
// throws "<function>: <name> is not symmetric|not positive definite|R x C, but must be
// symmetric positive definite (<label>)".
Eigen::MatrixXd RequireSymmetricPositiveDefinite(std::string_view function, std::string_view name,
                                                 const Eigen::MatrixXd& M,
                                                 std::string_view label = {});

}  // namespace boundcheck
