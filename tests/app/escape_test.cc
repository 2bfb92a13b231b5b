// The escapers of the report's output languages (app/report/escape.h): each
// leaves ordinary text as it is and makes the syntax of its language inert.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "app/report/escape.h"
#include "app/report/markdown.h"
#include "app/report/process.h"
#include "app/report/report_writer.h"
#include "lib/plant_file.h"
#include "tests/test_support.h"

namespace boundcheck::report {
namespace escape_test {
namespace {

using Json = nlohmann::json;

TEST_CASE("MarkdownTextLeavesOrdinaryTextAsItIs", "[report][escape]") {
  for (const std::string s :
       {"example-certified", "paper-plant-1 (uncontrolled)", "|X_t| over 100 trials, x0 = [1, 1]",
        "M_V̄ + M_W̄ and X̄_τ", "tau_0' <= L_2 + L_1 ln(1/delta)", "p < 0.05, LHS > bound",
        "fig:sim-compare-x0: plant 1 from x0 = 0, [5, 5], [10, 10]"}) {
    CHECK(MarkdownText(s) == s);
  }
  // What GfmEscape would make of them anyway: the same bytes.
  CHECK(MarkdownText("V_t ~ U(-C, C)") == "V_t \\~ U(-C, C)");
  CHECK(MarkdownText("‖R_*^†‖") == "‖R\\_\\*^†‖");
}

TEST_CASE("MarkdownTextNeutralisesHtmlLinksImagesCodeAndEmphasis", "[report][escape]") {
  CHECK(MarkdownText("<script>alert(1)</script>") == "\\<script>alert(1)\\</script>");
  CHECK(MarkdownText("a <img src=x onerror=alert(1)>") == "a \\<img src=x onerror=alert(1)>");
  CHECK(MarkdownText("<!-- x -->") == "\\<!-- x -->");
  CHECK(MarkdownText("&lt;b&gt; &#60;") == "\\&lt;b\\&gt; \\&#60;");
  CHECK(MarkdownText("![x](/etc/passwd)") == "![x\\](/etc/passwd)");
  CHECK(MarkdownText("x [a](javascript:alert(1))") == "x [a\\](javascript:alert(1))");
  CHECK(MarkdownText("x [r][1]") == "x [r\\][1]");
  CHECK(MarkdownText("`code` **bold** _em_ ~~del~~") ==
        "\\`code\\` \\*\\*bold\\*\\* \\_em\\_ \\~\\~del\\~\\~");
  CHECK(MarkdownText("a\\<b") == "a\\\\\\<b");  // an escape of its own cannot undo ours
  CHECK(MarkdownText("‖_x_‖") == "‖\\_x\\_‖");    // '_' beside Unicode punctuation
}

TEST_CASE("MarkdownTextStartsNoBlock", "[report][escape]") {
  CHECK(MarkdownText("a\nb\r\n# c") == "a b  # c");
  CHECK(MarkdownText("# heading") == "\\# heading");
  CHECK(MarkdownText("   > quote") == "   \\> quote");
  CHECK(MarkdownText("- item") == "\\- item");
  CHECK(MarkdownText("12. item") == "12\\. item");
  CHECK(MarkdownText("[x]: javascript:alert(1)") == "\\[x\\]: javascript:alert(1)");
  CHECK(MarkdownText("    code") == "    code");  // an indented code block at most: inert
  CHECK(MarkdownText("  # x") == "  \\# x");
}

TEST_CASE("MarkdownTextWithCodeKeepsOnlyCodeSpansItCloses", "[report][escape]") {
  CHECK(MarkdownTextWithCode("(`simulate --frozen` freezes)") == "(`simulate --frozen` freezes)");
  CHECK(MarkdownTextWithCode("`<script>` <b>") == "`<script>` \\<b>");
  CHECK(MarkdownTextWithCode("a ` b `` c") == "a \\` b \\`\\` c");
  CHECK(MarkdownTextWithCode("```x```") == "\\`\\`\\`x\\`\\`\\`");
}

TEST_CASE("MarkdownLinkTextEscapesOnlyUnpairedBrackets", "[report][escape]") {
  CHECK(MarkdownLinkText("x0 = [5, 5], [10, 10]") == "x0 = [5, 5], [10, 10]");
  CHECK(MarkdownLinkText("a]b") == "a\\]b");
  CHECK(MarkdownLinkText("a[b") == "a\\[b");
  CHECK(MarkdownLinkText("[a](javascript:x)") == "\\[a\\](javascript:x)");
}

TEST_CASE("MarkdownLinkTargetPercentEncodesAllButAPlainPath", "[report][escape]") {
  CHECK(MarkdownLinkTarget("../paper-plant-1_x/report.md") == "../paper-plant-1_x/report.md");
  CHECK(MarkdownLinkTarget("javascript:alert(1)/report.md") ==
        "javascript%3Aalert%281%29/report.md");
  CHECK(MarkdownLinkTarget("a b\n<c>") == "a%20b%0A%3Cc%3E");
}

TEST_CASE("CodeSpanCannotBeClosedFromInside", "[report][escape]") {
  CHECK(CodeSpan("boundcheck certify plant.toml") == "`boundcheck certify plant.toml`");
  CHECK(CodeSpan("a`b") == "``a`b``");
  CHECK(CodeSpan("a``b`") == "``` a``b` ```");
  CHECK(CodeSpan("x\ny") == "`x y`");
  CHECK(CodeSpan("") == "` `");
}

TEST_CASE("CellEscapesEveryPipe", "[report][escape]") {
  CHECK(Cell("M_W̄ = ln E e^{|W̄_τ|}") == "M_W̄ = ln E e^{\\|W̄_τ\\|}");
  CHECK(Cell("a\nb") == "a b");
  // Outside text: MarkdownText first, then Cell; no pipe is left unescaped.
  CHECK(Cell(MarkdownText("a\\|b")) == "a\\\\\\|b");
}

TEST_CASE("ShellWordKeepsAWordOnOneLine", "[report][escape]") {
  CHECK(ShellWord("plant.toml") == "plant.toml");
  CHECK(ShellWord("it's") == "'it'\\''s'");
  CHECK(ShellWord("a\nb'c") == "$'a\\nb\\'c'");
}

TEST_CASE("GnuplotStringIsOneInertToken", "[report][escape]") {
  CHECK(GnuplotString("it's `x`") == "'it''s ''x'''");
  CHECK(GnuplotString("a\nb") == "'a b'");
  CHECK(GnuplotCommentText("a\nb") == "a b");
}

TEST_CASE("Base64MatchesRfc4648", "[report][escape]") {
  CHECK(Base64("") == "");
  CHECK(Base64("f") == "Zg==");
  CHECK(Base64("fo") == "Zm8=");
  CHECK(Base64("foo") == "Zm9v");
  CHECK(Base64("foobar") == "Zm9vYmFy");
}

TEST_CASE("SafeHtmlDocumentRemovesRawHtmlForeignImagesAndScriptLinks", "[report][escape]") {
  const auto str = [](const std::string& s) { return Json{{"t", "Str"}, {"c", s}}; };
  const auto image = [&](const std::string& url) {
    return Json{{"t", "Image"}, {"c", Json::array({Json::array({"", Json::array(), Json::array()}),
                                                   Json::array({str("alt")}),
                                                   Json::array({url, ""})})}};
  };
  const auto link = [&](const std::string& url) {
    return Json{{"t", "Link"},
                {"c", Json::array({Json::array({"", Json::array(), Json::array({Json::array({"onclick", "x"})})}),
                                   Json::array({str("text")}), Json::array({url, ""})})}};
  };
  const Json para = {{"t", "Para"},
                     {"c", Json::array({image("fig-a.svg"), image("/etc/passwd"), link("#a"),
                                        link("javascript:alert(1)"), link("../x/report.md"),
                                        link("data:text/html,x"), link("//host/x"),
                                        Json{{"t", "RawInline"}, {"c", Json::array({"html", "<img>"})}}})}};
  const Json ast = {{"pandoc-api-version", Json::array({1, 22})},
                    {"meta", Json{{"title", Json{{"t", "MetaString"}, {"c", "<x>"}}}}},
                    {"blocks", Json::array({para, Json{{"t", "RawBlock"},
                                                       {"c", Json::array({"html", "<script>"})}}})}};
  const Json safe = SafeHtmlDocument(ast, "T", [](const std::string& url) -> std::optional<std::string> {
    if (url == "fig-a.svg") return "data:image/svg+xml;base64,PHN2Zy8+";
    return std::nullopt;
  });
  REQUIRE(safe["blocks"].size() == 1);  // the RawBlock is gone
  const Json& inlines = safe["blocks"][0]["c"];
  REQUIRE(inlines.size() == 7);  // the RawInline is gone
  CHECK(inlines[0]["t"] == "Image");
  CHECK(inlines[0]["c"][2][0] == "data:image/svg+xml;base64,PHN2Zy8+");
  CHECK(inlines[1]["t"] == "Span");  // not a figure: its description only
  CHECK(inlines[2]["t"] == "Link");
  CHECK(inlines[2]["c"][0][2].empty());  // no key=value attributes
  CHECK(inlines[3]["t"] == "Span");
  CHECK(inlines[4]["t"] == "Link");
  CHECK(inlines[5]["t"] == "Span");
  CHECK(inlines[6]["t"] == "Span");
  CHECK(safe["meta"] == Json{{"pagetitle", Json{{"t", "MetaString"}, {"c", "T"}}}});
  CHECK(safe["pandoc-api-version"] == ast["pandoc-api-version"]);
}

bool HaveTool(const std::string& name) {
  return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0;
}

void WriteFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// The HTML cmark-gfm makes of a Markdown text (tables on).
std::string GfmHtml(const std::filesystem::path& folder, const std::string& markdown) {
  WriteFile(folder / "in.md", markdown);
  const ProgramResult r = RunProgram({"cmark-gfm", "-e", "table", (folder / "in.md").string()});
  REQUIRE(r.ok());
  return r.output;
}

// Hostile texts where a merged shard puts them: a check's claim, title, notes,
// family-wise decision and the note on its violating point.
TEST_CASE("CheckTextsFromAShardRenderAsText", "[report][escape]") {
  if (!HaveTool("cmark-gfm")) {
    WARN("cmark-gfm is not installed");
    return;
  }
  CertifyOptions o;
  o.no_checks = true;
  Problem p = LoadPlantFile(testing::CommittedPlant("example.toml"));
  p.simulation.trials = 16;
  p.simulation.horizon = 100;
  CertifyData d = RunCertify(p, "", o);
  d.checks = checks::RunReport{};
  checks::CheckResult c;
  c.claim = "lemma:x`<script>alert(1)</script>";
  c.title = "`<img src=x onerror=alert(1)>` | a | b |";
  c.notes = "n\n# h\n<iframe src=x>\n[a](javascript:alert(1)) ![i](/etc/passwd)";
  c.familywise = "<body onload=alert(1)>";
  c.violating_point = Eigen::VectorXd::Zero(2);
  c.violating_point_note = "]( <svg onload=alert(1)>";
  c.verdict = checks::Verdict::kFail;
  d.checks->results.push_back(c);
  const testing::TempDir tmp;
  for (const std::string& md : {RenderMarkdown(d, {}), RenderChecksMarkdown(d)}) {
    const std::string html = GfmHtml(tmp.path(), md);
    for (const char* injected : {"<script", "<img", "<iframe", "<body", "<svg", "href=\"javascript",
                                 "<h1>h", "src=\"/etc"}) {
      INFO(injected);
      CHECK(html.find(injected) == std::string::npos);
    }
  }
  // The verdict table keeps its 10 cells in the row of the hostile check.
  const std::string html = GfmHtml(tmp.path(), RenderMarkdown(d, {}));
  const std::size_t row = html.find("lemma:x");
  REQUIRE(row != std::string::npos);
  const std::size_t begin = html.rfind("<tr>", row), end = html.find("</tr>", row);
  std::size_t cells = 0;
  for (std::size_t at = begin; (at = html.find("<td", at + 1)) < end;) ++cells;
  CHECK(cells == 10);
}

// report.html is made through the HTML filter whatever report.md holds: raw HTML,
// an image naming a system file, a link to javascript:.
TEST_CASE("WriteHtmlPassesNoRawHtmlAndEmbedsOnlyTheReportsFigures", "[report][escape]") {
  if (!HaveTool("pandoc")) {
    WARN("pandoc is not installed");
    return;
  }
  const testing::TempDir tmp;
  const std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"4\" height=\"4\"/>";
  WriteFile(tmp.path() / "fig-a.svg", svg);
  WriteFile(tmp.path() / "fig-b.svg", svg);  // in the folder, but not a figure of the report
  WriteFile(tmp.path() / "report.md",
            "# T\n\n<!-- marker -->\n\n![a](fig-a.svg)\n\n![b](fig-b.svg)\n\n![x](/etc/hostname)\n\n"
            "<script>alert(1)</script>\n\nx <img src=x onerror=alert(1)> y\n\n"
            "[a](javascript:alert(1)) [b](#t) [c](checks.md)\n");
  REQUIRE(WriteHtml(tmp.path(), "boundcheck certificate: <x>", {"fig-a.svg"}).empty());
  const std::string html = testing::Slurp(tmp.path() / "report.html");
  CHECK(html.find("<script") == std::string::npos);
  CHECK(html.find("onerror") == std::string::npos);
  CHECK(html.find("javascript:") == std::string::npos);
  CHECK(html.find("marker") == std::string::npos);
  CHECK(html.find("/etc/hostname") == std::string::npos);
  CHECK(html.find("data:application") == std::string::npos);
  CHECK(html.find("fig-b.svg") == std::string::npos);
  CHECK(html.find("data:image/svg+xml;base64," + Base64(svg)) != std::string::npos);
  CHECK(html.find("href=\"#t\"") != std::string::npos);
  CHECK(html.find("href=\"checks.md\"") != std::string::npos);
  CHECK(html.find("<title>boundcheck certificate: &lt;x&gt;</title>") != std::string::npos);
  CHECK(!std::filesystem::exists(tmp.path() / "read.json"));  // pandoc's files are elsewhere
}

TEST_CASE("InvisibleFormatCharactersAreWrittenVisibly", "[report][escape]") {
  // U+202E (right-to-left override) and U+200B (zero-width space) from a file name
  // displayed the rest of the line reversed, or hid a character.
  const std::string rlo = "\xE2\x80\xAE", zwsp = "\xE2\x80\x8B", bom = "\xEF\xBB\xBF";
  CHECK(MarkdownText("a" + rlo + "b" + zwsp + "c") == "a\\u202Eb\\u200Bc");
  CHECK(CodeSpan("p" + rlo + ".toml") == "`p\\u202E.toml`");
  CHECK(MarkdownText(bom + "x") == "\\uFEFFx");
  // Other non-ASCII text is left as it is (the report's formulas).
  CHECK(MarkdownText("|X̄_τ| ≤ 2, M_W̄") == "|X̄_τ| ≤ 2, M_W̄");
  CHECK(CodeSpan("x̄ — τ") == "`x̄ — τ`");
}

}  // namespace
}  // namespace escape_test
}  // namespace boundcheck::report
