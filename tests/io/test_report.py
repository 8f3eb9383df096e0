"""report.html: written with the other outputs by `run` and `compare`, well-formed, self-contained,
escaped, deterministic, and showing the numbers of metrics.json."""

import html
import json
from html.parser import HTMLParser

import pytest

from dawr_mj.compensators import COMPENSATORS
from dawr_mj.conventions import METRICS
from dawr_mj.io.locked_versions import describe, lock_status
from dawr_mj.io.report import REPORT_FILE
from tests.conftest import ARM_RUN, SCENARIOS, SHORT, paper_document, run_cli

VOID = {"meta", "img", "br", "hr", "link", "input", "col", "area", "base", "wbr", "source"}


class Page(HTMLParser):
    """Parses a page and records what is wrong with its nesting; keeps its tags and the metrics
    table's rows (each its `data-compensator`, then its cells' texts)."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.errors, self.stack, self.tags, self.rows = [], [], [], []
        self.doctype, self._cell = None, None
        self._in_metrics = False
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
        if tag == "table" and attrs.get("class") == "metrics":
            self._in_metrics = True
        if self._in_metrics and tag == "tr" and "data-compensator" in attrs:
            self.rows.append([attrs["data-compensator"]])
        if self._in_metrics and tag == "td":
            self._cell = []
        if tag not in VOID:
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> while {self.stack[-1:]} is open")
            return
        self.stack.pop()
        if tag == "td" and self._cell is not None and self.rows:
            self.rows[-1].append("".join(self._cell).strip())
            self._cell = None
        if tag == "table":
            self._in_metrics = False

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)

    def sources(self) -> list[str]:
        return [attrs["src"] for tag, attrs in self.tags if tag == "img"]


def _page(folder) -> tuple[str, Page]:
    text = (folder / REPORT_FILE).read_text(encoding="utf-8")
    page = Page(text)
    assert page.errors == [] and page.doctype == "DOCTYPE html"
    return text, page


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
    assert page.sources() == ["overlay.png", "none.png", "daw.png"]
    assert all((out / src).is_file() for src in page.sources())  # relative links to the PNGs beside it
    links = [attrs["href"] for tag, attrs in page.tags if tag == "a"]
    assert links == ["metrics.json", "traces.parquet", "overlay.png", "none.png", "daw.png", "run_info.json",
                     "recording.rrd"]
    assert all((out / link).is_file() for link in links)
    assert "<script" not in text and "http" not in text.replace("http-equiv", "")  # nothing fetched
    assert f"dawr-mj replay {out.absolute()}" in text
    assert len(text) < 40_000  # the figures are linked, not embedded


@pytest.mark.slow
def test_the_table_shows_every_metric_of_metrics_json_with_its_unit(folders):
    base, _, _ = folders
    out = base["run"]
    _, page = _page(out)
    doc = json.loads((out / "metrics.json").read_text())
    rows = {**doc["compensators"], "unsaturated": doc["unsaturated"]}
    units = {"overshoot": "m", "iae": "m s", "J": "m^2 s^3", "settling_time": "s", "peak_torque_rate": "N/s",
             "l2_gain": "m/N", "saturated_fraction": ""}
    for row in page.rows:
        comp, name, status, cells = row[0], row[1], row[2], row[3:]
        assert name == comp and status == rows[comp]["status"] == "ok"
        assert len(cells) == len(METRICS)
        for metric, cell in zip(METRICS, cells, strict=True):
            value = rows[comp][metric]
            number, _, unit = cell.partition(" ")
            if value is None:
                assert number in ("never", "-"), (comp, metric, cell)
                continue
            assert float(number) == pytest.approx(value, rel=1e-5, abs=1e-300), (comp, metric, cell)
            if metric in units:
                assert unit == units[metric], (comp, metric, cell)


@pytest.mark.slow
def test_compare_writes_a_report_with_a_row_per_compensator_and_the_twin(folders):
    base, _, compare = folders
    assert compare.returncode == 0, compare.stderr
    out = base["compare"]
    text, page = _page(out)
    doc = json.loads((out / "metrics.json").read_text())
    assert [row[0] for row in page.rows] == [*doc["compensators"], "unsaturated"]
    assert len(page.rows) == len(COMPENSATORS) + 1  # every built-in law and the twin
    assert all((out / src).is_file() for src in page.sources())
    assert len(page.sources()) == len(COMPENSATORS) + 1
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
    number, unit = first[4].split(" ", 1)
    assert float(number) == pytest.approx(value, rel=1e-5, abs=1e-300) and unit == "rad"


@pytest.mark.slow
def test_the_report_says_whether_the_run_used_the_locked_versions(folders):
    base, _, _ = folders
    text, _ = _page(base["run"])
    info = json.loads((base["run"] / "run_info.json").read_text())
    assert info["lock"] == lock_status().as_json()  # the CLI ran on this Python
    assert f"<dt>against the lock</dt><dd>{html.escape(describe(info['lock']))}</dd>" in text
