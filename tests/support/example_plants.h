#pragma once
// Problems built in code for tests and benchmarks (no plant file needed): the
// command's two built-in problems (app/cli/builtin_plants.h) and
//   SizedProblem(n, m, kappa): any size; A a fixed dense pattern scaled to
//     ||A|| = 0.98, B a dense pattern (controllable in kappa >= n/m steps),
//     (A0, B0) = (A, B) plus a perturbation of relative size ~0.1, W ~ N(0, I).

#include <cmath>
#include <string>

#include <Eigen/SVD>

#include "app/cli/builtin_plants.h"
#include "lib/problem.h"

namespace boundcheck::sim {

using cli::LargerProblem;
using cli::Plant1Problem;
using cli::SectionFiveSettings;

inline Problem SizedProblem(int n, int m, int kappa) {
  Problem p = SectionFiveSettings(
      "sized" + std::to_string(n) + "x" + std::to_string(m) + "k" + std::to_string(kappa), n, kappa);
  p.A.resize(n, n);
  p.B.resize(n, m);
  p.A0.resize(n, n);
  p.B0.resize(n, m);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      p.A(i, j) = std::sin(1.0 + 7.0 * i + 3.0 * j);
      p.A0(i, j) = 0.1 * std::cos(2.0 + 5.0 * i + 2.0 * j);
    }
    for (int j = 0; j < m; ++j) {
      p.B(i, j) = std::cos(2.0 + 5.0 * i + 11.0 * j);
      p.B0(i, j) = 0.1 * std::sin(3.0 + 2.0 * i + 7.0 * j);
    }
  }
  p.A *= 0.98 / p.A.jacobiSvd().singularValues()(0);
  p.A0 += p.A;
  p.B0 += p.B;
  return p;
}

}  // namespace boundcheck::sim
