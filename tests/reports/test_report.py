"""The validation report's renderer (reports/build.py, figures.py, html.py, pdf.py).

The input is a small results' dict built by hand (report_fixture.py, the
layout of ``scenarios.report_runner.collect``): made-up numbers, short arrays, and
hostile text in every user-supplied field (scenario names, descriptions, notes,
labels), so that the tests check the renderer alone -- no simulation runs here.
The end-to-end run (``roadclass report --quick``) is tested in
tests/scenarios/validation/test_report_runner.py.
"""
from __future__ import annotations

import ast
import base64
import json
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import pytest

from report_fixture import EVIL, EXPECTED_PAGES, REPO, fixture_data

from roadclass.reports import pdf as pdf_mod
from roadclass.reports.build import Fig, build, document

# ------------------------------------------------------------------------------- helpers
class _Collect(HTMLParser):
    """Tags with their attributes, text, and a check that elements nest properly."""

    VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags, self.stack, self.errors, self.text = [], [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if self.stack and self.stack[-1] == tag:
            self.stack.pop()
        else:
            self.errors.append(f"</{tag}> closes {self.stack[-1:]}")

    def handle_data(self, data):
        self.text.append(data)


def _parse(html: str) -> _Collect:
    p = _Collect()
    p.feed(html)
    p.close()
    return p


def _svgs(p: _Collect) -> list:
    out = []
    for tag, a in p.tags:
        if tag == "img":
            head, _, b64 = a["src"].partition(",")
            assert head == "data:image/svg+xml;base64", head
            out.append(base64.b64decode(b64).decode("utf-8"))
    return out


# --------------------------------------------------------------------------------- HTML
@pytest.mark.slow
def test_html_parses_and_every_figure_is_embedded(built):
    data, paths = built
    html = Path(paths["html"]).read_text(encoding="utf-8")
    assert html.startswith("<!DOCTYPE html>")
    p = _parse(html)
    assert not p.errors and not p.stack, (p.errors, p.stack)
    figs = [b for s in document(data) for b in s.blocks if isinstance(b, Fig)]
    assert len(figs) == 16
    svgs = _svgs(p)
    assert len(svgs) == len(figs)
    for svg in svgs:
        assert svg.lstrip().startswith("<?xml") and "<svg" in svg and svg.rstrip().endswith("</svg>")
        assert "<path" in svg  # something is drawn
    ids = {a.get("id") for tag, a in p.tags if tag == "figure"}
    assert ids == {f.id for f in figs}
    # sections and the table of contents
    sections = [a["id"] for tag, a in p.tags if tag == "section"]
    assert sections == ["summary", "model", "roads", "profile", "curves", "hills", "robustness", "meta"]
    assert {a["href"] for tag, a in p.tags if tag == "a"} == {f"#{s}" for s in sections}


@pytest.mark.slow
def test_html_loads_nothing_from_outside(built):
    _, paths = built
    html = Path(paths["html"]).read_text(encoding="utf-8")
    p = _parse(html)
    loading = {"src", "href", "srcset", "data", "poster", "action", "background", "formaction"}
    for tag, a in p.tags:
        assert tag not in {"script", "link", "iframe", "object", "embed", "base"}, tag
        for k, v in a.items():
            if k in loading:
                assert v.startswith("data:") or v.startswith("#"), (tag, k, v[:80])
    style = html[html.index("<style>"):html.index("</style>")]
    assert "url(" not in style and "@import" not in style
    for svg in _svgs(p):
        assert "<!DOCTYPE" not in svg  # no external DTD
        # only internal references: '#id' or embedded 'data:' (imshow rasters)
        assert not re.search(r'href="(?!#|data:)', svg)
        assert not re.search(r"url\((?!#)", svg) and "@import" not in svg


@pytest.mark.slow
def test_user_supplied_text_is_escaped(built):
    _, paths = built
    html = Path(paths["html"]).read_text(encoding="utf-8")
    assert "<script" not in html
    assert 'src="http' not in html
    assert "&lt;script&gt;alert(&#34;x&#34;)&lt;/script&gt; &amp; &lt;img" in html
    p = _parse(html)
    assert sum(EVIL in t for t in p.text) >= 10  # the text itself survives, as text
    assert [t for t, _ in p.tags].count("img") == 16  # the hostile <img> did not become one


@pytest.mark.slow
def test_verdicts_and_confusion_layouts_are_labelled(built):
    _, paths = built
    html = Path(paths["html"]).read_text(encoding="utf-8")
    assert '<td class="pass">PASS</td>' in html and '<td class="fail">FAIL</td>' in html
    assert '<td class="info">info</td>' in html
    assert "OUR layout (rows = true class)" in html and "THE PAPER&#39;S layout (rows = predicted class)" in html
    assert "true ↓ / predicted →" in html and "predicted ↓ / actual (true) →" in html
    assert "the paper&#39;s method" in html  # which variant is the paper's
    assert "Only &#39;paper&#39; is the paper&#39;s method" in html


# ---------------------------------------------------------------------------------- PDF
def _pages(pdf_bytes: bytes) -> int:
    return len(re.findall(rb"/Type\s*/Page\b", pdf_bytes))


@pytest.mark.slow
def test_pdf_has_the_expected_pages(built):
    data, paths = built
    raw = Path(paths["pdf"]).read_bytes()
    assert raw.startswith(b"%PDF-") and raw.rstrip().endswith(b"%%EOF")
    plan = pdf_mod.layout(data, document(data))
    assert _pages(raw) == len(plan) == EXPECTED_PAGES
    kinds = [p.kind for p in plan]
    assert kinds[0] == "title" and kinds.count("figure") == 16
    assert b"/CreationDate" not in raw and b"/ModDate" not in raw


def test_pdf_tables_continue_on_the_next_page():
    """A table longer than a page is split, its header repeated with '(continued)'."""
    from roadclass.reports.build import Section, Table

    rows = [[str(i), f"row {i}", "PASS"] for i in range(200)]
    plan = pdf_mod.layout({"title": "t"}, [Section("s", "S", [Table("Long", ["k", "v", "Verdict"], rows,
                                                                        verdict_col=2)])])
    texts = [op.text for p in plan for op in p.ops if op.kind == "text"]
    assert texts.count("Long") == 1 and texts.count("Long (continued)") >= 3
    assert all(op.y >= pdf_mod._BOTTOM - 1e-9 for p in plan for op in p.ops)


# -------------------------------------------------------------------------- determinism
@pytest.mark.slow
def test_report_of_a_fixed_run_is_byte_identical(built, tmp_path):
    data, paths = built
    # the same dict after a JSON round trip (as run_report builds it from report_data.json)
    again = build(json.loads(json.dumps(data, allow_nan=False)), tmp_path)
    assert Path(again["html"]).read_bytes() == Path(paths["html"]).read_bytes()
    assert Path(again["pdf"]).read_bytes() == Path(paths["pdf"]).read_bytes()


@pytest.mark.slow
def test_build_does_not_change_its_input(built):
    data, _ = built
    assert data == fixture_data()


# ------------------------------------------------------------------------- architecture
REPORT_MODULES = ("blocks", "build", "figures", "html", "pdf", "usage")


@pytest.mark.slow
def test_reports_import_no_simulation_code():
    """docs/ARCHITECTURE.md: reports renders results; it imports nothing of models, estimators or
    scenarios -- neither in the source nor at run time."""
    for name in REPORT_MODULES:
        tree = ast.parse((REPO / "reports" / f"{name}.py").read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            mods = []
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                mods = [node.module or ""]
            for m in mods:
                assert not m.startswith(("roadclass.models", "roadclass.estimators", "roadclass.scenarios")), (name, m)
    code = ("import sys, roadclass.reports.build, roadclass.reports.figures, roadclass.reports.html, roadclass.reports.pdf; "
            "bad = sorted(m for m in sys.modules if m.split('.')[:2] in (['roadclass', 'models'], ['roadclass', 'estimators'], ['roadclass', 'scenarios'])); "
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_templates_are_package_data():
    import tomllib

    cfg = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    assert "*.j2" in cfg["tool"]["setuptools"]["package-data"]["roadclass.reports.templates"]
    assert (REPO / "reports" / "templates" / "report.html.j2").is_file()


def test_usage_svgs_have_ids_unique_per_figure():
    """matplotlib names ids from a fixed hash salt: two inlined figures would share them."""
    import matplotlib.pyplot as plt

    from roadclass.reports.usage import unique_ids

    svgs = []
    for name in ("one", "two"):
        fig, ax = plt.subplots()
        ax.plot([0, 1], [1, 0], "o-")
        svgs.append((name, _svg_of(fig)))
        plt.close(fig)
    raw = [set(re.findall(r'\bid="([^"]+)"', s)) for _, s in svgs]
    assert raw[0] & raw[1]  # the problem exists
    done = [unique_ids(s, name) for name, s in svgs]
    ids = [re.findall(r'\bid="([^"]+)"', s) for s in done]
    assert not set(ids[0]) & set(ids[1])
    for s, own in zip(done, ids):
        refs = re.findall(r'href="#([^"]+)"', s) + re.findall(r"url\(#([^)]+)\)", s)
        assert refs and set(refs) <= set(own)  # every reference points into its own figure


def _svg_of(fig) -> str:
    import io

    import matplotlib

    buf = io.StringIO()
    with matplotlib.rc_context({"svg.hashsalt": "roadclass"}):
        fig.savefig(buf, format="svg")
    return buf.getvalue()


# --------------------------------------------------------------------------- Robustness
def _section(data, sid):
    (sec,) = [s for s in document(data) if s.id == sid]
    return sec


def _tables(sec):
    from roadclass.reports.build import Table

    return [b for b in sec.blocks if isinstance(b, Table)]


def test_robustness_section_shows_every_world_variant_and_sensor_set():
    """One table per sensor set, the ideal world first, per variant accuracy (with its
    distance to the ideal world in percentage points), share classified, bias."""
    data = fixture_data()
    tables = _tables(_section(data, "robustness"))
    defl, imu = tables[0], tables[1]
    assert defl.title == "Sensors 'deflections' (defl_front, defl_rear), tracks pooled"
    assert defl.header == ["World", "'ml' accuracy", "'ml' classified", "'ml' bias",
                           "'robust' accuracy", "'robust' classified", "'robust' bias"]
    assert [r[0] for r in defl.rows] == ["ideal", "contact_patch", "all"]
    assert defl.rows[0] == ["ideal", "100.0 %", "100 %", "+0.00", "95.0 %", "100 %", "+0.00"]
    # 62.5 % against the ideal 100 %: -37.5 points; 60 % against 95 %: -35
    assert defl.rows[1] == ["contact_patch", "62.5 % (-37.5)", "100 %", "-0.38", "60.0 % (-35.0)", "100 %", "-0.38"]
    assert defl.rows[2][1:4] == ["50.0 % (-50.0)", "88 %", "-0.38"]
    # errors of two classes or more are named; a cell without classified buffers shows dashes
    assert imu.rows[2][1] == "40.0 % (-59.0), 3 × 2+"
    assert imu.rows[2][4:] == ["–", "0 %", "–"]
    per_track = tables[2]
    assert len(per_track.rows) == len(data["robustness"]["rows"]) == 3 * 2 * 2 * 2
    assert per_track.rows[0][:5] == ["ideal", "ramp", "'ml'", "deflections", "100.0 %"]


def test_robustness_finding_is_listed_in_the_summary():
    from roadclass.reports.build import Bullets

    data = fixture_data()
    (bullets,) = [b for b in _section(data, "summary").blocks if isinstance(b, Bullets)]
    leads = [lead for lead, _ in bullets.items]
    assert leads.index("In the reality twin") == leads.index("Worst errors") + 1


def test_a_data_file_without_robustness_still_builds_its_document():
    data = fixture_data()
    del data["robustness"]
    assert "robustness" not in [s.id for s in document(data)]


def test_knowledge_tables_compare_what_the_estimator_knows():
    """With ``configs`` (report_runner.ROBUSTNESS_CONFIGS) one more table per sensor set:
    per world and variant, each configuration's accuracy and share classified + bounded
    with the bounds that held; the calibration per world is named."""
    import copy
    data = fixture_data()
    rob = data["robustness"]
    hold = copy.deepcopy(rob["pooled"])
    for r in hold:
        if r["world"] == "all" and r["accuracy"] is not None:
            r.update(accuracy=0.9375, share_classified=0.75, share_bounded=0.125, bounds={"n": 16, "right": 15},
                     errors_2plus=0)
    rob["configs"] = [{"name": "nominal", "label": "the nominal bike", "pooled": rob["pooled"], "calibration": {},
                       "wall_time_s": 1.0},
                      {"name": "calibrated", "label": "calibrated", "pooled": hold, "wall_time_s": 1.0,
                       "calibration": {"all": {"seed": 9201, "payload_kg": 74.5, "contact_length_m": 0.215}}}]
    sec = _section(data, "robustness")
    tables = [t for t in _tables(sec) if t.title.startswith("What the estimator knows")]
    assert [t.title for t in tables] == ["What the estimator knows, sensors 'deflections', tracks pooled",
                                         "What the estimator knows, sensors 'imu', tracks pooled"]
    t = tables[0]
    assert t.header == ["World", "Variant", "'nominal' accuracy", "'nominal' classified + bounded",
                        "'calibrated' accuracy", "'calibrated' classified + bounded"]
    row = [r for r in t.rows if r[:2] == ["all", "'ml'"]][0]
    assert row[2:] == ["50.0 %", "88 %", "93.8 %", "75 % + 12 % (15/16 held)"]
    text = " ".join(getattr(b, "text", "") for b in sec.blocks)
    assert "payload +74.5 kg, contact length 215 mm" in text and "tuning seed 9201" in text


def test_the_robustness_targets_table_gives_each_target_its_verdict():
    """``robustness.targets`` (report_runner.robustness_checks) as one table with the
    verdicts, and the number met in its title; the summary's checks stay those of tests."""
    from roadclass.reports.build import FAIL, PASS
    data = fixture_data()
    rob = data["robustness"]
    rob["configs"] = [{"name": "nominal", "label": "n", "pooled": rob["pooled"], "calibration": {}, "wall_time_s": 1.0},
                      {"name": "calibrated", "label": "c", "pooled": rob["pooled"], "calibration": {},
                       "wall_time_s": 1.0}]
    rob["targets"] = [{"section": "robustness", "item": "all effects: accuracy ('calibrated', 'ml', deflections)",
                       "ours": "94.50 %", "paper": "-", "threshold": ">= 97.00 %", "passed": False, "source": "x",
                       "note": ""},
                      {"section": "robustness", "item": "ideal world: accuracy ('calibrated', 'ml', deflections)",
                       "ours": "99.80 %", "paper": "-", "threshold": ">= 99.50 %", "passed": True, "source": "x",
                       "note": ""}]
    (t,) = [t for t in _tables(_section(data, "robustness")) if t.title.startswith("Issue 9's targets")]
    assert t.title.endswith("configuration 'calibrated': 1 of 2 met")
    assert [r[3] for r in t.rows] == [FAIL, PASS] and t.rows[0][:3] == [rob["targets"][0]["item"], "94.50 %",
                                                                        ">= 97.00 %"]
