"""Crossing 2, rendering (../shared/design/trust-boundaries.md; issue 26, classes 2 and 6).

Text from outside (plant names, plant file names, argv, --set values, summary
titles, paragraphs, figure titles and report folder names) must reach report.md,
checks.md, report.html, the SVG figures and the plant.toml written beside a
report only through that language's escaper (app/report/escape.h). Each case
runs the built command with hostile text and then reads the outputs as a reader
would: report.md through cmark-gfm (GFM tables) to HTML, report.html and that
HTML through python's html.parser, the SVGs through an XML parser, plant.toml
through tomllib. Asserted: no script/iframe/object/embed element, no on*
attribute, no link to a javascript:/data: URL, no image but the report's own
figures (a data URI must be one of the folder's SVGs, byte for byte), every
table row with as many cells as its header, and plant.toml equal to the plant
that ran, value for value. Never the wording of a message.
"""
import base64
import html.parser
import json
import os
import re
import shutil
import subprocess
import tomllib
import urllib.parse
import xml.etree.ElementTree as ET

import pytest

from conftest import BAD_INPUT, BINARY, FAST, NOT_APPLICABLE, OK, SMALL_PLANT, expect, run

HOSTILE = [
    "<script>alert(1)</script>",
    "<img src=x onerror=alert(1)>",
    "<body onload=alert(1)>",
    "`<iframe src=x>`",
    "| x | y |",
    "a\nb\n# heading\n<script>alert(2)</script>",
    "![x](/etc/hostname)",
    "[a](javascript:alert(1))",
    "&lt;script&gt;",
]
# One text holding all of them (newlines kept).
ALL_HOSTILE = " ".join(HOSTILE)

BAD_TAGS = {"script", "iframe", "object", "embed", "frame", "frameset", "applet", "base",
            "form", "input", "button", "textarea", "link", "svg", "math", "video", "audio",
            "source"}
BAD_SCHEMES = ("javascript:", "vbscript:", "data:", "file:")


def no_name_plant():
    """SMALL_PLANT without its name key (the name then comes from the file name)."""
    return SMALL_PLANT.replace('name = "small"\n', "")


