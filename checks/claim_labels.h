#pragma once
// The labels of the claims that boundcheck checks: one list for all the families
// of checks, the families in the order RegisterBuiltinChecks registers them
// (checks/registry.cc).
// A label is the claim's LaTeX label in ../shared/paper/paper.tex; a suffix after
// '/' names a variant of that claim's check (the printed constants, the certified
// alternative). These strings are contracts: `--claims`, `--perturb`, the JSON
// key "claim" and the reports use them.

namespace boundcheck::checks {

// Matrix and saturation lemmas (checks/matrix_lemma_checks.h).
inline constexpr const char* kMatrixProductLabel = "lemma:perturb-bound-matrix-product";
inline constexpr const char* kMatrixInverseLabel = "lemma:perturb-bound-matrix-inverse";
inline constexpr const char* kSatFuncLabel = "lemma:sat-func-bound";
inline constexpr const char* kUnitBallLabel = "lemma:unit-ball-error";

// Perturbation and time bounds (checks/deterministic_checks.h).
inline constexpr const char* kControlErrorSimplifiedLabel = "lemma:control-error-simplified";
inline constexpr const char* kControlErrorLabel = "lemma:control-error";
inline constexpr const char* kMatrixPowerLabel = "lemma:perturb-bound-matrix-power";
inline constexpr const char* kMatrixPowerProductLabel = "lemma:perturb-matrix-power-product";
inline constexpr const char* kBoundTimeStableLabel = "lemma:bound-time-stable";
inline constexpr const char* kBoundTimeStablePrintedLabel = "lemma:bound-time-stable/printed";

// Drift conditions, in expectation (checks/expectation_checks.h).
inline constexpr const char* kDriftConditionsLabel = "lemma:stability-deterministic-param";
inline constexpr const char* kMultiStepDriftLabel = "eqn:deterministic-param-bounds";

// Probability claims (checks/probability_checks.h).
inline constexpr const char* kEstimBoundLabel = "prop:estim-bound";
inline constexpr const char* kEstimBoundAllTimeLabel = "prop:estim-bound-all-time";
inline constexpr const char* kStabilityVaryingParamLabel = "prop:stability-random-varying-param";
inline constexpr const char* kStabilityAllEpsilonLabel = "theorem:stability-bound-all-epsilon";
inline constexpr const char* kSimplifiedBoundLabel = "theorem:simplified-bound-v3";
inline constexpr const char* kCombinedMainResultLabel = "eqn:combined-main-result-2";

// The BMSB condition (checks/bmsb_checks.h). The second is the same check on the
// certified alternative of a plant whose BMSB constants are given by hand
// (bounds::Quantities::bmsb_certified): the certificate boundcheck offers must hold
// too. NOT-APPLICABLE when the plant uses the certificate itself (assump:bmsb tests
// it) or the certificate is refused.
inline constexpr const char* kBmsbLabel = "assump:bmsb";
inline constexpr const char* kBmsbCertificateLabel = "assump:bmsb/certificate";

}  // namespace boundcheck::checks
