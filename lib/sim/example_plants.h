#pragma once
// Problems built in code for tests and benchmarks (no plant file needed).
//   Plant1Problem: the paper's plant 1 of sec:sim, A = [[c, s], [-s, c]],
//     c = s = cos(pi/4), B = [0; 1], W ~ N(0, I), u_max = 1, C = 0.4, kappa = 2,
//     V ~ Uniform(-C, C), x0 = 0; (A0, B0) fixed "randomly selected" values.
//   LargerProblem: n = 4, m = 2, kappa = 2: a block-diagonal pair of rotations
//     scaled to ||A|| = 1 with a coupling input matrix, W ~ N(0, I).
//   SizedProblem(n, m, kappa): any size; A a fixed dense pattern scaled to
//     ||A|| = 0.98, B a dense pattern (controllable in kappa >= n/m steps),
//     (A0, B0) = (A, B) plus a perturbation of relative size ~0.1, W ~ N(0, I).

#include <cmath>
#include <string>
#include <utility>

#include <Eigen/SVD>

#include "lib/problem.h"

namespace boundcheck::sim {

// The settings of sec:sim that the problems below share: x0 = 0, W ~ N(0, I),
// u_max = 1, C = 0.4, kappa given; 100 trials of 1000 steps, seed 1.
inline Problem SectionFiveSettings(std::string name, int n, int kappa) {
  Problem p;
  p.name = std::move(name);
  p.x0 = Eigen::VectorXd::Zero(n);
  p.Sigma_W = Eigen::MatrixXd::Identity(n, n);
  p.u_max = 1.0;
  p.C = 0.4;
  p.kappa = kappa;
  p.kappa_given = true;
  p.simulation.trials = 100;
  p.simulation.horizon = 1000;
  p.simulation.seed = 1;
  return p;
}

inline Problem Plant1Problem() {
  Problem p = SectionFiveSettings("plant1", 2, 2);
  const double c = std::cos(M_PI / 4.0), s = std::sin(M_PI / 4.0);
  p.A.resize(2, 2);
  p.A << c, s, -s, c;
  p.B.resize(2, 1);
  p.B << 0.0, 1.0;
  p.A0.resize(2, 2);
  p.A0 << 0.3, -0.2, 0.5, 0.9;
  p.B0.resize(2, 1);
  p.B0 << 0.4, -0.7;
  return p;
}

inline Problem LargerProblem() {
  Problem p = SectionFiveSettings("n4m2", 4, 2);
  const double c1 = std::cos(0.3), s1 = std::sin(0.3), c2 = std::cos(1.1), s2 = std::sin(1.1);
  p.A = Eigen::MatrixXd::Zero(4, 4);
  p.A.block(0, 0, 2, 2) << c1, s1, -s1, c1;
  p.A.block(2, 2, 2, 2) << c2, s2, -s2, c2;
  p.B.resize(4, 2);
  p.B << 1.0, 0.0, 0.0, 0.5, 0.3, 1.0, 0.0, -0.4;
  p.A0 = 0.5 * Eigen::MatrixXd::Identity(4, 4);
  p.B0 = Eigen::MatrixXd::Zero(4, 2);
  p.B0(0, 0) = 1.0;
  p.B0(2, 1) = 1.0;
  return p;
}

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
