#pragma once
// The presentation of the slack ledger (docs/ledger.md; ../shared/design/slack-ledger.md
// §3.2) as text: the terminal table `boundcheck ledger` prints, the Markdown of the report
// section "Slack ledger (theorem:stability-bound-all-epsilon)" (`certify --ledger`; the
// same body is `ledger --out DIR`'s ledger.md) and the summary's one sentence. All of
// them read a ledger::LedgerResult (app/report/ledger.h) and compute nothing:
//   Table 1  per link: labels, constant, paper value, substitute (class), link slack,
//            elasticity, d log10 of T_0, tau_0', ln K, B(tau*), tau_inf one at a time and
//            cumulative (proof order);
//   Table 2  the running values of each cumulative chain;
//   Table 3  the Shapley values by branch (they sum to the total);
//   the static factor table of tau_0' (design §1.4), every substitute's class and what it
//   rests on, and the sentence that the paper's chain stays the certificate.

#include <string>
#include <vector>

#include "app/report/ledger.h"
#include "app/report/report_figures.h"
#include "lib/problem.h"

namespace boundcheck::report {

class MarkdownOut;

// The terminal table (the default output of `boundcheck ledger`).
std::string LedgerText(const Problem& problem, const ledger::LedgerResult& result);

// The section body (Markdown, without its heading) into `out`; `figures` are the outcomes
// of DrawLedgerFigures (ledger_figures.h), drawn in the same folder.
void WriteLedgerMarkdown(const ledger::LedgerResult& result,
                         const std::vector<FigureOutcome>& figures, MarkdownOut& out);

// `ledger --out DIR`'s ledger.md: a title line, then the section body.
std::string LedgerMarkdownPage(const Problem& problem, const ledger::LedgerResult& result,
                               const std::vector<FigureOutcome>& figures);

// The summary's sentence: which substitute (S, C or X) costs most orders of tau_0' one at
// a time, and how many of its orders ("The estimation envelope of prop:estim-bound-all-time
// costs 12.3 of the 21.6 orders of τ_0' (class C, one at a time)."), then where the headline
// chain ends. "" when no substitute moved tau_0'.
std::string LedgerSummarySentence(const ledger::LedgerResult& result);

}  // namespace boundcheck::report
