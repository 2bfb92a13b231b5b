#!/usr/bin/python3
"""Renders certify reports as a reader would see them (docs/report.md).

1. GFM: every report.md and checks.md given is rendered with Debian's
   cmark-gfm (table extension); every table row must have as many cells as
   its header, no text may turn into emphasis by accident (the report writes
   no italics at all), and the values of the constants table must survive.
   Every row of the Markdown source must also split (at each '|' not escaped
   by a backslash, as GFM splits it) into as many cells as its header: cmark-gfm
   pads or cuts a row to the header, so a cell broken by an unescaped '|' shows
   only there.
2. HTML: `boundcheck certify --html` on a small run; report.html is loaded in
   headless Chromium: the DOM must hold the summary, the tables and every
   figure inline, and a screenshot must show the figures' curve colours.
3. Injection (issue 26, class 2): report.html (as written and as Chromium's DOM)
   and the HTML of every report.md must hold no script, iframe, object, embed
   or other active element, no on* attribute, no javascript:/data: link, and no
   image but the folder's own figures (a data URI must be one of its SVGs, byte
   for byte); a second run has hostile text in its command line (section "This
   run") and is checked the same way.

A missing tool (cmark-gfm, chromium, PIL) is a failure, never a skip.
Usage: render_check.py BOUNDCHECK SOURCE_DIR
"""
import base64
import glob
import html.parser
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

failures = []
# issue 14: report.md is at most 300 lines; the per-check details are in checks.md. Issue 28
# adds section 5.1 (the anytime design's operating characteristic, about 15 lines): 320. Issue
# 30 adds section 4.4 (sample trajectories, about 16 lines) and issue 27 section 6 (the slack
# ledger, about 12 lines with --ledger; its tables are in ledger.md): 360.
MAX_REPORT_LINES = 360


def fail(msg):
    failures.append(msg)
    print("FAIL: " + msg)


class TableParser(html.parser.HTMLParser):
    """Cells per row of every table, and every <em> text."""

    def __init__(self):
        super().__init__()
        self.tables, self.ems = [], []
        self.row = None
        self.cell = None
        self.in_em = False

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.row = []
        elif tag in ("td", "th"):
            self.cell = ""
        elif tag == "em":
            self.in_em = True
            self.ems.append("")

    def handle_endtag(self, tag):
        if tag == "tr" and self.row is not None:
            self.tables[-1].append(self.row)
            self.row = None
        elif tag in ("td", "th") and self.cell is not None:
            self.row.append(self.cell.strip())
            self.cell = None
        elif tag == "em":
            self.in_em = False

    def handle_data(self, data):
        if self.cell is not None:
            self.cell += data
        if self.in_em:
            self.ems[-1] += data


BAD_TAGS = {"script", "iframe", "object", "embed", "frame", "frameset", "applet", "base",
            "form", "input", "button", "textarea", "link", "video", "audio", "source"}
BAD_SCHEMES = ("javascript:", "vbscript:", "data:", "file:")


