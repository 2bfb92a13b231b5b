#pragma once
// Text that goes into a gnuplot script (titles, labels, key entries, file
// names). gnuplot expands `command` (backquotes) on its command line and in
// double-quoted strings, and a newline inside a string ends the command, so
// text from a plant file or a report folder written by someone else could run
// a command if it were pasted into a script as is. Every piece of text is
// therefore written as a single-quoted gnuplot string (no escapes, no
// backquote substitution, no macro expansion inside it), with control
// characters replaced by spaces and backquotes by plain quotes, so the
// result is one inert string token whatever the input.

#include <string>
#include <string_view>

namespace boundcheck::report {

// `text` as one single-quoted gnuplot string literal, e.g.
//   GnuplotString("it's `x`") == "'it''s ''x'''".
std::string GnuplotString(std::string_view text);

// `text` for a one-line comment of a gnuplot data file ("# TEXT"): control
// characters (a newline would start a data line) replaced by spaces.
std::string GnuplotCommentText(std::string_view text);

}  // namespace boundcheck::report
