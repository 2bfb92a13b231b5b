#pragma once
// The paper's own numbering beside its labels in report.md (issue 30 item 4):
// "theorem:stability-bound-all-epsilon" becomes "Theorem 2
// (theorem:stability-bound-all-epsilon)", from the one table lib/paper_numbers.h.

#include <string>
#include <string_view>

namespace boundcheck::report {

// Every label of the paper that it numbers (lib/paper_numbers.h; with a variant
// suffix "/..." too) gets its number in front: "KIND N (LABEL)". Left as they
// are: labels the paper does not number (equations), labels inside a code span
// (`...`: what one types, e.g. a --claims value) or a link target ("](...)"), and
// labels already cited with their number ("Theorem 2 (theorem:...)",
// "Theorem 2, theorem:..."). Applying it twice changes nothing more.
std::string NumberPaperLabels(std::string_view markdown);

}  // namespace boundcheck::report
