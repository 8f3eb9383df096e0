"""`dawr-mj suite`: the benchmark suite's scenarios, its league table, heatmap and suite.json.

The short suite runs once through the real CLI (module fixture, about 30 s on two cores); the
other tests read its folder, run small subsets, or need no simulation at all.
"""

from __future__ import annotations

import csv
import json
import math
import re
import shutil

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dawr_mj.compensators import COMPENSATORS
from dawr_mj.conventions import TWIN
from dawr_mj.errors import ScenarioError
from dawr_mj.runners.suite.definition import (
    SUITE_DIR,
    SUITE_VERSION,
    TABLE_METRICS,
    ScenarioResult,
    SuiteResult,
    SuiteScenario,
    best_label,
    choose,
    read_header,
    suite_laws,
    suite_scenarios,
)
from dawr_mj.runners.suite.league import (
    BEST,
    METRICS,
    best_laws,
    cell_text,
    heading,
    mean_ranks,
    metric_table,
)
from dawr_mj.runners.suite.table import heatmap_matrix
from dawr_mj.spec.loading import load_scenario
from tests.conftest import ROOT, run_cli, run_cli_on_terminal

FILES = sorted(p.stem for p in SUITE_DIR.glob("*.yaml"))
NAMES = list(suite_scenarios())
"""Every scenario the suite runs: each file, then its variants (FILE+VARIANT)."""
LAWS = list(COMPENSATORS)  # the built-in laws, in the registry's order (plugins are none here)
SCAN_LABEL = re.compile(r"\((\w+_scan\d+)\)$")


@pytest.fixture(scope="module")
def short_suite(tmp_path_factory):
    out = tmp_path_factory.mktemp("suite") / "out"
    result = run_cli("suite", "--short", "--out", str(out), "--quiet")
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    return out, result


def _table(out):
    with open(out / "league.csv", newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], {row[0]: dict(zip(rows[0], row, strict=True)) for row in rows[1:]}


def _metrics_json_value(document: dict, label: str, metric: str, output: str) -> float:
    """A value of a run's metrics.json: one output is a scalar, several are keyed by name."""
    row = document[TWIN] if label == TWIN else document["compensators"][label]
    value = row[metric]
    value = value[output] if isinstance(value, dict) else value
    return math.nan if value is None else value


