#include "bounds/design_queries.h"

#include <cmath>
#include <cstdint>
#include <limits>

#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/roots.hpp>
#include <fmt/format.h>

#include "bounds/noise_constants.h"
#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"

namespace boundcheck::bounds {
namespace {

// The search stops where C rho_V = kCapExponent: e^{|Vbar|} then spans more than 40
// decades and the quadrature of M_Vbar is not trusted (bounds/noise_constants.h).
constexpr double kCapExponent = 100.0;
// The left end of the Brent interval, relative to u_cap (the margin is -M_Wbar at 0).
constexpr double kLowRelative = 1e-9;
// Brent: half the double mantissa, the most a minimiser's location can be resolved to
// (the function is flat there to second order); 200 iterations is far more than the
// ~40 a concave function on one bracket needs.
constexpr int kDesignBrentBits = std::numeric_limits<double>::digits / 2;
constexpr std::uintmax_t kDesignMaxIterations = 200;
// toms748 for the left root: 45 bits (relative ~3e-14) is below the accuracy of the
// quadrature behind M_Vbar; the root is reported to 10 digits.
constexpr int kDesignRootBits = 45;
// A maximiser this close to the cap says the margin still grows at the cap.
constexpr double kNearCap = 0.99;

}  // namespace

std::optional<double> SmallestUmaxAtFixedC(double C, double norm_R_pinv, double M_Vbar,
                                           double M_Wbar) {
  const double u = C + norm_R_pinv * (M_Vbar + M_Wbar);
  if (!std::isfinite(u)) return std::nullopt;
  return u;
}

UmaxAtFixedRatio SmallestUmaxAtFixedRatio(const Eigen::MatrixXd& R, int m, double ratio,
                                          double norm_R_pinv, double M_Wbar) {
  RequireInInterval("SmallestUmaxAtFixedRatio", "ratio", ratio, {0.0, 1.0, true, true},
                    "assump:large-sat-level");
  UmaxAtFixedRatio out;
  if (!std::isfinite(M_Wbar)) {
    out.sup_margin = -kInf;
    out.note = "none exists: M_Wbar is infinite";
    return out;
  }
  double rho_V = 0.0;
  for (Eigen::Index i = 0; i + m <= R.cols(); i += m) rho_V += SpectralNorm(R.middleCols(i, m));
  const double u_cap = kCapExponent / (ratio * rho_V);
  const auto margin = [&](double u) {
    return u * (1.0 - ratio) / norm_R_pinv - LogExpNormUniformBallImage(R, m, ratio * u).value -
           M_Wbar;
  };

  std::uintmax_t iterations = kDesignMaxIterations;
  const auto [u_star, neg_best] = boost::math::tools::brent_find_minima(
      [&](double u) { return -margin(u); }, kLowRelative * u_cap, u_cap, kDesignBrentBits,
      iterations);
  out.u_at_sup = u_star;
  out.sup_margin = -neg_best;
  if (iterations >= kDesignMaxIterations) {
    out.converged = false;
    out.note = fmt::format("the maximisation of the margin did not converge in {} iterations "
                           "(best u_max = {:.6g}, margin {:.6g}); ",
                           kDesignMaxIterations, u_star, out.sup_margin);
  }
  if (out.sup_margin <= 0.0) {
    // (1 - ratio)/||R^dagger|| - ratio rho_V bounds the margin's slope from below for
    // large u (M_Vbar(C) <= C rho_V): positive means it still turns positive past the cap.
    const double slope = (1.0 - ratio) / norm_R_pinv - ratio * rho_V;
    if (u_star > kNearCap * u_cap && slope > 0.0) {
      out.note += fmt::format("holds beyond u_max = {:.6g} (outside the range where M_Vbar is "
                              "computed; the margin grows at least like {:.3g} u_max)",
                              u_cap, slope);
    } else {
      out.note += fmt::format("none exists: the supremum of the margin over u_max is {:.6g} "
                              "(at u_max = {:.6g})",
                              out.sup_margin, u_star);
    }
    return out;
  }
  // margin(0+) = -M_Wbar <= 0 < margin(u_star); the margin increases on [0, u_star].
  if (M_Wbar == 0.0) {
    out.u_min = 0.0;  // positive for every u_max > 0
    return out;
  }
  boost::math::tools::eps_tolerance<double> tolerance(kDesignRootBits);
  iterations = kDesignMaxIterations;
  const std::pair<double, double> bracket = boost::math::tools::toms748_solve(
      margin, 0.0, u_star, -M_Wbar, out.sup_margin, tolerance, iterations);
  // The right end has margin > 0: a u_max that satisfies the assumption.
  out.u_min = bracket.second;
  if (!tolerance(bracket.first, bracket.second)) {
    out.converged = false;
    out.note += fmt::format("the root search did not converge in {} iterations: u_max = {:.6g} "
                            "satisfies the assumption, the smallest one lies in [{:.6g}, {:.6g}]",
                            kDesignMaxIterations, bracket.second, bracket.first,
                            bracket.second);
  }
  return out;
}

}  // namespace boundcheck::bounds
