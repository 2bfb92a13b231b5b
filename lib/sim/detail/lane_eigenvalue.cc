// The eigenvalue routine every lane kernel shares (lib/sim/detail/lane_dims.h). Its own
// translation unit, compiled once with the build's flags and never per instruction set
// (cmake/BoundcheckArch.cmake): Eigen's eigensolver reduces in an order set by the
// vector width, so the x86-64-v4 kernels call this x86-64-v3 code and get its bits.
#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "lib/errors.h"
#include "lib/sim/detail/lane_dims.h"

namespace boundcheck::sim::detail {

namespace {
// GCC 12 warns inside Eigen's AVX-512 max reduction (PR 105593, as in lib/sim/detail/lanes.h).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
template <int N>
double SqrtLargestEigenvalueN(const double* P) {
  Eigen::Matrix<double, N, N> Pl;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) Pl(i, j) = P[i * N + j];
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> es(Pl, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, es.eigenvalues()(N - 1)));
}
#pragma GCC diagnostic pop
}  // namespace

double SqrtLargestEigenvalue(const double* P, int n) {
  switch (n) {
    case 3: return SqrtLargestEigenvalueN<3>(P);
    case 4: return SqrtLargestEigenvalueN<4>(P);
    case 5: return SqrtLargestEigenvalueN<5>(P);
    case 6: return SqrtLargestEigenvalueN<6>(P);
    case 7: return SqrtLargestEigenvalueN<7>(P);
    case 8: return SqrtLargestEigenvalueN<8>(P);
  }
  BOUNDCHECK_ASSERT(false, "SqrtLargestEigenvalue: n must be in 3..8");
  return 0.0;
}

}  // namespace boundcheck::sim::detail
