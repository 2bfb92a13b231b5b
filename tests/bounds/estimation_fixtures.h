#pragma once
// EstimationInputs (bounds/estim_bound_all_time.h) shared by the estimation and stability tests.
#include <cmath>

#include <Eigen/Dense>

#include "bounds/estim_bound_all_time.h"

namespace boundcheck::bounds::fixtures {

// A scalar plant (n = m = 1) with moderate constants: K1 = 10/0.25 = 40, so
// T_0 ~ 5e3, and a non-diagonal Gamma_sb (det 0.0175, lambda_min 0.0793).
inline EstimationInputs ScalarPlant() {
  return {.n = 1,
          .m = 1,
          .k = 1,
          .p = 0.5,
          .Gamma_sb = (Eigen::MatrixXd(2, 2) << 0.2, 0.05, 0.05, 0.1).finished(),
          .sigma2 = 0.01,
          .tr_Sigma_V = 0.03,
          .tr_Sigma_W = 0.01,
          .norm_B = 1.0,
          .D = 0.7,
          .norm_x0 = 1.0,
          .constants = {},
          .hooks = {}};
}

// The realistic case (reports/plants/example.toml with its hand-given BMSB
// constants): plant 3 of sec:sim scaled (A = 0.8 rot(pi/4), B = [0.5; 0],
// kappa = 2), n = 2, m = 1, k = 2, p = 0.05, Gamma_sb = 0.01 I, W ~ N(0, 0.01 I),
// V ~ Uniform(-0.4, 0.4), ||B|| = 0.5, D = 2.08, |x0| = sqrt 2.
inline EstimationInputs RealisticPlant() {
  return {.n = 2,
          .m = 1,
          .k = 2,
          .p = 0.05,
          .Gamma_sb = 0.01 * Eigen::MatrixXd::Identity(3, 3),
          .sigma2 = 0.01,
          .tr_Sigma_V = 0.4 * 0.4 / 3.0,
          .tr_Sigma_W = 0.02,
          .norm_B = 0.5,
          .D = 2.08,
          .norm_x0 = std::sqrt(2.0),
          .constants = {},
          .hooks = {}};
}

}  // namespace boundcheck::bounds::fixtures
