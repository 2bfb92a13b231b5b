// The paper's numbering (lib/paper_numbers.h) against paper.tex itself, and its
// use in report.md (app/report/paper_citations.h). Cost: milliseconds.
#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "app/report/paper_citations.h"
#include "lib/paper_numbers.h"

namespace {

using boundcheck::PaperNumber;
using boundcheck::report::NumberPaperLabels;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The tokens of a LaTeX text that fix its numbering, one per entry: "begin ENV",
// "end ENV", "label L", "section", "section*", "subsection", "subsection*",
// "newtheorem ENV SHARED-COUNTER-or-- NAME"; comments (from an unescaped %) dropped.
std::vector<std::string> PaperStructure(const std::string& tex) {
  std::string text;
  std::istringstream lines(tex);
  for (std::string line; std::getline(lines, line);) {
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '%' && (i == 0 || line[i - 1] != '\\')) {
        line.resize(i);
        break;
      }
    }
    text += line + "\n";
  }
  static const std::regex token(
      R"(\\(begin|end)\{([^}]*)\}|\\label\{([^}]*)\}|\\(section|subsection|subsubsection)(\*?)\{|\\newtheorem\{([^}]*)\}(?:\[([^\]]*)\])?\{([^}]*)\})");
  std::vector<std::string> out;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), token); it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    if (m[1].matched) {
      out.push_back(m[1].str() + " " + m[2].str());
    } else if (m[3].matched) {
      out.push_back("label " + m[3].str());
    } else if (m[4].matched) {
      out.push_back(m[4].str() + m[5].str());
    } else {
      out.push_back("newtheorem " + m[6].str() + " " + (m[7].matched ? m[7].str() : "-") + " " +
                    m[8].str());
    }
  }
  return out;
}

// The committed structure file (comment lines start with '#').
std::vector<std::string> CommittedStructure() {
  std::vector<std::string> out;
  std::istringstream in(Slurp(BOUNDCHECK_SOURCE_DIR "/tests/app/paper_structure.txt"));
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != '#') out.push_back(line);
  }
  return out;
}

struct Numbered {
  std::string label, kind, number;
  bool operator==(const Numbered&) const = default;
};

std::string Roman(int n) {
  static const std::pair<int, const char*> kDigits[] = {
      {10, "X"}, {9, "IX"}, {5, "V"}, {4, "IV"}, {1, "I"}};
  std::string out;
  for (const auto& [v, s] : kDigits) {
    while (n >= v) {
      out += s;
      n -= v;
    }
  }
  return out;
}

// How LaTeX (amsthm, ieeeconf) numbers the labels of `structure`: each
// \newtheorem environment counts on its own counter or the one named in [...];
// algorithm and figure count themselves (a label inside a subfigure or a
// math display is not theirs); a label right after \section / \subsection is
// the section's, "IV" / "IV-A"; \section* and \subsection* number nothing.
std::vector<Numbered> NumberingOf(const std::vector<std::string>& structure) {
  std::map<std::string, std::pair<std::string, std::string>> theorem_like = {
      {"algorithm", {"algorithm", "Algorithm"}}, {"figure", {"figure", "Figure"}}};  // counter, kind
  const std::vector<std::string> math = {"equation", "equation*", "align",     "align*",
                                         "gather",   "gather*",   "multline",  "multline*",
                                         "eqnarray", "eqnarray*", "subfigure", "subequations"};
  std::map<std::string, int> counter;
  struct Frame {
    std::string env;
    std::string number;  // for a counted environment
  };
  std::vector<Frame> stack;
  std::vector<Numbered> out;
  int section = 0, subsection = 0;
  bool after_heading = false;
  std::string heading;
  for (const std::string& t : structure) {
    std::istringstream words(t);
    std::string what, arg;
    words >> what >> arg;
    const bool was_after_heading = after_heading;
    after_heading = false;
    if (what == "newtheorem") {
      std::string shared, name;
      words >> shared >> name;
      theorem_like[arg] = {shared == "-" ? arg : shared, name};
    } else if (what == "begin") {
      Frame f{arg, ""};
      if (const auto it = theorem_like.find(arg); it != theorem_like.end()) {
        f.number = std::to_string(++counter[it->second.first]);
      }
      stack.push_back(f);
    } else if (what == "end") {
      for (std::size_t k = stack.size(); k-- > 0;) {
        if (stack[k].env == arg) {
          stack.resize(k);
          break;
        }
      }
    } else if (what == "section") {
      ++section;
      subsection = 0;
      heading = Roman(section);
      after_heading = true;
    } else if (what == "subsection") {
      ++subsection;
      heading = Roman(section) + "-" + std::string(1, static_cast<char>('A' + subsection - 1));
      after_heading = true;
    } else if (what == "label") {
      std::optional<Numbered> n;
      for (std::size_t k = stack.size(); k-- > 0;) {
        const Frame& f = stack[k];
        if (std::find(math.begin(), math.end(), f.env) != math.end()) break;  // an equation's
        if (const auto it = theorem_like.find(f.env); it != theorem_like.end()) {
          n = Numbered{arg, it->second.second, f.number};
          break;
        }
      }
      if (!n && was_after_heading) n = Numbered{arg, "Section", heading};
      if (n) out.push_back(*n);
    }
  }
  return out;
}

