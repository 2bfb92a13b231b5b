#include "bounds/plant_inputs.h"

#include <optional>

namespace boundcheck::bounds {

PlantInputs PlantInputsOf(const Problem& problem) {
  return PlantInputsOf(problem, ComputeQuantities(problem));
}

PlantInputs PlantInputsOf(const Problem& problem, const Quantities& q) {
  PlantInputs out;
  if (!q.bmsb_p || !q.Gamma_sb || !q.bmsb_k) {
    out.estimation_reason = "no BMSB constants (assump:bmsb): e, T_0 and p are undefined";
  } else if (!q.subgaussian_proxy) {
    out.estimation_reason = "W has no sub-Gaussian variance proxy (assump:disturbance, ERRATA E4)";
  } else {
    out.estimation_ok = true;
    out.estim = *EstimationInputsOf(problem, q);
  }
  if (const std::optional<DriftInputs> drift = DriftInputsOf(problem, q)) {
    out.drift_ok = true;
    out.drift = *drift;
  } else {
    out.drift_reason = "m_q, M_q undefined (lemma:control-error-simplified; ERRATA F5)";
  }
  return out;
}

}  // namespace boundcheck::bounds
