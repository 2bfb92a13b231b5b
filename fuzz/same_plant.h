#pragma once
// The fuzzers' oracle of the plant writer (issue 26, class 6: the plant.toml beside
// a report is the plant that ran): a plant accepted by a reader, written out as
// TOML (PlantSource::toml_text) and read back, must be the same plant, every
// number to the bit. A difference is a finding: abort, so that libFuzzer keeps
// the input.
#include <cstdio>
#include <cstdlib>

#include "lib/problem.h"

namespace boundcheck::fuzz {

inline void RequireSamePlant(const Problem& a, const Problem& b) {
  const bool same =
      a.name == b.name && a.A == b.A && a.B == b.B && a.x0 == b.x0 && a.w_law == b.w_law &&
      a.Sigma_W == b.Sigma_W && a.w_dof == b.w_dof &&
      a.w_subgaussian_proxy == b.w_subgaussian_proxy && a.u_max == b.u_max && a.C == b.C &&
      a.kappa == b.kappa && a.v_law == b.v_law && a.A0 == b.A0 && a.B0 == b.B0 &&
      a.bmsb.certify == b.bmsb.certify && a.bmsb.target == b.bmsb.target &&
      a.bmsb.target_tau == b.bmsb.target_tau && a.bmsb.directions == b.bmsb.directions &&
      a.bmsb.k == b.bmsb.k &&
      a.bmsb.Gamma_sb.has_value() == b.bmsb.Gamma_sb.has_value() &&
      (!a.bmsb.Gamma_sb || *a.bmsb.Gamma_sb == *b.bmsb.Gamma_sb) && a.bmsb.p == b.bmsb.p &&
      a.delta == b.delta && a.epsilon == b.epsilon &&
      a.estim_profile.c_err == b.estim_profile.c_err &&
      a.estim_profile.c_T == b.estim_profile.c_T && a.estim_profile.c_p == b.estim_profile.c_p &&
      a.simulation.trials == b.simulation.trials && a.simulation.horizon == b.simulation.horizon &&
      a.simulation.seed == b.simulation.seed;
  if (!same) {
    std::fprintf(stderr, "the plant as written (toml_text) reads back to another plant\n");
    std::abort();
  }
}

}  // namespace boundcheck::fuzz
