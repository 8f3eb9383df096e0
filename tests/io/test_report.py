"""report.html: written with the other outputs by `run` and `compare`, well-formed, self-contained
(its figures embedded, linked above the size bound), escaped, deterministic, showing the headline
model and the numbers of metrics.json, and, in a real headless Chromium, 1400 px wide at most."""

import base64
import functools
import html
import json
import re
import shutil
import subprocess
from html.parser import HTMLParser

import pytest

from dawr_mj.analysis.headline import headline
from dawr_mj.compensators import COMPENSATORS
from dawr_mj.conventions import METRICS
from dawr_mj.io.locked_versions import describe, lock_status
from dawr_mj.io.report import EMBED_LIMIT, REPORT_FILE, render_report
from dawr_mj.io.terminal_table import RAN_AWAY_NOTE, status_text
from dawr_mj.runners.run import run_scenario
from dawr_mj.spec.loading import load_scenario
from tests.conftest import ARM_RUN, SCENARIOS, SHORT, paper_document, run_cli
from tests.runaway_case import runaway_outcome

VOID = {"meta", "img", "br", "hr", "link", "input", "col", "area", "base", "wbr", "source"}
CHROMIUM = "chromium"
WINDOW = (1400, 1000)
"""The browser window the page must fit without scrolling sideways [px]."""


class Page(HTMLParser):
    """Parses a page and records what is wrong with its nesting; keeps its tags, the full (metrics)
    table's rows (each its `data-compensator`, then its cells' texts) and headers, and the headline
    tables (each its header texts and rows: `data-law`, then (text, class) per cell)."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.errors, self.stack, self.tags, self.rows, self.headers = [], [], [], [], []
        self.headlines = []
        self.doctype, self._cell, self._table = None, None, None
        self.feed(text)
        self.close()
        if self.stack:
            self.errors.append(f"never closed: {self.stack}")

    def handle_decl(self, decl):
        self.doctype = decl

    def unknown_decl(self, data):
        self.errors.append(f"unknown declaration {data!r}")

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.append((tag, attrs))
        if tag == "table" and attrs.get("class") in ("metrics", "headline"):
            self._table = attrs["class"]
            if self._table == "headline":
                self.headlines.append({"headers": [], "rows": []})
        if self._table == "metrics" and tag == "tr" and "data-compensator" in attrs:
            self.rows.append([attrs["data-compensator"]])
        if self._table == "headline" and tag == "tr" and "data-law" in attrs:
            self.headlines[-1]["rows"].append([attrs["data-law"]])
        if self._table and tag in ("td", "th"):
            self._cell = ([], attrs.get("class", ""))
        if tag == "br" and self._cell is not None:
            self._cell[0].append(" ")  # a header's unit, on a line of its own
        if tag not in VOID:
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> while {self.stack[-1:]} is open")
            return
        self.stack.pop()
        if tag in ("td", "th") and self._cell is not None:
            text = " ".join("".join(self._cell[0]).split())
            if self._table == "metrics":
                (self.headers if tag == "th" else self.rows[-1]).append(text)
            elif tag == "th":
                self.headlines[-1]["headers"].append(text)
            else:
                self.headlines[-1]["rows"][-1].append((text, self._cell[1]))
            self._cell = None
        if tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell[0].append(data)

    def sources(self) -> list[str]:
        return [attrs["src"] for tag, attrs in self.tags if tag == "img"]


def _decoded(source: str) -> bytes:
    """The bytes of a PNG's data URI (fails for anything else)."""
    prefix = "data:image/png;base64,"
    assert source.startswith(prefix), source[:60]
    return base64.b64decode(source[len(prefix):], validate=True)


def _number(cell: str) -> float:
    """A cell's number, the best mark and what follows it (a unit, an output's name) left off."""
    return float(cell.split(" ")[0].rstrip("*"))


def _page(folder) -> tuple[str, Page]:
    text = (folder / REPORT_FILE).read_text(encoding="utf-8")
    page = Page(text)
    assert page.errors == [] and page.doctype == "DOCTYPE html"
    return text, page


