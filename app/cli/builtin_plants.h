#pragma once
// The built-in problems of `simulate --example` (plant1, n4m2), built in code so that
// the command runs without a plant file. The tests and benches use them too
// (tests/support/example_plants.h).
//   Plant1Problem: the paper's plant 1 of sec:sim, A = [[c, s], [-s, c]],
//     c = s = cos(pi/4), B = [0; 1], W ~ N(0, I), u_max = 1, C = 0.4, kappa = 2,
//     V ~ Uniform(-C, C), x0 = 0; (A0, B0) fixed "randomly selected" values.
//   LargerProblem: n = 4, m = 2, kappa = 2: a block-diagonal pair of rotations
//     scaled to ||A|| = 1 with a coupling input matrix, W ~ N(0, I).

#include <cmath>
#include <string>
#include <utility>

#include "lib/problem.h"

namespace boundcheck::cli {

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

}  // namespace boundcheck::cli
