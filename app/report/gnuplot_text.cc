#include "app/report/gnuplot_text.h"

namespace boundcheck::report {
namespace {

bool IsControl(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u < 0x20 || u == 0x7f;
}

}  // namespace

std::string GnuplotString(std::string_view text) {
  std::string out = "'";
  for (char c : text) {
    if (IsControl(c)) {
      out += ' ';
    } else if (c == '\'' || c == '`') {
      out += "''";  // a quote inside a single-quoted gnuplot string is doubled
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string GnuplotCommentText(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (IsControl(c)) c = ' ';
  }
  return out;
}

}  // namespace boundcheck::report
