#pragma once
// The paper's own numbering of its labels (../shared/paper/paper.tex): which
// "Theorem 2", "Assumption 4", "Lemma 10" each LaTeX label is, so that the
// report and the docs can cite a claim as the paper prints it,
// "Theorem 2 (theorem:stability-bound-all-epsilon)".
//
// How the paper numbers (paper.tex, mathsetup.tex): \newtheorem{theorem},
// {lemma}, {proposition}, {assumption}, {definition} and {remark} each have
// their own counter (no shared counter, no \counterwithin), so "Lemma 3" is the
// third lemma whatever theorems came before it; the counters run on through
// the Supplementary Materials (\section* does not reset them); the algorithm
// environment counts algorithms, figure the figures (not their subfigures); sections are numbered I, II, ... and
// subsections A, B, ... as ieeeconf prints them ("Section IV-A"). Equation
// labels (eqn:..., and def:e, def:T_0, ... which label equations) have no entry:
// the paper numbers only the equations it references (showonlyrefs).
// tests/app/paper_numbers_test.cc parses paper.tex and compares it to this table.

#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace boundcheck {

struct PaperNumber {
  std::string_view label;   // the LaTeX label, e.g. "assump:large-sat-level"
  std::string_view kind;    // "Theorem", "Lemma", "Proposition", "Assumption", "Definition",
                            // "Remark", "Algorithm", "Section"
  std::string_view number;  // "4", or a section's "IV-A"
};

// Every numbered label of the paper, in the paper's order.
std::span<const PaperNumber> PaperNumbers();

// "Assumption 4" for "assump:large-sat-level"; a variant suffix after '/' (the
// checks' "lemma:bound-time-stable/printed") is ignored. nullopt for a label the
// paper does not number (an equation's, or one that is not the paper's).
std::optional<std::string> PaperNumberOf(std::string_view label);

// "Theorem 2 (theorem:stability-bound-all-epsilon)" when the paper numbers the
// label, else the label alone.
std::string CiteLabel(std::string_view label);

}  // namespace boundcheck