@pytest.mark.slow
def test_the_short_suite_writes_every_file_with_a_row_per_law_and_a_group_per_scenario(short_suite):
    out, result = short_suite
    for name in ("league.md", "league.csv", "suite.json", "timing.json", "suite_heatmap.png"):
        assert (out / name).is_file() and f"wrote {out / name}" in result.stdout
    header, rows = _table(out)
    tuned = ("backcalc", "clamp")  # each followed by its best setting's row
    expected_rows = [*(r for law in LAWS for r in ([law, best_label(law)] if law in tuned else [law])), TWIN]
    assert list(rows) == expected_rows
    groups = list(dict.fromkeys(column.split("/")[0] for column in header[1:]))
    assert groups == NAMES
    for name in NAMES:  # the metric vector, then the setting, for every scenario
        columns = [c.split("/")[1].split(" [")[0] for c in header if c.startswith(f"{name}/")]
        assert columns == [*TABLE_METRICS, "setting"]
    markdown = (out / "league.md").read_text()
    assert f"version {SUITE_VERSION} (short form)" in markdown and "DAW's own design objective" in markdown
    sections = markdown.split("\n## ")[1:]
    assert [section.splitlines()[0] for section in sections[:len(TABLE_METRICS)]] == [
        heading(metric) for metric in TABLE_METRICS]  # a section per metric, in the CSV's order
    for metric, section in zip(TABLE_METRICS, sections, strict=False):
        table = [line for line in section.splitlines() if line.startswith("| ")]
        twin = [] if metric in ("tracking_deviation", "J") else [TWIN]  # 0 by definition there: no column
        shown = [label for label in expected_rows if label != TWIN]
        headers = [BEST if label.endswith("(best)") else label for label in [*shown, *twin]]
        assert table[0] == "| scenario (y) | " + " | ".join(headers) + " |"
        assert [line.split(" | ")[0] for line in table[1:]] == [
            f"| {name} ({document['unit']})" for name, document in zip(NAMES, _scenarios(out), strict=True)]
        assert max(map(len, table)) <= 145, metric  # one table of ~130 columns, not one of 129 columns
    assert (out / "suite_heatmap.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _scenarios(out) -> list[dict]:
    return json.loads((out / "suite.json").read_text())["scenarios"]


@pytest.mark.slow
def test_the_suite_prints_each_law_s_mean_rank_per_metric_in_100_columns(short_suite):
    out, result = short_suite
    lines = result.stdout.splitlines()
    league = [line for line in lines if not line.startswith("wrote ")]  # those name the (tmp) folder
    assert max(map(len, league)) <= 100 and len(league) < len(lines)
    assert lines[0].startswith(f"Benchmark suite v{SUITE_VERSION} (short form): each law's mean rank over "
                               f"{len(NAMES)} scenarios")
    header = next(line for line in lines if line.startswith("law "))
    assert header.split() == ["law", *" ".join(METRICS[m].column for m in TABLE_METRICS).split()]
    rows = {line[:15].strip(): line[15:].split() for line in lines[lines.index(header) + 2:][:9]}
    laws = [label for label in SuiteResult([], LAWS, True, 0.0).row_labels() if label != TWIN]
    assert list(rows) == laws  # the twin is no law: not ranked
    for column in range(len(TABLE_METRICS)):  # one best (or tied best) per column, the smallest mean
        cells = [rows[law][column] for law in laws]
        best = min(float(cell.rstrip("*")) for cell in cells)
        assert {float(c.rstrip("*")) for c in cells if c.endswith("*")} == {best}
        assert all(1.0 <= float(cell.rstrip("*")) <= len(laws) for cell in cells)
    assert f"wrote {len(NAMES)} NAME.metrics.json in {out}" in result.stdout
    assert not any(line.startswith(f"wrote {out / NAMES[0]}") for line in lines)  # not one line each


@pytest.mark.slow
def test_the_table_holds_the_runs_metrics_json_values(short_suite):
    out, _ = short_suite
    header, rows = _table(out)
    document = json.loads((out / "suite.json").read_text())
    assert document["suite_version"] == SUITE_VERSION and document["short"] is True
    assert [s["name"] for s in document["scenarios"]] == NAMES
    assert document["laws"] == LAWS
    timing = json.loads((out / "timing.json").read_text())
    assert timing["seconds"] > 0 and list(timing["scenarios"]) == NAMES
    checked = 0
    for scenario in document["scenarios"]:
        name, output = scenario["name"], scenario["output"]
        metrics = json.loads((out / f"{name}.metrics.json").read_text())
        for label, row in rows.items():
            setting = row[f"{name}/setting"]
            source = SCAN_LABEL.search(setting).group(1) if label.endswith("(best)") else label
            assert setting == "default" or label.endswith("(best)")
            for metric in TABLE_METRICS:
                column = next(c for c in header if c.startswith(f"{name}/{metric} ["))
                expected = _metrics_json_value(metrics, source, metric, output)
                cell = row[column]
                assert (cell == "" and math.isnan(expected)) or float(cell) == expected, (name, label, metric)
                assert scenario["values"][label][metric] == (None if math.isnan(expected) else expected)
                checked += 1
    assert checked == len(NAMES) * len(rows) * len(TABLE_METRICS)


@pytest.mark.slow
def test_a_best_baseline_is_never_worse_than_its_default_on_the_criterion(short_suite):
    out, _ = short_suite
    document = json.loads((out / "suite.json").read_text())
    for scenario in document["scenarios"]:
        values = scenario["values"]
        for law in ("backcalc", "clamp"):
            best, default = values[best_label(law)], values[law]
            assert best["tracking_deviation"] <= default["tracking_deviation"], scenario["name"]
    # DAW on the paper's 5.1: Theorem 1 exact, J is round-off (its own objective)
    position = next(s for s in document["scenarios"] if s["name"] == "paper_position")
    assert position["values"]["daw"]["J"] < 1e-12 * position["values"]["none"]["J"]


@pytest.mark.slow
def test_subsets_run_only_what_they_name_and_the_same_suite_gives_the_same_files(tmp_path):
    args = ["suite", "--short", "--laws", "daw,none", "--scenarios", "ur5_payload,two_link_step"]
    first, second = tmp_path / "a", tmp_path / "b"
    for out in (first, second):
        result = run_cli(*args, "--out", str(out))
        assert result.returncode == 0, result.stderr
        assert "1 of 2" not in result.stderr  # no progress into a pipe, --quiet or not
    header, rows = _table(first)
    assert list(rows) == ["daw", "none", TWIN]  # no baseline: no scan rows
    assert list(dict.fromkeys(c.split("/")[0] for c in header[1:])) == ["ur5_payload", "two_link_step"]
    assert sorted(p.name for p in first.iterdir() if not p.name.startswith(".")) == sorted(
        ["league.md", "league.csv", "suite.json", "timing.json", "suite_heatmap.png",
         "two_link_step.metrics.json", "ur5_payload.metrics.json"])
    for name in ("league.md", "league.csv", "suite.json", "suite_heatmap.png"):
        assert (first / name).read_bytes() == (second / name).read_bytes(), name
    text = (first / "suite.json").read_text()  # nothing of where or when it ran
    assert str(tmp_path) not in text and "seconds" not in text
    assert json.loads((first / "timing.json").read_text())["seconds"] > 0


@pytest.mark.slow
def test_on_a_terminal_the_suite_names_each_scenario_as_it_starts_but_not_with_quiet(tmp_path):
    args = ["suite", "--short", "--laws", "none", "--scenarios", "paper_position,paper_position+tanh"]
    shown = run_cli_on_terminal(*args, "--out", str(tmp_path / "shown"))
    quiet = run_cli_on_terminal(*args, "--out", str(tmp_path / "quiet"), "--quiet")
    assert shown.returncode == quiet.returncode == 0, shown.stderr + quiet.stderr
    assert shown.stderr.splitlines() == ["1 of 2: paper_position", "2 of 2: paper_position+tanh"]
    assert quiet.stderr == "" and shown.stdout.replace("shown", "quiet") == quiet.stdout


@pytest.mark.slow
@pytest.mark.parametrize(("option", "value", "said"), [
    ("--laws", "none,dwa", f"got 'dwa'; one of {', '.join(LAWS)} (did you mean 'daw'?)"),
    ("--scenarios", "paper_positon", "got 'paper_positon'; one of panda_force_wall"),
])
def test_an_unknown_law_or_scenario_is_one_line_and_nothing_runs(tmp_path, option, value, said):
    out = tmp_path / "out"
    result = run_cli("suite", option, value, "--out", str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: field '{option}': ") and said in lines[0]
    if option == "--scenarios":
        assert "(did you mean 'paper_position'?)" in lines[0]
    assert "Traceback" not in result.stderr and not out.exists()


def test_an_output_folder_that_is_a_file_is_refused_before_the_runs(tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("kept")
    result = run_cli("suite", "--scenarios", "two_link_step", "--out", str(taken))
    assert result.returncode == 2 and "is a file" in result.stderr and "Traceback" not in result.stderr
    assert taken.read_text() == "kept"


@pytest.mark.parametrize("name", FILES)
def test_every_suite_scenario_validates_and_says_its_version_output_and_purpose(name):
    path = SUITE_DIR / f"{name}.yaml"
    entry = read_header(path)
    text = path.read_text()
    assert text.startswith(f"# suite-version: {SUITE_VERSION}\n")
    assert "# Benchmark suite: " in text and len(entry.what) > 40
    scenario = load_scenario(path)
    load_scenario(path, list(entry.short))  # the short form's overrides are valid too
    for _, overrides in entry.variants:  # and each variant's, alone and after the short form's
        load_scenario(path, list(overrides))
        load_scenario(path, [*entry.short, *overrides])
    assert scenario.name == name
    # every file gates the suite's first conclusion: DAW's overshoot is below none's; where none is
    # chaotic (panda_force_wall: `dawr_mj.analysis.sensitivity`) by a ceiling on DAW's under a floor on none's
    daw = scenario.expect["daw"]["overshoot"]
    bound = daw.joints[entry.joint] if daw.joints else daw
    if bound.relative_to is None:
        none = scenario.expect["none"]["overshoot"]
        floor = none.joints[entry.joint] if none.joints else none
        assert bound.max is not None and floor.min is not None and bound.max < floor.min
    else:
        assert bound.relative_to == "none" and bound.max_ratio < 1.0


def test_the_suite_covers_the_issue_s_scenarios():
    robots = {name: load_scenario(SUITE_DIR / f"{name}.yaml").robot for name in FILES}
    assert {"paper_position", "paper_force", "panda_push", "ur5_payload", "panda_wall",
            "panda_force_wall", "two_link_step", "xarm7_lift_push"} == set(FILES)
    assert robots["xarm7_lift_push"].name == "xarm7"  # a 7-DOF arm no other shipped scenario uses
    others = [load_scenario(p).robot.name for p in (SUITE_DIR.parent).glob("*.yaml")]
    assert "xarm7" not in others


@pytest.mark.parametrize(("line", "field"), [
    ("# suite-version: 0", "'# suite-version': got '0'"),
    ("# suite-joint:", "'# suite-joint'"),
    ("# nothing", "'comment'"),
])
def test_a_wrong_header_names_the_file_and_the_line(tmp_path, line, field):
    source = (SUITE_DIR / "paper_position.yaml").read_text().splitlines()
    keep = {"version": 0, "joint": 1}
    if "version" in line or "joint" in line:
        source[keep["version" if "version" in line else "joint"]] = line
    else:
        source = [row for row in source if not row.startswith("# Benchmark suite:")]
    assert field in _header_refusal(tmp_path, source)


def _header_refusal(folder, source: list[str]) -> str:
    """The refusal of a suite folder holding `source` as its paper_position.yaml; it names the file."""
    (folder / "paper_position.yaml").write_text("\n".join(source) + "\n")
    with pytest.raises(ScenarioError) as caught:
        suite_scenarios(folder)
    assert str(folder / "paper_position.yaml") in str(caught.value)
    return str(caught.value)


def test_a_suite_joint_that_is_no_output_is_refused_before_anything_runs(tmp_path):
    from dawr_mj.runners.suite.runner import run_suite

    folder = tmp_path / "suite"
    folder.mkdir()
    shutil.copy(SUITE_DIR / "paper_position.yaml", folder)  # planned first: built, not run
    text = (SUITE_DIR / "ur5_payload.yaml").read_text().replace("# suite-joint: shoulder_lift_joint",
                                                                 "# suite-joint: shoulder_lift")
    (folder / "ur5_payload.yaml").write_text(text)
    said = r"got 'shoulder_lift'; one of the scenario's outputs .*did you mean 'shoulder_lift_joint'"
    with pytest.raises(ScenarioError, match=said):
        run_suite(tmp_path / "out", laws=["none"], short=True, folder=folder)
    assert not (tmp_path / "out").exists()


@settings(max_examples=40, deadline=None)
@given(st.lists(st.sampled_from(LAWS), min_size=1, max_size=8))
def test_choose_keeps_the_order_given_once_each(names):
    assert choose(names, LAWS, "--laws") == list(dict.fromkeys(names))
    assert choose(None, LAWS, "--laws") == LAWS


@settings(max_examples=40, deadline=None)
@given(st.text(
    alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12
).filter(lambda s: s not in LAWS))
def test_choose_refuses_any_unknown_name(name):
    with pytest.raises(ScenarioError, match=f"got '{name}'; one of none, daw"):
        choose(["daw", name], LAWS, "--laws")


def _synthetic_suite(deviations: np.ndarray) -> SuiteResult:
    """A SuiteResult with the given tracking_deviation per (law, scenario), NaN as undefined."""
    laws = LAWS[: deviations.shape[0]]
    scenarios = []
    for j in range(deviations.shape[1]):
        values = {law: {m: float(deviations[i, j]) if m == "tracking_deviation" else 0.0
                        for m in TABLE_METRICS} for i, law in enumerate(laws)}
        values[TWIN] = dict.fromkeys(TABLE_METRICS, 0.0)
        entry = SuiteScenario(f"s{j}", SUITE_DIR / f"s{j}.yaml", "q", (), "a test")
        scenarios.append(ScenarioResult(entry, "m", values, dict.fromkeys(values, "default"), {}, 0.0))
    return SuiteResult(scenarios, laws, False, 0.0)  # none of these laws is scanned: no best rows


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 3), st.integers(1, 4), st.data())
def test_the_heatmap_divides_each_scenario_by_its_largest_deviation(laws, columns, data):
    values = data.draw(st.lists(st.one_of(st.floats(0.0, 1e3), st.just(math.nan)),
                                min_size=laws * columns, max_size=laws * columns))
    deviations = np.array(values).reshape(laws, columns)
    labels, matrix = heatmap_matrix(_synthetic_suite(deviations))
    assert TWIN not in labels and matrix.shape == deviations.shape
    assert np.array_equal(np.isnan(matrix), np.isnan(deviations))
    for j in range(columns):
        column = deviations[:, j][np.isfinite(deviations[:, j])]
        if column.size and column.max() > 0:
            assert np.nanmax(matrix[:, j]) == 1.0 and np.nanmin(matrix[:, j]) >= 0.0
            assert np.allclose(matrix[:, j][np.isfinite(matrix[:, j])], column / column.max())


def _suite_of(metric: str, columns: list[list[float]]) -> SuiteResult:
    """A suite of `none`, `daw`, `conditional` (rows of each column: one scenario each) with these
    values of `metric`, the twin at 0.5."""
    suite = _synthetic_suite(np.zeros((3, len(columns))))
    for result, column in zip(suite.scenarios, columns, strict=True):
        for law, value in zip(suite.laws, column, strict=True):
            result.values[law][metric] = value
        result.values[TWIN][metric] = 0.5
    return suite


def test_the_best_law_is_the_smallest_magnitude_never_the_twin_nor_undefined_nor_a_tie_of_all():
    suite = _suite_of("error_at_release", [[-0.1, 0.2, -0.3], [math.nan, 0.4, 0.4], [0.7, 0.7, 0.7],
                                           [math.nan, math.nan, math.nan]])
    best = [best_laws(suite, result, "error_at_release") for result in suite.scenarios]
    assert best == [{"none"}, {"daw", "conditional"}, set(), set()]  # the twin's 0.5 never counts
    table = metric_table(suite, "error_at_release")
    assert table[0] == "| scenario (y) | none | daw | conditional | unsaturated |"
    assert table[2] == "| s0 (m) | **-0.1** | 0.2 | -0.3 | 0.5 |"
    assert table[3] == "| s1 (m) | - | **0.4** | **0.4** | 0.5 |" and "**" not in table[4] + table[5]


def test_a_law_s_rank_is_its_place_per_scenario_averaged_ties_sharing_undefined_last():
    suite = _suite_of("overshoot", [[3.0, 1.0, 2.0], [1.0, 1.0, math.nan], [math.nan, math.nan, 5.0]])
    ranks = {law: by_metric["overshoot"] for law, by_metric in mean_ranks(suite).items()}
    # s0: 3, 1, 2; s1: 1.5, 1.5, 3; s2: 2.5, 2.5, 1
    assert ranks == {"none": pytest.approx(7 / 3), "daw": pytest.approx(5 / 3), "conditional": 2.0}
    assert TWIN not in mean_ranks(suite)


@pytest.mark.parametrize(("value", "text"), [
    (0.0, "0"), (451.0, "451"), (0.0448, "0.0448"), (6.56e-05, "6.56e-5"), (-0.000133, "-1.33e-4"),
    (3.81e-10, "3.81e-10"), (12345.0, "1.23e4"), (math.nan, "-"), (math.inf, "-"),
])
def test_a_cell_has_three_significant_digits_and_a_short_exponent(value, text):
    assert cell_text(value) == text


def test_the_suite_takes_its_laws_from_the_registry():
    assert suite_laws()[: len(LAWS)] == LAWS and "mraw" in LAWS


# ---- variants: `# suite-variant:` runs a scenario again under its overrides


@pytest.mark.parametrize("name", FILES)
def test_every_suite_scenario_with_a_coulomb_estimate_also_runs_with_the_smoothed_one(name):
    """The suite reports both friction estimates: each file whose controller compensates Coulomb
    friction (every one: the estimate defaults to the plant's) has the variant `+tanh`."""
    entry = read_header(SUITE_DIR / f"{name}.yaml")
    scenario = load_scenario(entry.path)
    assert np.any(np.asarray(scenario.plant.friction.coulomb) > 0)  # the sign estimate chatters
    variants = dict(entry.variants)
    tanh = load_scenario(entry.path, list(variants["tanh"])).controller.friction_estimate
    assert tanh.shape == "tanh" and tanh.smoothing_velocity == 0.01
    chosen = suite_scenarios()[f"{name}+tanh"]
    assert chosen.overrides == variants["tanh"] and chosen.path == entry.path and chosen.joint == entry.joint


@pytest.mark.slow
def test_a_variant_is_its_own_column_group_with_its_own_numbers_and_scans(short_suite):
    out, _ = short_suite
    document = json.loads((out / "suite.json").read_text())
    by_name = {s["name"]: s for s in document["scenarios"]}
    sign, tanh = by_name["paper_position"], by_name["paper_position+tanh"]
    assert sign["file"] == tanh["file"] == "paper_position.yaml" and sign["overrides"] == []
    assert "controller.friction_estimate.shape=tanh" in tanh["overrides"]
    assert "Variant tanh" in tanh["what"] and "Variant" not in sign["what"]
    assert tanh["values"]["daw"] != sign["values"]["daw"]  # it measured something else
    assert tanh["settings"][best_label("backcalc")].startswith("T_t=")  # the scans ran in it too
    assert (out / "paper_position+tanh.metrics.json").is_file()


@pytest.mark.parametrize(("line", "said"), [
    ("# suite-variant: Tanh controller.friction_estimate.shape=tanh", "got 'Tanh'; a new variant name"),
    ("# suite-variant: tanh", "'# suite-variant tanh': got None; one or more `--set` overrides"),
    ("# suite-variant:", "'# suite-variant': got ''; a new variant name"),
    ("# suite-variant: tanh controller.friction_estimate.shape", "got 'controller.friction_estimate.shape'"),
    ("# suite-variant: tanh duration=5.0\n# suite-variant: tanh duration=4.0", "got 'tanh'; a new variant"),
])
def test_a_wrong_variant_line_names_the_file_and_what_is_allowed(tmp_path, line, said):
    source = (SUITE_DIR / "paper_position.yaml").read_text().splitlines()
    source = [row for row in source if not row.startswith("# suite-variant:")]
    source.insert(1, line)
    assert said in _header_refusal(tmp_path, source)


def test_a_variant_whose_override_is_invalid_is_refused_before_anything_runs(tmp_path):
    folder = tmp_path / "suite"
    folder.mkdir()
    text = (SUITE_DIR / "paper_position.yaml").read_text().replace(
        "controller.friction_estimate.shape=tanh", "controller.friction_estimate.shape=tan")
    (folder / "paper_position.yaml").write_text(text)
    from dawr_mj.runners.suite.runner import run_suite

    with pytest.raises(ScenarioError, match=r"controller.friction_estimate.shape': got 'tan'"):
        run_suite(tmp_path / "out", laws=["none"], short=True, folder=folder)
    assert not (tmp_path / "out").exists()


# ---- the out folder is held as a run's


@pytest.mark.slow
def test_a_file_at_one_of_the_suite_s_names_that_dawr_mj_did_not_write_is_refused_and_kept(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "league.md").write_text("my notes")
    result = run_cli("suite", "--short", "--laws", "none", "--scenarios", "two_link_step", "--out", str(out))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "league.md, which dawr-mj did not write" in lines[0]
    assert (out / "league.md").read_text() == "my notes"
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == ["league.md"]


@pytest.mark.slow
def test_a_second_suite_into_a_held_folder_is_refused_at_once(tmp_path):
    from dawr_mj.io.run_folder import RunFolder

    out = tmp_path / "out"
    with RunFolder(out):  # another suite (or run) holds it
        result = run_cli("suite", "--short", "--laws", "none", "--scenarios", "two_link_step",
                         "--out", str(out))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and f"output folder {out} is in use" in lines[0]
    assert not (out / "league.md").exists()


# ---- publishing into the README: `--readme`


README = SUITE_DIR.parent.parent / "README.md"
PUBLISH = ["suite", "--short", "--laws", "none,daw", "--scenarios", "two_link_step,two_link_step+tanh", "-q"]


@pytest.mark.slow
def test_readme_publishes_the_tables_between_the_markers_and_the_docs_beside_it(tmp_path):
    """A copy of the project's README: only its generated part changes, to the tables of this
    suite; league.md and the heatmap land in its docs/, byte for byte the suite's own."""
    readme = tmp_path / "README.md"
    original = README.read_text()
    readme.write_text(original)
    result = run_cli(*PUBLISH, "--out", str(tmp_path / "out"), "--readme", str(readme))
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    docs = tmp_path / "docs"
    for path in (docs / "suite" / "league.md", docs / "figures" / "suite_heatmap.png", readme):
        assert f"wrote {path}" in result.stdout
    assert (tmp_path / "docs/suite/league.md").read_bytes() == (tmp_path / "out/league.md").read_bytes()
    assert (tmp_path / "docs/figures/suite_heatmap.png").read_bytes() == (
        tmp_path / "out/suite_heatmap.png").read_bytes()
    text = readme.read_text()
    before, rest = original.split("<!-- suite:begin -->\n")
    after = rest.split("<!-- suite:end -->\n")[1]
    assert text.startswith(before + "<!-- suite:begin -->\n")
    assert text.endswith("<!-- suite:end -->\n" + after)
    block = text[len(before):len(text) - len(after)]
    assert "| scenario (y) | none | daw | unsaturated |" in block  # overshoot: the twin's beside the laws'
    assert "| scenario (y) | none | daw |\n" in block  # the deviation from the twin: no column of zeros
    assert "| two_link_step (rad) |" in block and "| two_link_step+tanh (rad) |" in block
    assert block.count("|---|") == 2 and "short form" in block  # overshoot and deviation
    assert f"**{heading('overshoot')}**" in block and f"**{heading('tracking_deviation')}**" in block
    assert "](docs/suite/league.md)" in block and "](docs/figures/suite_heatmap.png)" in block
    # published again: the same README (the generated part replaced, not appended)
    again = run_cli(*PUBLISH, "--out", str(tmp_path / "out"), "--readme", str(readme))
    assert again.returncode == 0, again.stderr
    assert readme.read_text() == text


@pytest.mark.parametrize(("markers", "said"), [
    ("", "got \"0 '<!-- suite:begin -->' and 0 '<!-- suite:end -->'\""),
    ("<!-- suite:begin -->\n<!-- suite:end -->\n<!-- suite:begin -->\n",
     "got \"2 '<!-- suite:begin -->' and 1"),
    ("<!-- suite:begin -->\n<!-- suite:end -->\n<!-- suite:end -->\n", "and 2 '<!-- suite:end -->'"),
    ("<!-- suite:end -->\n<!-- suite:begin -->\n", "the end first"),
])
def test_a_readme_without_one_pair_of_markers_is_refused_before_anything_runs(tmp_path, markers, said):
    readme = tmp_path / "README.md"
    readme.write_text(f"# a project\n\n{markers}kept\n")
    out = tmp_path / "out"
    result = run_cli(*PUBLISH, "--out", str(out), "--readme", str(readme))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {readme}: field '--readme': ")
    assert said in lines[0]
    assert "one '<!-- suite:begin -->' line and, after it, one '<!-- suite:end -->' line" in lines[0]
    assert readme.read_text() == f"# a project\n\n{markers}kept\n" and not out.exists()
    assert not (tmp_path / "docs").exists()


def test_a_missing_readme_is_one_line_and_nothing_runs(tmp_path):
    result = run_cli(*PUBLISH, "--out", str(tmp_path / "out"), "--readme", str(tmp_path / "NOPE.md"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(tmp_path / "NOPE.md") in lines[0] and "readable UTF-8 README" in lines[0]
    assert not (tmp_path / "out").exists()


def test_the_project_readme_has_the_markers_once():
    from dawr_mj.runners.suite.publish import read_readme

    read_readme(README)


# ---- the expect: gates keep the suite's conclusions


@pytest.mark.slow
def test_a_gate_fails_when_its_conclusion_flips(tmp_path):
    """`dawr-mj check` on a copy of paper_position whose fixed setting no longer carries the
    conclusion (backcalc at its default T_t = 0.354 s, 1.96 x DAW's overshoot, not the tuned 2 ms):
    exit 1, and the FAIL lines are that row's overshoot bound and nothing else."""
    text = (SUITE_DIR / "paper_position.yaml").read_text()
    assert "tracking_time: 0.002" in text
    copy = tmp_path / "paper_position.yaml"
    copy.write_text(text.replace("tracking_time: 0.002", "tracking_time: 0.354"))
    result = run_cli("check", str(copy))
    assert result.returncode == 1 and "Traceback" not in result.stderr, result.stdout + result.stderr
    fails = [line.split() for line in result.stdout.splitlines() if line.rstrip().endswith("FAIL")]
    assert [line[:2] for line in fails] == [["backcalc_2ms", "overshoot"]], fails
    assert "<= 1.15 x daw" in result.stdout


def test_a_suite_scenario_that_no_pose_holds_is_warned_about_before_it_runs(tmp_path, capsys):
    from dawr_mj.runners.suite.runner import run_suite

    folder = tmp_path / "suite"
    folder.mkdir()
    header = ("# suite-version: 2\n# suite-joint: elbow_joint\n"
              "# suite-short: duration=0.3 disturbances.0.end=0.3\n"
              "# Benchmark suite: a UR5's elbow pushed with 200 N m, beyond its 150 N m.\n")
    elbow = (ROOT / "tests" / "runners" / "scenarios" / "ur5_elbow.yaml").read_text()
    (folder / "ur5_elbow.yaml").write_text(header + elbow)
    run_suite(tmp_path / "out", laws=["none"], short=True, folder=folder)
    err = capsys.readouterr().err
    assert err.startswith("ur5_elbow: warning: elbow_joint cannot be held: d = 200 N m")
    assert err.count("\n") == 1  # one line, once
