#include "lib/paper_numbers.h"

#include <array>

namespace boundcheck {
namespace {

// In the order of paper.tex (its \input files in the order root.tex reads them).
constexpr std::array<PaperNumber, 32> kPaperNumbers = {{
    {"sec:problem", "Section", "II"},
    {"assump:disturbance", "Assumption", "1"},
    {"assump:reachable", "Assumption", "2"},
    {"sec:method", "Section", "III"},
    {"alg:control-algorithm", "Algorithm", "1"},
    {"assump:exciting-noise", "Assumption", "3"},
    {"assump:large-sat-level", "Assumption", "4"},
    {"def:bmsb", "Definition", "1"},
    {"assump:bmsb", "Assumption", "5"},
    {"theorem:simplified-bound-v3", "Theorem", "1"},
    {"sec:results", "Section", "IV"},
    {"sec:estimation-error-bounds", "Section", "IV-A"},
    {"prop:estim-bound", "Proposition", "1"},
    {"prop:estim-bound-all-time", "Proposition", "2"},
    {"sec:stability-bounds", "Section", "IV-B"},
    {"lemma:control-error-simplified", "Lemma", "1"},
    {"prop:geometric-stability", "Proposition", "3"},
    {"lemma:stability-deterministic-param", "Lemma", "2"},
    {"remark:lemma-stability-deterministic-param", "Remark", "6"},
    {"prop:stability-random-varying-param", "Proposition", "4"},
    {"theorem:stability-bound-all-epsilon", "Theorem", "2"},
    {"lemma:bound-time-stable", "Lemma", "3"},
    {"sec:sim", "Section", "V"},
    {"fig:median-90-plots", "Figure", "1"},
    {"sec:conclusion", "Section", "VI"},
    {"lemma:control-error", "Lemma", "4"},
    {"lemma:perturb-bound-matrix-product", "Lemma", "5"},
    {"lemma:perturb-bound-matrix-inverse", "Lemma", "6"},
    {"lemma:perturb-bound-matrix-power", "Lemma", "7"},
    {"lemma:perturb-matrix-power-product", "Lemma", "8"},
    {"lemma:sat-func-bound", "Lemma", "9"},
    {"lemma:unit-ball-error", "Lemma", "10"},
}};

}  // namespace

std::span<const PaperNumber> PaperNumbers() { return kPaperNumbers; }

std::optional<std::string> PaperNumberOf(std::string_view label) {
  label = label.substr(0, label.find('/'));
  for (const PaperNumber& p : kPaperNumbers) {
    if (p.label == label) return std::string(p.kind) + " " + std::string(p.number);
  }
  return std::nullopt;
}

std::string CiteLabel(std::string_view label) {
  const std::optional<std::string> number = PaperNumberOf(label);
  return number ? *number + " (" + std::string(label) + ")" : std::string(label);
}

}  // namespace boundcheck