@functools.cache
def _short_outcome():
    """paper_position cut to 2 s as `SHORT` cuts it, run in this process as `dawr-mj run` runs it."""
    scenario = load_scenario(SCENARIOS / "paper_position.yaml", SHORT[1::2])
    return run_scenario(scenario, sensitivity=True)


@pytest.fixture(scope="module")
def folders(cli_run, tmp_path_factory):
    """{"run": the shared short run's folder, "compare": a compare's of this module}, their processes."""
    scenario = str(SCENARIOS / "paper_position.yaml")
    shared, run = cli_run("run", scenario, *SHORT)
    compare_folder = tmp_path_factory.mktemp("reports") / "compare"
    compare = run_cli("compare", scenario, "--out", str(compare_folder), "--no-rerun", *SHORT)
    return {"run": shared, "compare": compare_folder}, run, compare


@pytest.mark.slow
def test_run_writes_a_well_formed_self_contained_report_and_links_it_last(folders):
    base, run, _ = folders
    assert run.returncode == 0, run.stderr
    out = base["run"]
    assert run.stdout.splitlines()[-1] == f"report: {(out / REPORT_FILE).absolute()}"
    assert f"wrote {out / REPORT_FILE}" in run.stdout
    text, page = _page(out)
    assert [row[0] for row in page.rows] == ["none", "daw", "unsaturated"]
    # the figures are in the page: each data URI holds the very bytes of the PNG beside it
    figures = ["overlay.png", "none.png", "daw.png"]
    assert [_decoded(src) for src in page.sources()] == [(out / name).read_bytes() for name in figures]
    assert "The figures are embedded" in text
    links = [attrs["href"] for tag, attrs in page.tags if tag == "a"]
    assert links == ["metrics.json", "traces.parquet", *figures, "run_info.json", "recording.rrd"]
    assert all((out / link).is_file() for link in links)
    assert "<script" not in text and "http" not in text.replace("http-equiv", "")  # nothing fetched
    assert f"dawr-mj replay {out.absolute()}" in text
    assert len(text) < EMBED_LIMIT + 100_000


@pytest.mark.slow
def test_above_the_size_bound_the_figures_are_linked_and_the_page_says_so(folders):
    base, _, _ = folders
    out = base["run"]
    outcome = _short_outcome()
    files = ["metrics.json", "overlay.png", "none.png", "daw.png"]
    size = sum(len(base64.b64encode((out / name).read_bytes())) for name in files[1:])
    inside = render_report(outcome, files=files, info=None, out_dir=out, embed_limit=size)
    assert [src[:22] for src in Page(inside).sources()] == ["data:image/png;base64,"] * 3
    page = render_report(outcome, files=files, info=None, out_dir=out, embed_limit=size - 1)
    assert Page(page).sources() == files[1:]  # relative links to the PNGs beside it, as before
    mb = f"{size / 2**20:.1f} MB"
    assert f"The figures ({mb}) are more than this page embeds ({mb}): they are linked" in page
    assert len(page) < 40_000


@pytest.mark.slow
def test_the_full_table_shows_every_metric_of_metrics_json_with_its_unit(folders):
    base, _, _ = folders
    out = base["run"]
    text, page = _page(out)
    assert "<details>\n<summary>Every metric, per law: the numbers of <code>metrics.json</code>" in text
    doc = json.loads((out / "metrics.json").read_text())
    rows = {**doc["compensators"], "unsaturated": doc["unsaturated"]}
    units = {"overshoot": "m", "iae": "m s", "J": "m^2 s^3", "settling_time": "s", "peak_torque_rate": "N/s",
             "l2_gain": "m/N", "saturated_fraction": ""}
    headers = page.headers[2:]  # after law and status: the metrics, in words, the unit below
    assert page.headers[:2] == ["law", "status"] and len(headers) == len(METRICS)
    assert headers[METRICS.index("peak_error_after_release")] == "peak |e| after t_r [m]"
    assert "saturated_fraction" not in text.split("<h2>Figures")[0].split("</summary>")[1]  # no code names
    for metric, header in zip(METRICS, headers, strict=True):
        if metric in units:
            assert header.endswith(f" [{units[metric]}]") if units[metric] else "[" not in header, header
    for row in page.rows:
        comp, name, status, cells = row[0], row[1], row[2], row[3:]
        assert name == comp and status == rows[comp]["status"] == "ok"
        assert len(cells) == len(METRICS)
        for metric, cell in zip(METRICS, cells, strict=True):
            value = rows[comp][metric]
            if value is None:
                assert cell in ("never", "-"), (comp, metric, cell)
            elif value == 0 and metric in ("settling_time", "unwinding_time"):
                assert cell == "in band", (comp, metric, cell)
            else:  # 4 significant digits, as the terminal shows them
                assert _number(cell) == pytest.approx(value, rel=5e-4, abs=1e-300), (comp, metric, cell)
                assert len(cell.replace("-", "").replace(".", "").split("e")[0].lstrip("0")) <= 4, cell


