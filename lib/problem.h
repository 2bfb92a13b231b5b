#pragma once
// Problem: everything a plant file says, parsed and validated (lib/plant_file.h).
// It is the one input of bounds::, sim:: and checks::. Symbols follow the paper
// (../shared/paper/paper.tex): X_{t+1} = A X_t + B U_t + W_t (eqn:open-system),
// Algorithm 1 (alg:control-algorithm) with saturation level D = u_max - C.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "lib/enum_names.h"
#include "lib/noise_law.h"

namespace boundcheck {

// The laws of W_t and V_t (DisturbanceLaw, ExcitationLaw) and their descriptors:
// lib/noise_law.h.

// What the BMSB certificate search minimises ([bmsb] target; bounds/bmsb_select.h):
// T_0(delta, x0) (def:T_0), tau_0'(eps, delta/2, x0) (def:tau_0') or the Theorem 2 bound
// at target_tau (eqn:cor-stability-bound-all-epsilon-main-bound).
enum class BmsbTarget { kT0, kTau0Prime, kBound };
// "T0" | "tau0_prime" | "bound": the plant file's names (and the reports').
inline constexpr auto kBmsbTargetNames = MakeEnumNames<BmsbTarget>(
    {{BmsbTarget::kT0, "T0"}, {BmsbTarget::kTau0Prime, "tau0_prime"}, {BmsbTarget::kBound, "bound"}});
inline const char* ToString(BmsbTarget target) { return kBmsbTargetNames.Name(target); }

// Which state directions the BMSB certificate uses ([bmsb] directions;
// docs/bmsb-certificate.md): kNoise, the disturbance W_{t-2} only (section 3); kPropagated,
// also the excitation V_{t-2} propagated through B (section 13; needs rank B = n).
enum class BmsbDirections { kNoise, kPropagated };
// "noise" | "propagated": the plant file's names (and the reports').
inline constexpr auto kBmsbDirectionsNames = MakeEnumNames<BmsbDirections>(
    {{BmsbDirections::kNoise, "noise"}, {BmsbDirections::kPropagated, "propagated"}});
inline const char* ToString(BmsbDirections directions) {
  return kBmsbDirectionsNames.Name(directions);
}

// Assumption 5 (assump:bmsb): the (k, Gamma_sb, p) block martingale small-ball
// constants, either given by the user or certified (issue: BMSB certificate).
struct BmsbSpec {
  bool certify = false;          // [bmsb] certify = true
  BmsbTarget target = BmsbTarget::kT0;  // [bmsb] target
  double target_tau = 0.0;       // target "bound": the sub-sampled time tau >= 0 at which
                                 // the Theorem 2 bound is minimised (0: its sup over tau)
  BmsbDirections directions = BmsbDirections::kNoise;  // [bmsb] directions
  std::optional<int> k;
  std::optional<Eigen::MatrixXd> Gamma_sb;  // (n+m)x(n+m), symmetric positive definite
  std::optional<double> p;
  bool given() const { return k.has_value() && Gamma_sb.has_value() && p.has_value(); }
};

// The numerical constants of prop:estim-bound (Simchowitz et al. 2018, Thm 2.4),
// as printed: the error bound's leading factor c_err (90 in
// eqn:estim-bound-conclusion and def:e), the burn-in factor c_T (10 in
// T >= 10 k / p^2 (...), def:T_0) and c_p (10 in ln(10/p)). [bound.constants]
// may change them, to see how the bound depends on the cited constants.
struct EstimProfile {
  double c_err = 90, c_T = 10, c_p = 10;
};

struct SimulationSpec {
  std::int64_t trials = 1000;
  std::int64_t horizon = 10000;
  std::uint64_t seed = 1;
};

struct Problem {
  std::string name;         // name = "..."
  std::string source_path;  // the plant file it came from ("" when built in code)
  // The --set TABLE.KEY=VALUE overrides applied to it, as given, in order
  // (lib/plant_source.h); empty when none.
  std::vector<std::string> overrides;

  // [plant]
  Eigen::MatrixXd A;   // n x n
  Eigen::MatrixXd B;   // n x m
  Eigen::VectorXd x0;  // n

  // [disturbance]
  DisturbanceLaw w_law = DisturbanceLaw::kGaussian;
  Eigen::MatrixXd Sigma_W;  // n x n covariance, symmetric positive definite
  double w_dof = 0.0;       // Student-t degrees of freedom (only for kStudentT)
  // Sub-Gaussian variance proxy sigma^2 of W (ERRATA E4). For Gaussian W it is
  // lambda_max(Sigma_W) and need not be given; for other sub-Gaussian laws it
  // must be given ([disturbance] subgaussian_proxy).
  std::optional<double> w_subgaussian_proxy;

  // [controller] (alg:control-algorithm)
  double u_max = 0.0;  // U_max > 0
  double C = 0.0;      // excitation bound, 0 < C < u_max
  int kappa = 0;       // block length, 1 <= kappa <= n
  bool kappa_given = false;  // false: kappa defaulted to the controllability index
  ExcitationLaw v_law = ExcitationLaw::kUniformBall;
  Eigen::MatrixXd A0;  // initial estimate \bar A_0, n x n
  Eigen::MatrixXd B0;  // initial estimate \bar B_0, n x m, nonzero

  BmsbSpec bmsb;  // [bmsb]

  // [bound]
  double delta = 0.05;            // failure probability, in (0, 1)
  std::optional<double> epsilon;  // estimation-error level of
                                  // theorem:stability-bound-all-epsilon; default:
                                  // half the upper end of the admissible interval
  EstimProfile estim_profile;     // [bound.constants]

  SimulationSpec simulation;  // [simulation]

  int n() const { return static_cast<int>(A.rows()); }
  int m() const { return static_cast<int>(B.cols()); }
  double D() const { return u_max - C; }  // saturation level of the CE component
};

}  // namespace boundcheck
