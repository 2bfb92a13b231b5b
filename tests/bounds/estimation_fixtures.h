#pragma once
// EstimationInputs (bounds/estimation.h) shared by the estimation and stability tests.
#include <cmath>

#include <Eigen/Dense>

#include "bounds/estimation.h"

namespace boundcheck::bounds::fixtures {

// A scalar plant (n = m = 1) with moderate constants: K1 = 10/0.25 = 40, so
// T_0 ~ 5e3, and a non-diagonal Gamma_sb (det 0.0175, lambda_min 0.0793).
inline EstimationInputs ScalarPlant() {
  EstimationInputs in;
  in.n = 1;
  in.m = 1;
  in.k = 1;
  in.p = 0.5;
  in.Gamma_sb.resize(2, 2);
  in.Gamma_sb << 0.2, 0.05, 0.05, 0.1;
  in.sigma2 = 0.01;
  in.tr_Sigma_V = 0.03;
  in.tr_Sigma_W = 0.01;
  in.norm_B = 1.0;
  in.D = 0.7;
  in.norm_x0 = 1.0;
  return in;
}

// The realistic case (reports/plants/example.toml with its hand-given BMSB
// constants): plant 3 of sec:sim scaled (A = 0.8 rot(pi/4), B = [0.5; 0],
// kappa = 2), n = 2, m = 1, k = 2, p = 0.05, Gamma_sb = 0.01 I, W ~ N(0, 0.01 I),
// V ~ Uniform(-0.4, 0.4), ||B|| = 0.5, D = 2.08, |x0| = sqrt 2.
inline EstimationInputs RealisticPlant() {
  EstimationInputs in;
  in.n = 2;
  in.m = 1;
  in.k = 2;
  in.p = 0.05;
  in.Gamma_sb = 0.01 * Eigen::MatrixXd::Identity(3, 3);
  in.sigma2 = 0.01;
  in.tr_Sigma_W = 0.02;
  in.tr_Sigma_V = 0.4 * 0.4 / 3.0;
  in.norm_B = 0.5;
  in.D = 2.08;
  in.norm_x0 = std::sqrt(2.0);
  return in;
}

}  // namespace boundcheck::bounds::fixtures
