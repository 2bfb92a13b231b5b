#pragma once
// The plant's inputs of the paper's bounds, each with the reason it is missing: the
// estimation inputs (def:e, def:T_0; bounds/estim_bound_all_time.h) and the drift inputs
// (def:lambda, def:beta; bounds/drift.h), built from the quantities of one run exactly as
// bounds::ComputeQuantities builds them (EstimationInputsOf, DriftInputsOf), with the
// plant's [bound.constants] profile. The probability checks read them
// (checks/probability_checks.h); the reasons are what their notes say when one is missing.

#include <string>

#include "bounds/drift.h"
#include "bounds/estim_bound_all_time.h"
#include "bounds/quantities.h"
#include "lib/problem.h"

namespace boundcheck::bounds {

// ok = false (with the reason) when the plant lacks what the inputs need (BMSB
// constants, a sub-Gaussian proxy; m_q and M_q).
struct PlantInputs {
  bool estimation_ok = false;
  std::string estimation_reason;
  EstimationInputs estim;
  bool drift_ok = false;
  std::string drift_reason;
  DriftInputs drift;
};
PlantInputs PlantInputsOf(const Problem& problem, const Quantities& q);
PlantInputs PlantInputsOf(const Problem& problem);  // computes the quantities

}  // namespace boundcheck::bounds