std::vector<Numbered> Table() {
  std::vector<Numbered> out;
  for (const PaperNumber& p : boundcheck::PaperNumbers()) {
    out.push_back({std::string(p.label), std::string(p.kind), std::string(p.number)});
  }
  return out;
}

std::string Text(const std::vector<Numbered>& v) {
  std::string s;
  for (const Numbered& n : v) s += n.kind + " " + n.number + " (" + n.label + ")\n";
  return s;
}

}  // namespace

TEST_CASE("ThePaperNumbersTableIsTheNumberingOfPaperTex", "[paper-numbers]") {
  const std::vector<Numbered> parsed = NumberingOf(CommittedStructure());
  REQUIRE(!parsed.empty());
  CHECK(Text(Table()) == Text(parsed));
  // The numbers the issue names.
  CHECK(boundcheck::PaperNumberOf("theorem:stability-bound-all-epsilon") == "Theorem 2");
  CHECK(boundcheck::PaperNumberOf("assump:large-sat-level") == "Assumption 4");
  CHECK(boundcheck::PaperNumberOf("lemma:bound-time-stable/printed") == "Lemma 3");
  CHECK(boundcheck::PaperNumberOf("lemma:unit-ball-error") == "Lemma 10");  // the supplement's
  CHECK(!boundcheck::PaperNumberOf("def:e"));  // an equation's label
  CHECK(!boundcheck::PaperNumberOf("eqn:closed-loop-system"));
  CHECK(boundcheck::CiteLabel("prop:estim-bound") == "Proposition 1 (prop:estim-bound)");
  CHECK(boundcheck::CiteLabel("assump:bmsb/certificate") ==
        "Assumption 5 (assump:bmsb/certificate)");
}

TEST_CASE("TheCommittedStructureIsPaperTexs", "[paper-numbers]") {
  // ../shared/paper/paper.tex is beside the repository on the project's machines,
  // not in a fresh clone: there the committed structure stands for it.
  const std::string paper = BOUNDCHECK_SOURCE_DIR "/../shared/paper/paper.tex";
  const std::string tex = Slurp(paper);
  if (tex.empty()) {
    WARN("no " << paper << ": the committed tests/app/paper_structure.txt is not compared");
    return;
  }
  CHECK(PaperStructure(tex) == CommittedStructure());
}

TEST_CASE("TheNumberingParserSeesSharedCountersAndEquationLabels", "[paper-numbers]") {
  // Negative controls of the parser the table is compared with: with a shared
  // counter the first lemma after a theorem is Lemma 2, a label in a display
  // inside a theorem is the equation's, \section* numbers nothing.
  const std::string tex =
      "\\newtheorem{theorem}{Theorem}\n\\newtheorem{lemma}[theorem]{Lemma}\n"
      "\\section*{Intro}\\label{sec:star}\n\\section{One}\\label{sec:one}\n"
      "\\begin{theorem}\\label{theorem:a}\n\\begin{align} x \\label{eqn:x} \\end{align}\n"
      "\\end{theorem}\n% \\begin{lemma}\\label{lemma:commented}\\end{lemma}\n"
      "\\subsection{Sub}\\label{sec:sub}\n\\begin{lemma}\\label{lemma:b}\\end{lemma}\n";
  const std::vector<Numbered> n = NumberingOf(PaperStructure(tex));
  CHECK(Text(n) == "Section I (sec:one)\nTheorem 1 (theorem:a)\nSection I-A (sec:sub)\n"
                   "Lemma 2 (lemma:b)\n");
  // The same without the shared counter: Lemma 1, which the paper's table says.
  const std::string own = std::regex_replace(tex, std::regex("\\[theorem\\]"), "");
  CHECK(Text(NumberingOf(PaperStructure(own))).find("Lemma 1 (lemma:b)") != std::string::npos);
}

TEST_CASE("ReportTextGetsThePaperNumbersBesideItsLabels", "[paper-numbers]") {
  CHECK(NumberPaperLabels("holds (theorem:stability-bound-all-epsilon; per τ)") ==
        "holds (Theorem 2 (theorem:stability-bound-all-epsilon); per τ)");
  CHECK(NumberPaperLabels("| assump:reachable/norm | ‖A‖ ≤ 1 |") ==
        "| Assumption 2 (assump:reachable/norm) | ‖A‖ ≤ 1 |");
  CHECK(NumberPaperLabels("lemma:sat-func-bound, lemma:unit-ball-error.") ==
        "Lemma 9 (lemma:sat-func-bound), Lemma 10 (lemma:unit-ball-error).");
  // Left alone: equations, code spans, link targets, labels already cited, other words.
  const std::vector<std::string> unchanged = {
      "def:e and def:T_0 (F3), eqn:closed-loop-system",
      "run `--claims assump:bmsb/certificate` again",
      "see [section 3.1](#31-bmsb-certificate-assumption-5-assumpbmsb)",
      "Theorem 2 (theorem:stability-bound-all-epsilon)",
      "Assumption 4, assump:large-sat-level",
      "F5:nonsingular-A, xassump:bmsb, assump:unknown-label",
  };
  for (const std::string& s : unchanged) {
    INFO(s);
    CHECK(NumberPaperLabels(s) == s);
  }
  const std::string once = NumberPaperLabels("theorem:simplified-bound-v3 and alg:control-algorithm");
  CHECK(once == "Theorem 1 (theorem:simplified-bound-v3) and Algorithm 1 (alg:control-algorithm)");
  CHECK(NumberPaperLabels(once) == once);
}