@pytest.mark.slow
def test_the_headline_has_a_row_per_law_and_marks_the_models_best(folders):
    base, _, _ = folders
    _, page = _page(base["run"])
    (table,) = page.headlines  # one output kind (the slider's m), no joint of its own: one table
    assert table["headers"] == ["law", "status", "peak |e| after release [m]", "J (eq. 12) [m^2 s^3]",
                                "||y - y_twin|| [m s^0.5]", "settle [s]", "time saturated [s]"]
    outcome = _short_outcome()
    (block,) = headline(outcome).blocks
    labels = [row.label for row in block.rows]
    assert [row[0] for row in table["rows"]] == labels == ["none", "daw", "unsaturated"]
    for shown, row in zip(table["rows"], block.rows, strict=True):
        assert shown[1:3] == [(row.label, "name"), (status_text(row.status), "name")]  # then the values
        for (text, kind), column in zip(shown[3:], block.columns, strict=True):
            cell = row.cells[column.key]
            assert (kind == "best") == cell.best == text.endswith("*"), (row.label, column.key, text)
            assert " " not in text or text == "in band"  # one output: no output's name after the value
            if column.key == "settling" and (cell.never or cell.value == 0):
                assert text == ("never" if cell.never else "in band"), (row.label, text)
            else:
                assert _number(text) == pytest.approx(cell.value, rel=5e-4, abs=1e-300), (row.label, text)
    assert any(kind == "best" for row in table["rows"] for _, kind in row[3:])  # daw beats none somewhere
    assert not any(kind == "best" for _, kind in table["rows"][-1][3:])  # the twin never competes


@pytest.mark.slow
def test_a_runaway_reads_as_its_peak_error_with_its_flags_once_and_the_saturating_joints_follow():
    outcome = runaway_outcome()  # a UR5's elbow spins ~19 turns under 200 N m, with or without DAW
    text = render_report(outcome, files=[], info=None, out_dir=SCENARIOS)
    page = Page(text)
    assert page.errors == []
    model = headline(outcome)
    main, *joints = page.headlines
    assert len(joints) == len(model.joint_blocks) >= 1 and "elbow_joint" in model.saturating
    rows = {row[0]: row for row in main["rows"]}
    for label in ("none", "daw"):
        assert rows[label][2] == ("ran away", "name bad")
        peak, _, joint = rows[label][3][0].partition(" ")
        assert _number(peak) > 100 and joint == "elbow_joint"  # two-sided: a runaway never reads as small
        flags = next(r for r in model.blocks[0].rows if r.label == label).status.runaways
        said = "; ".join(f"{r.joint} {', '.join(r.flags)}" for r in flags)
        assert text.count(f"<li>ran away: {label}: {html.escape(said)}</li>") == 1
    assert rows["unsaturated"][2] == ("ok", "name")
    assert f"<li>{html.escape(RAN_AWAY_NOTE)}</li>" in text
    assert f"<h3>The saturating joints: {', '.join(model.saturating)}</h3>" in text