class ElementParser(html.parser.HTMLParser):
    """Every element with its attributes."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.elements = []

    def handle_starttag(self, tag, attrs):
        self.elements.append((tag, {k: (v or "") for k, v in attrs}))

    handle_startendtag = handle_starttag


def check_injection(text, folder, where):
    """No injected element or attribute in an HTML text made from the report in `folder`."""
    p = ElementParser()
    p.feed(text)
    names = {n for n in os.listdir(folder) if n.endswith(".svg")}  # not glob: '[' in names
    figures = set()
    for name in names:
        with open(os.path.join(folder, name), "rb") as f:
            figures.add(f.read())
    for tag, attrs in p.elements:
        if tag in BAD_TAGS:
            fail(f"{where}: an injected <{tag}> element {attrs}")
        for k, v in attrs.items():
            if k.startswith("on"):
                fail(f"{where}: an injected attribute {k}={v!r} on <{tag}>")
        for k in ("href", "src"):
            v = attrs.get(k)
            if v is None:
                continue
            low = v.strip().lower()
            if tag == "img" and k == "src" and low.startswith("data:"):
                head, _, payload = v.partition(",")
                if head != "data:image/svg+xml;base64":
                    fail(f"{where}: an embedded image of type {head}")
                elif base64.b64decode(payload) not in figures:
                    fail(f"{where}: an embedded image that is none of the folder's figures")
            elif low.startswith(BAD_SCHEMES):
                fail(f"{where}: <{tag} {k}={v[:60]!r}>")
            elif tag == "img" and v not in names:
                fail(f"{where}: an image {v!r} that is none of the folder's figures")


def source_row_cells(line):
    """Cells of a GFM table row as GFM splits it: at every '|' not escaped."""
    s = line.strip()
    if s.startswith("|"):
        s = s[1:]
    if s.endswith("|") and not s.endswith("\\|"):
        s = s[:-1]
    return len(re.split(r"(?<!\\)\|", s))


def markdown_tables(md):
    """Header cell count of each GFM table in the source (by its delimiter row)."""
    counts = []
    lines = md.split("\n")
    for i in range(1, len(lines)):
        d = lines[i].strip()
        if d.startswith("| ---") and lines[i - 1].startswith("|"):
            counts.append(d.count("---"))
    return counts


def check_gfm(path):
    cmark = shutil.which("cmark-gfm")
    if not cmark:
        fail("cmark-gfm is not installed (Debian package cmark-gfm)")
        return
    md = open(path, encoding="utf-8").read()
    if os.path.basename(path) == "report.md" and "# boundcheck certificate" in md:
        lines = md.count("\n")
        if lines > MAX_REPORT_LINES:
            fail(f"{path}: {lines} lines, more than {MAX_REPORT_LINES} (details go to checks.md)")
        head = md.split("\n")[:40]
        if "## Summary" not in head:
            fail(f"{path}: no '## Summary' within the first 40 lines")
    lines = md.split("\n")
    for i in range(1, len(lines)):
        if lines[i].strip().startswith("| ---") and lines[i - 1].startswith("|"):
            header = source_row_cells(lines[i - 1])
            for row in lines[i + 1:]:
                if not row.startswith("|"):
                    break
                if source_row_cells(row) != header:
                    fail(f"{path}: a row of {source_row_cells(row)} cells under a {header}-cell "
                         f"header (an unescaped |): {row}")
    out = subprocess.run([cmark, "-e", "table", "-e", "strikethrough", "-e", "autolink"],
                         input=md, capture_output=True, text=True, check=True).stdout
    check_injection(out, os.path.dirname(path), path)
    p = TableParser()
    p.feed(out)
    expected = markdown_tables(md)
    if len(p.tables) != len(expected):
        fail(f"{path}: {len(expected)} tables in the source, {len(p.tables)} rendered")
    for t, (rows, n) in enumerate(zip(p.tables, expected)):
        for r in rows:
            if len(r) != n:
                fail(f"{path}: table {t + 1}: a row of {len(r)} cells, header has {n}: {r}")
            # cmark-gfm pads a short row and drops cells beyond the header; an
            # unescaped | inside a cell therefore shows as a cell that is cut.
    if p.ems:
        fail(f"{path}: accidental emphasis in the rendering: {p.ems[:5]}")
    if "<del>" in out:
        fail(f"{path}: accidental strikethrough in the rendering")
    # The constants table: every value must survive (M_W̄ and M_V̄ vanished
    # when their symbol's | split the row).
    for rows in p.tables:
        if rows and rows[0][:2] == ["quantity", "paper label"]:
            for r in rows[1:]:
                if r[0].startswith("M_W̄ = ") or r[0].startswith("M_V̄ = "):
                    if not r[2] or r[2] == "—":
                        fail(f"{path}: constants table: {r[0]} lost its value: {r}")
    return out


def chromium_flags(profile):
    return ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--hide-scrollbars", f"--user-data-dir={profile}"]


def check_html(boundcheck, source_dir):
    chromium = shutil.which("chromium")
    if not chromium:
        fail("chromium is not installed (Debian package chromium)")
        return
    try:
        from PIL import Image
    except ImportError:
        fail("PIL is not installed (Debian package python3-pil)")
        return
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "report")
        plant = os.path.join(source_dir, "reports", "plants", "example-certified.toml")
        rc = subprocess.run([boundcheck, "certify", plant, "--out", out, "--trials", "40",
                             "--horizon", "400", "--deterministic", "--html", "--claims",
                             "lemma:bound-time-stable/printed,lemma:sat-func-bound"],
                            capture_output=True, text=True)
        if rc.returncode not in (0, 4):
            fail(f"certify --html: exit {rc.returncode}: {rc.stdout} {rc.stderr}")
            return
        page = os.path.join(out, "report.html")
        if not os.path.exists(page):
            fail("certify --html wrote no report.html")
            return
        check_gfm(os.path.join(out, "report.md"))
        check_gfm(os.path.join(out, "checks.md"))
        profile = os.path.join(tmp, "profile")
        dom = subprocess.run([chromium] + chromium_flags(profile) +
                             ["--dump-dom", "file://" + page],
                             capture_output=True, text=True, timeout=120).stdout
        with open(page, encoding="utf-8") as f:
            check_injection(f.read(), out, page)
        check_injection(dom, out, page + " (Chromium's DOM)")
        figures = sorted(glob.glob(os.path.join(out, "fig-*.svg")))
        if len(figures) < 4:
            fail(f"expected at least 4 figures, found {figures}")
        inline = dom.count("data:image/svg+xml")
        if inline < len(figures):
            fail(f"report.html: {inline} figures inline, {len(figures)} SVGs in the folder")
        for needle in ("<h2", "Summary", "<table", "Paper findings"):
            if needle not in dom:
                fail(f"report.html in Chromium: no '{needle}' in the DOM")
        shot = os.path.join(tmp, "shot.png")
        subprocess.run([chromium] + chromium_flags(profile) +
                       ["--window-size=900,12000", f"--screenshot={shot}", "file://" + page],
                       capture_output=True, text=True, timeout=120)
        if not os.path.exists(shot):
            fail("chromium wrote no screenshot")
            return
        check_hostile_html(boundcheck, source_dir, tmp, chromium)
        img = Image.open(shot).convert("RGB")
        colours = {c for _, c in img.getcolors(maxcolors=1 << 24)}
        # Curve colours of the figures (gnuplot_figure.h kPalette #0072b2, #d55e00):
        # only the drawn figures put them on the page.
        for name, rgb in (("#0072b2", (0x00, 0x72, 0xb2)), ("#d55e00", (0xd5, 0x5e, 0x00))):
            if rgb not in colours:
                fail(f"screenshot of report.html: no pixel of the curve colour {name}: "
                     "the figures did not render")


def check_hostile_html(boundcheck, source_dir, tmp, chromium):
    """certify --html with markup, an image link to a system file and backticks in its
    command line (the --out folder): nothing of it may become an element."""
    out = os.path.join(tmp, "o`![x](/etc/hostname)`<img src=x onerror=alert(1)>`` "
                            "[a](javascript:alert(1))\n<script>alert(1)<")
    plant = os.path.join(source_dir, "reports", "plants", "example-certified.toml")
    rc = subprocess.run([boundcheck, "certify", plant, "--out", out, "--trials", "20",
                         "--horizon", "100", "--no-checks", "--threads", "1", "--html"],
                        capture_output=True, text=True)
    if rc.returncode not in (0, 4):
        fail(f"certify --html (hostile command line): exit {rc.returncode}: {rc.stderr}")
        return
    page = os.path.join(out, "report.html")
    if not os.path.exists(page):
        fail("certify --html (hostile command line) wrote no report.html")
        return
    check_gfm(os.path.join(out, "report.md"))
    with open(page, encoding="utf-8") as f:
        check_injection(f.read(), out, page)
    dom = subprocess.run([chromium] + chromium_flags(os.path.join(tmp, "profile2")) +
                         ["--dump-dom", pathlib.Path(page).as_uri()],
                         capture_output=True, text=True, timeout=120).stdout
    if "<h2" not in dom:
        fail(f"{page}: Chromium did not load it")
    check_injection(dom, out, page + " (Chromium's DOM)")


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    boundcheck, source_dir = sys.argv[1], sys.argv[2]
    for md in sorted(glob.glob(os.path.join(source_dir, "reports", "*", "report.md")) +
                     glob.glob(os.path.join(source_dir, "reports", "*", "checks.md"))):
        check_gfm(md)
    check_html(boundcheck, source_dir)
    if failures:
        print(f"{len(failures)} failure(s)")
        return 1
    print("render_check: all reports render")
    return 0


if __name__ == "__main__":
    sys.exit(main())
