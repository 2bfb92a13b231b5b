#pragma once
// One word of a POSIX shell command line that boundcheck prints for a user to
// paste (a replay command in a check's notes, the command line of a report):
// a word of plain characters as it is; otherwise in single quotes (a ' as '\'');
// a word with a control character in bash's $'...' with every control character
// escaped, so that the word stays on one line. Pasted, the word is exactly `s`:
// nothing in it runs. app/report/escape.h renders it for the reports.

#include <string>
#include <string_view>

namespace boundcheck {

std::string ShellWord(std::string_view s);

}  // namespace boundcheck
