#pragma once
// The escapers of the report's output languages: the one place where text that
// came from outside (plant names, plant file names, the command line, --set
// values, shard files, check texts, summary titles, paragraphs and folder names)
// is made inert before it is put into a document (../shared/design/
// trust-boundaries.md, crossing 2; docs/report.md, "Rendering").
//
//   GFM (report.md, checks.md, the summary's report.md)
//     MarkdownText       inline text, safe anywhere in a line (also at its start)
//     MarkdownLinkText   the text of a link or an image ([TEXT](...), ![TEXT](...))
//     MarkdownLinkTarget a relative path as a link destination
//     CodeSpan           text shown verbatim in a code span
//     Cell               Markdown made safe for one GFM table cell ('|')
//     GfmEscape          the post-pass over a whole document (emphasis)
//   HTML (report.html): SafeHtmlDocument, the filter between pandoc's reader and
//     its writer (report_writer.h runs both, sandboxed)
//   gnuplot (figure scripts and data files): GnuplotString, GnuplotCommentText;
//     the SVG text gnuplot writes from them is XML-escaped by gnuplot itself
//   POSIX shell (the commands a report prints): ShellWord
//   TOML (plant.toml beside a report): TomlString, lib/plant_source.h (lib/ is
//     below app/), whose TomlText also keeps its header comment to one line.
//
// Each escaper leaves ordinary text byte for byte as it is (letters, digits,
// spaces, the report's formulas such as |X̄_τ| or x_0), so reports of
// ordinary inputs do not change; what it changes is exactly what the
// language would otherwise read as syntax.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace boundcheck::report {

// --- GFM ---------------------------------------------------------------------

// `text` as inline GFM text that renders as itself and starts nothing:
// - control characters (a newline would end the line and start a block) become spaces;
// - backslash escapes for: '`' (code spans), '*' and '~' (emphasis, strikethrough), '_'
//   unless inside a word (x_0, X̄_τ: never emphasis), '<' before a letter, '/', '!' or
//   '?' (raw HTML, comments, autolinks), '&' before a letter or '#' (entity
//   references), ']' before '(', '[' or ':' (links, images, reference definitions),
//   and '\' before punctuation (so no escape of ours can be undone);
// - a first character (after leading blanks) that could open a block at the start of a
//   line ('#', '>', '-', '+', '=', '[', a number and '.' or ')') escaped.
// '|' is escaped by Cell, not here: outside a table it is plain text.
std::string MarkdownText(std::string_view text);

// MarkdownText, except that a code span the text opens and closes itself is kept
// as it is (check notes write `simulate --frozen`): its content renders verbatim,
// as code, so nothing in it is markup. A backtick without its partner is escaped,
// and so is a ``` fence at the start. For text that has its line (or a line with no
// other code span) to itself.
std::string MarkdownTextWithCode(std::string_view text);

// MarkdownText, and every '[' or ']' that has no partner escaped, so the text cannot
// end the brackets it is put in: for "[TEXT](target)" and "![TEXT](image)".
std::string MarkdownLinkText(std::string_view text);

// A relative path as the destination of a GFM link: every byte but ASCII letters,
// digits and "-._~/" percent-encoded (a space, ')', '<', ':' of a scheme, a newline),
// so the destination ends where it should and names no scheme.
std::string MarkdownLinkTarget(std::string_view path);

// `text` as one GFM code span: a backtick fence one longer than the longest run of
// backticks in it (so no backtick inside closes it), padded with a space when it
// starts or ends with a backtick or a space; control characters become spaces.
std::string CodeSpan(std::string_view text);

// Markdown made safe for one cell of a GFM table: `|` escaped as `\|` (GFM splits
// rows at every unescaped `|`, inside code spans too), newlines as spaces. Every
// cell of every table goes through it (text from outside through MarkdownText
// first).
std::string Cell(std::string_view markdown);

// GFM-safe Markdown: outside code spans and link targets, escapes every '_',
// '~' and every '*' that is not part of a "**" bold marker, so that formulas
// (R_*, θ̂_T − θ_*) never turn into emphasis or strikethrough. The report
// writes no single-'*' italics for this reason. Applied to a whole document
// after it is written (escapes already made are kept).
std::string GfmEscape(const std::string& markdown);

// --- HTML --------------------------------------------------------------------

// A pandoc document (its JSON AST) made safe to write as HTML:
// - every raw HTML or other raw element (RawBlock, RawInline) removed;
// - every image replaced by its description, except a report figure: `figure`
//   is asked for the image's target and returns its data URI (the SVG of the report
//   folder, embedded) or nullopt;
// - every link whose destination is not "#fragment", http(s):// or a relative
//   path without a scheme (no "javascript:", "data:", "file:", "//host") replaced
//   by its text;
// - the key=value attributes of every element dropped;
// - the metadata replaced by pagetitle = `title` (pandoc's writer escapes it).
nlohmann::json SafeHtmlDocument(
    const nlohmann::json& ast, const std::string& title,
    const std::function<std::optional<std::string>(const std::string&)>& figure);

// `bytes` in base64 (RFC 4648, with padding), for data URIs.
std::string Base64(std::string_view bytes);

// --- gnuplot -----------------------------------------------------------------
// gnuplot expands `command` (backquotes) on its command line and in double-quoted
// strings, and a newline inside a string ends the command, so text from a plant
// file or a report folder written by someone else could run a command if it were
// pasted into a script as is. Every piece of text is therefore written as a
// single-quoted gnuplot string (no escapes, no backquote substitution, no macro
// expansion inside it), with control characters replaced by spaces and backquotes
// by plain quotes, so the result is one inert string token whatever the input.
// (Scripts set `noenhanced` on every text, so '^' and '_' are not markup either.)

// `text` as one single-quoted gnuplot string literal, e.g.
//   GnuplotString("it's `x`") == "'it''s ''x'''".
std::string GnuplotString(std::string_view text);

// `text` for a one-line comment of a gnuplot script or data file ("# TEXT"):
// control characters (a newline would end the comment and start a command or a
// data line) replaced by spaces, and a final backslash (a continuation) followed by
// a space.
std::string GnuplotCommentText(std::string_view text);

// --- POSIX shell -------------------------------------------------------------

// `s` as one word of a POSIX shell command: as it is when it holds only
// letters, digits and "-_=.,:/+"; else single-quoted; with control characters
// (a newline) in bash's $'...' form, so the word stays on one line.
std::string ShellWord(std::string_view s);

}  // namespace boundcheck::report
