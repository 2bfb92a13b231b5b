#pragma once
// The fast evaluation of the BMSB certificate (bounds/bmsb.cc, issue 29 item 3), exposed
// for tests and for OptimiseBmsb: an enclosure [lo, hi] of the p that CertifyBmsb
// computes, from the same operations with std::erfc in place of Boost's long-double erfc
// (OptimiseBmsb, target_monotone_in_p, in bounds/bmsb.h).

#include "bounds/bmsb.h"

namespace boundcheck::bounds::detail {

struct PEnclosure {
  double lo = 0.0, hi = 0.0;  // lo <= CertifyBmsb(...).p <= hi
  bool followed = true;       // false: a comparison of the exact search could not be
                              // decided; [lo, hi] is then [0, an upper bound of p_upper]
};

// Throws what CertifyBmsb throws for invalid inputs.
PEnclosure CertifiedPEnclosure(int k, double gamma_x, double gamma_u,
                                              double lambda_min_Sigma_W, int m, double C,
                                              double D, int kappa,
                                              const BmsbCertifyOptions& options = {});

// The same for the plant's numbers (the propagated directions when plant.sigma_B > 0).
PEnclosure CertifiedPEnclosure(int k, double gamma_x, double gamma_u, const BmsbPlant& plant,
                               const BmsbCertifyOptions& options = {});

// Phic(x) = P(Z >= x) as CertifyBmsb computes it (Boost) and the fast enclosure of it.
struct PhicBounds {
  double exact = 0.0, lo = 0.0, hi = 0.0;
};
PhicBounds PhicForTest(double x);
// BallProjectionTail(rho, m) (Boost's ibeta) and the enclosure of it the fast evaluation
// uses for m >= 2 (the closed form 2 c_m I_m(acos rho)).
PhicBounds BallTailForTest(double rho, int m);

}  // namespace boundcheck::bounds::detail