@pytest.mark.slow
def test_compare_writes_a_report_with_a_row_per_compensator_and_the_twin(folders):
    base, _, compare = folders
    assert compare.returncode == 0, compare.stderr
    out = base["compare"]
    text, page = _page(out)
    doc = json.loads((out / "metrics.json").read_text())
    assert [row[0] for row in page.rows] == [*doc["compensators"], "unsaturated"]
    assert [row[0] for row in page.headlines[0]["rows"]] == [*doc["compensators"], "unsaturated"]
    assert len(page.rows) == len(COMPENSATORS) + 1  # every built-in law and the twin
    names = ["overlay.png", *(f"{label}.png" for label in doc["compensators"])]
    assert [_decoded(src) for src in page.sources()] == [(out / name).read_bytes() for name in names]
    assert "recording.rrd" not in text and "--no-rerun" in text  # no recording to replay, and it says why
    assert compare.stdout.splitlines()[-1] == f"report: {(out / REPORT_FILE).absolute()}"


@pytest.mark.slow
def test_the_same_run_gives_the_same_report(folders):
    base, _, compare = folders
    first = (base["compare"] / REPORT_FILE).read_bytes()
    again = run_cli("compare", str(SCENARIOS / "paper_position.yaml"), "--out", str(base["compare"]),
                    "--no-rerun", *SHORT)
    assert again.returncode == 0, again.stderr
    assert (base["compare"] / REPORT_FILE).read_bytes() == first
    info = json.loads((base["compare"] / "run_info.json").read_text())
    assert info["started"].encode() not in first  # the times stay in run_info.json


@pytest.mark.slow
def test_the_scenario_as_run_shows_the_file_and_the_overrides(folders):
    base, _, _ = folders
    text, _ = _page(base["run"])
    assert "<code>--set duration=2</code>" in text and "<code>--set disturbances.0.end=1.5</code>" in text
    source = (SCENARIOS / "paper_position.yaml").read_text()
    first_line = source.splitlines()[0]
    assert first_line and first_line.replace("'", "&#x27;") in text  # the file as it is
    assert "duration: 2.0\n" in text  # the validated scenario, overrides applied


@pytest.mark.slow
def test_every_string_from_the_scenario_is_escaped(tmp_path, write_scenario):
    doc = paper_document()
    doc.update(duration=2.0, description='<script>alert("x")</script> & <b>bold</b>')
    doc["disturbances"][0]["end"] = 1.5
    path = write_scenario(doc)
    out = tmp_path / "out"
    # the file's description shows in its text, the override's everywhere else
    proc = run_cli("run", str(path), "--out", str(out), "--no-rerun", "--set", "description=<i>it</i> & co")
    assert proc.returncode == 0, proc.stderr
    text, page = _page(out)
    assert "<script" not in text and "<b>" not in text and "<i>" not in text
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; &lt;b&gt;bold&lt;/b&gt;" in text
    assert "<h1>paper_position</h1>\n<p>&lt;i&gt;it&lt;/i&gt; &amp; co</p>" in text
    assert "<code>--set description=&lt;i&gt;it&lt;/i&gt; &amp; co</code>" in text
    assert not {tag for tag, _ in page.tags} & {"script", "b", "i"}


@pytest.mark.slow
def test_a_multi_output_run_has_a_row_per_compensator_and_output(cli_run):
    out, proc = cli_run(*ARM_RUN)
    assert proc.returncode == 0, proc.stderr
    _, page = _page(out)
    doc = json.loads((out / "metrics.json").read_text())
    joints = doc["outputs"]
    assert len(joints) == 7
    assert [row[0] for row in page.rows] == [c for c in [*doc["compensators"], "unsaturated"] for _ in joints]
    first = page.rows[0]  # compensator, status, output, then the metrics
    assert first[1:4] == ["none", "ok", joints[0]] and len(first) == 4 + len(METRICS)
    assert [row[1] for row in page.rows[1:7]] == joints[1:]  # later rows of a block: output first
    assert all(len(row) == 2 + len(METRICS) for row in page.rows[1:7])
    value = doc["compensators"]["none"]["overshoot"][joints[0]]
    assert _number(first[4]) == pytest.approx(value, rel=5e-4, abs=1e-300)
    assert page.headers[3] == "overshoot [rad]"


