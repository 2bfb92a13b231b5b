#pragma once
// Design queries of assump:large-sat-level: the smallest saturation level u_max
// for which D/||R_*^dagger|| > M_Vbar + M_Wbar holds, with the rest of the plant
// fixed. They answer "what would make the theorem apply?"; no bound uses them.

#include <optional>
#include <string>

#include <Eigen/Dense>

namespace boundcheck::bounds {

// u_max with C fixed: the margin D/||R_*^dagger|| - M_Vbar - M_Wbar, D = u_max - C, is
// linear in u_max (M_Vbar depends on C only), so the smallest u_max is
//   C + ||R_*^dagger|| (M_Vbar + M_Wbar)        (assump:large-sat-level)
// nullopt when that is not finite (M_Vbar or M_Wbar infinite).
std::optional<double> SmallestUmaxAtFixedC(double C, double norm_R_pinv, double M_Vbar,
                                           double M_Wbar);

// u_max with the ratio C/u_max = ratio in (0, 1) fixed. The margin
//   margin(u) = u (1 - ratio)/||R_*^dagger|| - M_Vbar(ratio u) - M_Wbar
// is concave in u (M_Vbar(C) is a log-moment-generating function of C, convex), so
// {margin > 0} is an interval: its maximiser comes from Boost's Brent minimisation
// (kDesignBrentBits, kDesignMaxIterations) on (0, u_cap], its left end from toms748
// (kDesignRootBits). u_cap is where C rho_V = 100 (rho_V = sum of the block norms of
// R_*, M_Vbar(C) <= C rho_V): beyond it the quadrature of M_Vbar is not trusted.
struct UmaxAtFixedRatio {
  std::optional<double> u_min;  // the smallest u_max; nullopt: none found (see note)
  double sup_margin = 0;        // the margin at u_at_sup (-inf when M_Wbar is infinite)
  double u_at_sup = 0;          // the maximiser found
  bool converged = true;        // false: an iteration cap was reached (said in note)
  std::string note;             // why u_min is nullopt, or how it did not converge
};
// R = R_kappa(A, B) (n x kappa m), m inputs. Throws InputError for a ratio outside (0, 1).
UmaxAtFixedRatio SmallestUmaxAtFixedRatio(const Eigen::MatrixXd& R, int m, double ratio,
                                          double norm_R_pinv, double M_Wbar);

}  // namespace boundcheck::bounds