class Inspector(html.parser.HTMLParser):
    """Every element and attribute of an HTML text, and the tables' cells per row."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.elements = []  # (tag, {attr: value})
        self.tables = []
        self.row = None

    def handle_starttag(self, tag, attrs):
        self.elements.append((tag, {k: (v or "") for k, v in attrs}))
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.row = 0
        elif tag in ("td", "th") and self.row is not None:
            self.row += 1

    handle_startendtag = handle_starttag

    def handle_endtag(self, tag):
        if tag == "tr" and self.row is not None and self.tables:
            self.tables[-1].append(self.row)
            self.row = None


def check_html(text, folder, where):
    """Fails on any injected element or attribute of an HTML page of `folder`."""
    p = Inspector()
    p.feed(text)
    figures = {}
    for name in os.listdir(folder):
        if name.endswith(".svg"):
            with open(os.path.join(folder, name), "rb") as f:
                figures[name] = f.read()
    for tag, attrs in p.elements:
        assert tag not in BAD_TAGS, f"{where}: injected <{tag} {attrs}>"
        for k, v in attrs.items():
            assert not k.startswith("on"), f"{where}: injected attribute {k}={v!r} on <{tag}>"
            assert k not in ("style", "srcset", "formaction", "background"), \
                f"{where}: attribute {k} on <{tag}>"
        for k in ("href", "src"):
            if k not in attrs:
                continue
            v = attrs[k].strip().lower()
            if tag == "img" and k == "src" and v.startswith("data:"):
                head, _, payload = attrs[k].partition(",")
                assert head == "data:image/svg+xml;base64", f"{where}: image {head}"
                data = base64.b64decode(payload)
                assert data in figures.values(), f"{where}: an embedded image that is no figure"
                continue
            assert not v.startswith(BAD_SCHEMES), f"{where}: <{tag} {k}={attrs[k]!r}>"
            if tag == "img":
                target = urllib.parse.unquote(attrs[k])
                assert "/" not in target and target in figures, \
                    f"{where}: image {attrs[k]!r} is not a figure of the folder"
    return p


def source_tables(md):
    """[(header cells, [cells of each row])] of the GFM tables of a Markdown text, split as
    GFM splits a row: at every '|' not escaped by a backslash (inside code spans too)."""
    def cells(line):
        s = line.strip()
        if s.startswith("|"):
            s = s[1:]
        if s.endswith("|") and not s.endswith("\\|"):
            s = s[:-1]
        return len(re.split(r"(?<!\\)\|", s))

    lines = md.split("\n")
    tables = []
    i = 1
    while i < len(lines):
        if re.match(r"^\|( *:?-+:? *\|)+ *$", lines[i].strip()) and lines[i - 1].startswith("|"):
            header = cells(lines[i - 1])
            rows = []
            j = i + 1
            while j < len(lines) and lines[j].startswith("|"):
                rows.append((cells(lines[j]), lines[j]))
                j += 1
            tables.append((header, rows))
            i = j
        i += 1
    return tables


def check_markdown(path, folder):
    """report.md/checks.md: table rows keep their cells; rendered, nothing is injected."""
    cmark = shutil.which("cmark-gfm")
    assert cmark, "cmark-gfm is not installed (Debian package cmark-gfm)"
    with open(path, encoding="utf-8") as f:
        md = f.read()
    for header, rows in source_tables(md):
        for n, line in rows:
            assert n == header, f"{path}: a row of {n} cells under a {header}-cell header: {line}"
    out = subprocess.run([cmark, "-e", "table", "-e", "strikethrough", "-e", "autolink"],
                         input=md, capture_output=True, text=True, check=True).stdout
    check_html(out, folder, path)
    return md


def check_report(folder, html=False):
    for name in ("report.md", "checks.md"):
        p = os.path.join(folder, name)
        if os.path.exists(p):
            check_markdown(p, folder)
    for name in os.listdir(folder):
        if name.endswith(".svg"):
            check_svg(os.path.join(folder, name))
    if html:
        page = os.path.join(folder, "report.html")
        assert os.path.exists(page), "certify --html wrote no report.html"
        with open(page, encoding="utf-8") as f:
            check_html(f.read(), folder, page)


def check_svg(path):
    """An SVG figure: well-formed XML with no script, foreignObject or on* attribute."""
    root = ET.parse(path).getroot()
    for e in root.iter():
        tag = e.tag.split("}")[-1].lower()
        assert tag not in ("script", "foreignobject", "iframe"), f"{path}: <{tag}>"
        for k, v in e.attrib.items():
            name = k.split("}")[-1].lower()
            assert not name.startswith("on"), f"{path}: attribute {name}={v!r}"
            if name == "href":
                assert not v.strip().lower().startswith(BAD_SCHEMES), f"{path}: href {v!r}"


def html_flag():
    return ["--html"] if shutil.which(os.environ.get("BOUNDCHECK_PANDOC", "pandoc")) else []


def report_folder(root):
    """The one folder below root holding a report.md."""
    found = [d for d, _, files in os.walk(root) if "report.md" in files]
    assert len(found) == 1, found
    return found[0]


def apply_set(table, assignment):
    key, _, value = assignment.partition("=")
    parsed = tomllib.loads("v = " + value)["v"]
    *tables, last = key.split(".")
    t = table
    for k in tables:
        t = t.setdefault(k, {})
    t[last] = parsed


def bounds_json(path, *sets):
    args = ["bounds", path, "--json"]
    for s in sets:
        args += ["--set", s]
    r = expect(run(*args), OK)
    j = json.loads(r.stdout)
    for provenance in ("source", "overrides"):  # where the plant came from, not the plant
        j.pop(provenance, None)
    return j


def check_plant_toml(folder, original_text, sets, original_path):
    """plant.toml beside the report parses (tomllib) to the plant that ran, value for value,
    and `bounds --json` gives the same answer on it as on the original with the --set."""
    with open(os.path.join(folder, "plant.toml"), "rb") as f:
        written = tomllib.load(f)
    expected = tomllib.loads(original_text)
    for s in sets:
        apply_set(expected, s)
    with open(os.path.join(folder, "results.json"), encoding="utf-8") as f:
        results = json.load(f)
    expected.setdefault("name", results["plant"]["name"])
    assert written == expected
    assert bounds_json(os.path.join(folder, "plant.toml")) == bounds_json(original_path, *sets)


# --- plant names: the reader admits only safe names, so none reaches a document ----------

@pytest.mark.parametrize("text", HOSTILE)
def test_hostile_plant_name_is_refused_before_anything_is_written(tmp_path, text):
    plant = tmp_path / "p.toml"
    plant.write_text(f"name = {json.dumps(text)}\n" + no_name_plant())
    expect(run("certify", plant, "--out", tmp_path / "r", *FAST), BAD_INPUT)
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("text", HOSTILE)
def test_hostile_name_in_a_set_value_is_refused(tmp_path, small_plant, text):
    expect(run("certify", small_plant, "--set", "name=" + json.dumps(text), "--out",
               tmp_path / "r", *FAST), BAD_INPUT)
    assert not (tmp_path / "r").exists()


# --- the command line as typed (section "This run") ------------------------------------

def test_command_line_with_backticks_and_markup_reaches_no_document(tmp_path, small_plant):
    # A backtick in an argument closed the command line's code span: the image link then
    # made `--html` embed /etc/hostname, and the <img onerror> was raw HTML.
    out = tmp_path / ("o`![x](/etc/hostname)`<img src=x onerror=alert(1)>[a](javascript:alert(1))"
                      "`` ` <script>alert(1)</script>")
    expect(run("certify", small_plant, "--out", out, *FAST, *html_flag()), OK)
    check_report(report_folder(tmp_path), html=bool(html_flag()))


def test_command_line_with_a_newline_starts_no_block(tmp_path, small_plant):
    out = tmp_path / "o\n# injected heading\n<script>alert(1)</script>\n| a | b |\n| --- | --- |"
    expect(run("certify", small_plant, "--out", out, *FAST, *html_flag()), OK)
    folder = report_folder(tmp_path)
    check_report(folder, html=bool(html_flag()))
    with open(os.path.join(folder, "report.md"), encoding="utf-8") as f:
        md = f.read()
    assert "\n# injected heading" not in md


# --- plant file names: the header comment of plant.toml (class 6) and the documents --------

FILE_NAMES = [
    "p\n[bound.constants]\nc_T = 1\n#.toml",
    "p`<img src=x onerror=alert(1)>`\n<script>alert(1).toml",
    "p\r\n[x]\ry = 2\n.toml",
]


@pytest.mark.parametrize("sets", [["simulation.seed=3"], []], ids=["with --set", "verbatim"])
@pytest.mark.parametrize("file_name", FILE_NAMES)
def test_plant_file_name_with_a_newline_injects_nothing(tmp_path, file_name, sets):
    # --set makes boundcheck write plant.toml itself (with the header comment naming the
    # file and the --set); a newline there ended the comment and injected a table.
    # Without --set the file is copied, with the name it took from the file name.
    plant = tmp_path / file_name
    plant.write_text(no_name_plant())
    set_args = [a for s in sets for a in ("--set", s)]
    r = run("certify", plant, *set_args, "--out", tmp_path / "r", *FAST, *html_flag())
    expect(r, OK)
    folder = str(tmp_path / "r")
    check_report(folder, html=bool(html_flag()))
    check_plant_toml(folder, no_name_plant(), sets, str(plant))


def test_json_plant_file_name_with_a_newline_injects_nothing(tmp_path):
    plant = tmp_path / "p\n[bound.constants]\nc_T = 1\n#.json"
    plant.write_text(json.dumps(tomllib.loads(SMALL_PLANT)))
    expect(run("certify", plant, "--out", tmp_path / "r", *FAST), OK)
    check_report(str(tmp_path / "r"))
    check_plant_toml(str(tmp_path / "r"), SMALL_PLANT, [], str(plant))


@pytest.mark.parametrize("value", [
    "4\n[bound.constants]\nc_T = 1",
    "4 # `<script>alert(1)</script>` [a](javascript:alert(1))",
    "4\r\n# <img src=x onerror=alert(1)>",
])
def test_set_value_with_a_newline_or_comment_injects_nothing(tmp_path, small_plant, value):
    # Either refused as bad input (a --set value is one TOML value) or, if accepted, the
    # report is inert and its plant.toml is the plant that ran.
    r = run("certify", small_plant, "--set", "simulation.seed=" + value, "--out",
            tmp_path / "r", *FAST)
    assert not r.signalled, r
    if r.returncode == BAD_INPUT:
        assert not (tmp_path / "r").exists()
        return
    expect(r, OK)
    check_report(str(tmp_path / "r"))
    check_plant_toml(str(tmp_path / "r"), SMALL_PLANT, ["simulation.seed=" + value],
                     str(small_plant))


# --- tables: every cell escapes | (class 2: the constants table's M_W̄, M_V̄ rows) --------

def test_every_table_row_has_its_header_cell_count(tmp_path, small_plant):
    expect(run("certify", small_plant, "--out", tmp_path / "r", "--threads", "1", "--claims",
               "lemma:sat-func-bound"), OK)
    folder = str(tmp_path / "r")
    check_report(folder)
    with open(os.path.join(folder, "report.md"), encoding="utf-8") as f:
        md = f.read()
    rows = [line for line in md.split("\n") if line.startswith("| M_W̄ = ")]
    assert rows, "no M_W̄ row in the constants table"


# --- summary: title, paragraphs, figure titles and report folder names ----------------------

def test_summary_texts_and_folder_names_reach_no_document(tmp_path, small_plant):
    name = "r](javascript:alert(1))<script>alert(1)</script>` x"
    expect(run("certify", small_plant, "--out", tmp_path / name, *FAST), OK)
    out = tmp_path / "summary"
    r = run("summary", "--out", out, "--title", ALL_HOSTILE, "--intro", ALL_HOSTILE,
            "--intro", "[x]: javascript:alert(1)\n\n[x]", "--figure",
            "fig-a" + "|" + ALL_HOSTILE.replace("|", "/") + "|" + str(tmp_path / name))
    expect(r, OK)
    check_markdown(str(out / "report.md"), str(out))
    check_svg(str(out / "fig-a.svg"))
    with open(out / "report.md", encoding="utf-8") as f:
        md = f.read()
    assert "\n# heading" not in md and "\n[x]:" not in md


@pytest.mark.parametrize("name", ["<script>", "a b", "x`y", "a\nb", "[a](javascript:x)"])
def test_summary_figure_name_that_is_no_safe_name_is_refused(tmp_path, small_plant, name):
    # The NAME names the SVG and reaches the figure script: letters, digits, '.', '_', '-'.
    expect(run("certify", small_plant, "--out", tmp_path / "r", *FAST), OK)
    r = run("summary", "--out", tmp_path / "s", "--figure", f"{name}|t|{tmp_path / 'r'}")
    expect(r, BAD_INPUT)
    assert not (tmp_path / "s").exists()


def test_summary_of_a_forged_results_json_renders_its_texts_inert(tmp_path, small_plant):
    # A report folder written by someone else: its results.json texts (check labels and
    # verdicts of the paper findings, assumption ids, the mode) are text from outside.
    expect(run("certify", small_plant, "--out", tmp_path / "r", *FAST), OK)
    path = tmp_path / "r" / "results.json"
    results = json.loads(path.read_text())
    results["status"]["paper_findings"] = [{"claim": ALL_HOSTILE, "verdict": ALL_HOSTILE}]
    for a in results["bounds"]["assumptions"]:
        a["id"] = ALL_HOSTILE
        a["holds"] = False
    path.write_text(json.dumps(results))
    out = tmp_path / "s"
    r = run("summary", "--out", out, "--figure", f"fig-a|t|{tmp_path / 'r'}")
    assert not r.signalled, r
    if r.returncode == BAD_INPUT:  # refused by the summary's reader: nothing written
        assert not out.exists()
        return
    expect(r, OK)
    check_markdown(str(out / "report.md"), str(out))


# ---- found by the hostile pass after the first hardening ---------------------------

def test_sweep_output_name_runs_no_gnuplot_command(small_plant, tmp_path):
    """The .gp header names the script: a newline in --out ended its comment, and the
    next line of the name ran as a gnuplot command (system(...) as the user)."""
    canary = tmp_path / "PWNED"
    name = 'c\nsystem("touch PWNED")\n.svg'  # no '/': the name's folder is tmp_path
    run("sweep", small_plant, "--set", "controller.u_max=2.4,2.5", "--plot",
        "controller.u_max:T0", "--out", name, cwd=tmp_path)
    assert not canary.exists()
    gp = [p for p in tmp_path.iterdir() if p.suffix == ".gp"]
    for p in gp:
        for line in p.read_text().splitlines():
            assert "system(" not in line or line.lstrip().startswith("#"), line


def test_replay_command_in_check_notes_is_one_safe_command_for_the_plant_that_ran(tmp_path):
    """A pasted replay line runs nothing but boundcheck, on the same plant: the file
    name quoted, the --set overrides carried."""
    import shlex

    plant = tmp_path / "p$(touch PWNED).toml"
    plant.write_text(SMALL_PLANT)
    r = expect(run("check", plant, "--claims", "eqn:combined-main-result-2", "--set",
                   "controller.u_max=3", "--json", "--threads", "1", cwd=tmp_path), OK)
    notes = json.loads(r.stdout)["checks"][0]["notes"]
    line = next(l for l in notes.splitlines() if l.startswith("replay a violating trial I: "))
    words = shlex.split(line.split(": ", 1)[1])
    assert words[:3] == ["boundcheck", "simulate", str(plant)]
    assert words[3:5] == ["--set", "controller.u_max=3"]
    # The line as printed, pasted into a shell (the binary for "boundcheck", trial 0 for
    # I): it replays, and nothing else runs.
    command = line.split(": ", 1)[1]
    assert command.startswith("boundcheck ") and " --replay I " in command
    command = (shlex.quote(BINARY) + command[len("boundcheck"):]).replace(" --replay I ",
                                                                          " --replay 0 ")
    command = command.replace("FILE.csv", shlex.quote(str(tmp_path / "t.csv")))
    p = subprocess.run(command, shell=True, cwd=tmp_path, capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == OK, p.stderr
    assert not (tmp_path / "PWNED").exists()


def test_invisible_format_characters_of_a_file_name_are_shown_not_obeyed(tmp_path):
    """U+202E (right-to-left override) and U+200B (zero-width space) in a plant file
    name reached report.md and report.html raw: the line displayed reversed."""
    hidden = ["\u202e", "\u200b", "\u2066", "\ufeff"]
    plant = tmp_path / ("p" + "".join(hidden) + "lmot.toml")
    plant.write_text(SMALL_PLANT)
    out = tmp_path / "report"
    args = ["certify", plant, *FAST, "--out", out]
    if shutil.which("pandoc"):
        args.append("--html")
    expect(run(*args, cwd=tmp_path), OK)
    for name in ("report.md", "report.html"):
        if (out / name).exists():
            text = (out / name).read_text()
            for h in hidden:
                assert h not in text, (name, hex(ord(h)))