@pytest.mark.slow
def test_the_report_says_whether_the_run_used_the_locked_versions(folders):
    base, _, _ = folders
    text, _ = _page(base["run"])
    info = json.loads((base["run"] / "run_info.json").read_text())
    assert info["lock"] == lock_status().as_json()  # the CLI ran on this Python
    assert f"<dt>against the lock</dt><dd>{html.escape(describe(info['lock']))}</dd>" in text


def _chromium() -> str:
    """Chromium's path; fails (never skips) without it, saying how to install it."""
    found = shutil.which(CHROMIUM)
    if found is None:
        pytest.fail("report.html is checked in a headless browser and no `chromium` is on PATH: install "
                    "Debian's chromium (as root: apt-get install -y chromium)", pytrace=False)
    return found


_PROBE = """<script>
addEventListener("load", () => {
  const root = document.documentElement, measure = () => ({
    scroll_width: root.scrollWidth, client_width: root.clientWidth, height: root.scrollHeight});
  const closed = measure();
  document.querySelectorAll("details").forEach(d => { d.open = true; });
  const out = document.createElement("pre");
  out.id = "measured";
  out.textContent = JSON.stringify({closed, open: measure(), inner_width: innerWidth,
    images: [...document.images].map(i => ({data: i.src.startsWith("data:"),
                                             decoded: i.complete && i.naturalWidth > 0}))});
  document.body.append(out);
});
</script>"""
"""Measures the page once loaded, its <details> closed and then open: the document's width and
height against the viewport's width (scrollbar off), and whether each image is a data URI and
decoded; writes it as JSON into the DOM, where `--dump-dom` prints it."""


def _in_browser(page, tmp_path) -> dict:
    """What headless Chromium in a `WINDOW` window measures of the page at `page` (`_PROBE`)."""
    probe = tmp_path / "probe.html"
    text = page.read_text(encoding="utf-8")
    probe.write_text(text.replace("</body>", _PROBE + "\n</body>"), encoding="utf-8")
    proc = subprocess.run(
        [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         f"--user-data-dir={tmp_path / 'profile'}",
         f"--window-size={WINDOW[0]},{WINDOW[1]}", "--run-all-compositor-stages-before-draw",
         "--virtual-time-budget=10000", "--dump-dom", probe.as_uri()],
        capture_output=True, text=True, timeout=120,
    )
    found = re.search(r'<pre id="measured">(.*?)</pre>', proc.stdout)
    assert found, f"chromium exited {proc.returncode} without measuring the page: {proc.stderr[-2000:]}"
    return json.loads(html.unescape(found.group(1)))


@pytest.mark.slow
@pytest.mark.parametrize("case", ["compare", "arm"])
def test_in_a_browser_the_page_fits_1400_px_and_its_figures_decode(case, folders, cli_run, tmp_path):
    """Every law of sec. 5.1 (eight figures) and a 7-joint arm (the widest full table), in Chromium."""
    out = folders[0]["compare"] if case == "compare" else cli_run(*ARM_RUN)[0]
    measured = _in_browser(out / REPORT_FILE, tmp_path)
    assert measured["inner_width"] == WINDOW[0]
    for state in ("closed", "open"):  # the full table folded and unfolded: it scrolls in its own box
        width = measured[state]
        assert width["scroll_width"] <= width["client_width"] <= WINDOW[0], (state, width)
    assert measured["closed"]["height"] < 10_000  # at 1400 px: was 12,225 on the Panda with every law
    images = measured["images"]
    assert len(images) == len(Page((out / REPORT_FILE).read_text(encoding="utf-8")).sources()) >= 2
    assert all(image == {"data": True, "decoded": True} for image in images), images


def test_without_chromium_the_browser_tests_fail_saying_how_to_install_it(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))  # a PATH without chromium
    saying = r"install Debian's chromium \(as root: apt-get install -y chromium\)"
    with pytest.raises(pytest.fail.Exception, match=saying):
        _chromium()
