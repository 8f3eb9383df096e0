"""Hostile and careless YAML: expansion bombs, wrong types, YAML 1.1 booleans, merge keys, run names
that leave runs/, and `--set` indices. Each is refused before anything runs, with one error line
(file, field, value, what is allowed), exit code 2 and no traceback; nothing is written.

The CLI tests run the real `dawr-mj` in a subprocess with a timeout, so a loader that hangs again
fails the test instead of hanging it.
"""

import copy
import math
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from dawr_mj.compensators import registry
from dawr_mj.errors import Problem, ScenarioError, _show
from dawr_mj.runners.sweep.spec import load_sweep, prepare_job, yaml_value
from dawr_mj.spec.documents import MAX_ALIASES, MAX_NODES, parse_yaml, read_yaml
from dawr_mj.spec.loading import load_scenario, validate_scenario
from tests.conftest import ROOT, SCENARIOS, run_cli

BASE = SCENARIOS / "paper_position.yaml"
PAPER = read_yaml(BASE)


def paper() -> dict:
    """A fresh copy of paper_position.yaml's document (`--set` edits the one it is given)."""
    return copy.deepcopy(PAPER)

QUICK = 30
"""[s] a refused document must be reported well within (the CLI starts in about 1 s); the
unbounded loader was still expanding the bombs below after it."""
CHEAP = settings(max_examples=40, deadline=None, derandomize=True, database=None)


def refused(proc, *words: str) -> str:
    """The one error line of a refused command, after checking exit 2 and no traceback."""
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


# ---------------------------------------------------------------------------------------------
# 1. Expansion bombs below the alias limit


def bomb_levels(levels: int, fan: int, *, flow: bool = False) -> list[str]:
    """Anchored lists, each holding `fan` aliases of the one before: fan ** levels leaves from
    fan * (levels - 1) aliases."""
    items = [f"&a0 [{', '.join(['x'] * fan)}]"]
    items += [f"&a{i} [{', '.join([f'*a{i - 1}'] * fan)}]" for i in range(1, levels)]
    return items


BOMB = bomb_levels(21, 3)
"""3^21 = 1e10 leaves from 60 aliases, in 0.5 KB."""


def test_the_bomb_is_small_and_under_the_alias_limit():
    text = "\n".join(f"a{i}: {item}" for i, item in enumerate(BOMB))
    assert len(text) < 1024 and text.count("*") < MAX_ALIASES
    assert 3 ** len(BOMB) > 1e10


@pytest.mark.slow
def test_expansion_bomb_in_a_scenario_file(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text("".join(f"a{i}: {item}\n" for i, item in enumerate(BOMB)), encoding="utf-8")
    start = time.perf_counter()
    proc = run_cli("run", str(path), "--out", str(tmp_path / "out"), timeout=QUICK)
    # a10 (line 11) is the first list past 100 000 nodes: 3^10 leaves and 29 524 lists
    refused(proc, str(path), "line 11, column 6", f"expands to more than {MAX_NODES} nodes")
    assert time.perf_counter() - start < QUICK
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_expansion_bomb_in_a_set_value(tmp_path):
    value = f"[{', '.join(BOMB)}]"  # one flow sequence: the anchors and their aliases in one line
    proc = run_cli("run", str(BASE), "--set", f"description={value}", "--out", str(tmp_path / "out"),
                   timeout=QUICK)
    refused(proc, "field 'description'", "line 1, column", f"expands to more than {MAX_NODES} nodes")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_expansion_bomb_in_a_sweep_set(tmp_path):
    """A `set:` value is any YAML (the scenario's schema checks it when the base is prepared)."""
    spec = tmp_path / "spec.yaml"
    spec.write_text(f"scenario: {BASE}\ngrid: {{controller.gains.kd: [500.0]}}\n"
                    f"set:\n  description: [{', '.join(BOMB)}]\n", encoding="utf-8")
    proc = run_cli("sweep", str(spec), "--out", str(tmp_path / "out"), timeout=QUICK)
    refused(proc, str(spec), "line 4, column", f"expands to more than {MAX_NODES} nodes")
    assert not (tmp_path / "out").exists()


def expanded_size(levels: int, fan: int, mapping: bool) -> int:
    """Nodes of the document `shaped` writes with every alias expanded (a mapping's keys count)."""
    size, sizes = 1 + fan * (2 if mapping else 1), []
    for _ in range(levels):
        sizes.append(size)
        size = 1 + fan * (size + (1 if mapping else 0))
    return 1 + sum(1 + s for s in sizes)


def shaped(levels: int, fan: int, mapping: bool) -> str:
    """`levels` anchored collections of `fan` aliases of the one before, as lists or mappings."""
    def body(i: int) -> str:
        item = "x" if i == 0 else f"*a{i - 1}"
        return "{" + ", ".join(f"k{j}: {item}" for j in range(fan)) + "}" if mapping else \
            "[" + ", ".join([item] * fan) + "]"
    return "".join(f"a{i}: &a{i} {body(i)}\n" for i in range(levels))


@CHEAP
@given(st.integers(1, 30), st.integers(1, 12), st.booleans())
def test_random_expansions_parse_or_are_refused_by_the_limit_quickly(levels, fan, mapping):
    """Depth and fan-out at random: a document within MAX_NODES (and MAX_ALIASES) loads whole;
    a larger one is a ScenarioError naming the limit; either in well under a second."""
    text = shaped(levels, fan, mapping)
    size, aliases = expanded_size(levels, fan, mapping), fan * (levels - 1)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "shape.yaml"
        path.write_text(text, encoding="utf-8")
        start = time.perf_counter()
        try:
            doc = read_yaml(path)
        except ScenarioError as exc:
            message = str(exc)
            assert size > MAX_NODES or aliases > MAX_ALIASES, message
            assert f"{MAX_NODES} nodes" in message or f"{MAX_ALIASES} aliases" in message, message
        else:
            assert size <= MAX_NODES and aliases <= MAX_ALIASES
            assert len(doc) == levels
        assert time.perf_counter() - start < 1.0


def test_a_recursive_anchor_is_refused():
    with pytest.raises(yaml.MarkedYAMLError, match=r"the alias \*a is inside its own anchor"):
        parse_yaml("a: &a [1, *a]")


def test_messages_do_not_walk_a_shared_value_whole():
    """A value standing for 3^14 (4.8 million) items is shown by its first 80 characters, at
    once (its whole repr, 24 MB, takes about a second)."""
    value = ["x"] * 3
    for _ in range(14):
        value = [value] * 3
    start = time.perf_counter()
    line = str(Problem("f.yaml", "description", value, "a string"))
    assert time.perf_counter() - start < 0.05
    alike = ["x"] * 3  # the same first 80 characters: only the innermost lists are reached
    for level in range(14):
        alike = [alike] * (3 if level < 4 else 1)
    assert line == f"f.yaml: field 'description': got {repr(alike)[:77]}...; a string"


json_like = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=6),
    lambda children: st.lists(children, max_size=4) | st.tuples(children) | st.tuples()
    | st.dictionaries(st.text(max_size=4) | st.integers(), children, max_size=4),
    max_leaves=20,
)


@pytest.mark.slow
@CHEAP
@given(json_like, st.integers(4, 120))
def test_shown_values_are_the_start_of_their_repr(value, limit):
    text = repr(value)
    assert _show(value, limit) == (text if len(text) <= limit else text[: limit - 3] + "...")


def test_shown_values_survive_cycles_and_huge_integers():
    cycle: list = [1]
    cycle.append(cycle)
    assert _show(cycle) == "[1, [...]]"
    assert _show(10**5000) == "<an integer of about 5001 digits>"


# ---------------------------------------------------------------------------------------------
# 2. Wrong types are refused, YAML 1.2 booleans


@pytest.mark.slow
@pytest.mark.parametrize(("setting", "field", "words"), [
    ("robot.effort_limit=true", "robot.effort_limit", "got True; a number (a boolean is not a number)"),
    ("plant.joint_limits=off", "plant.joint_limits", "got 'off'; a boolean: true or false"),
])
def test_wrong_types_are_refused_by_the_cli(tmp_path, setting, field, words):
    proc = run_cli("run", str(BASE), "--set", setting, "--out", str(tmp_path / "out"))
    refused(proc, str(BASE), f"field '{field}'", words)
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
@pytest.mark.parametrize(("old", "new", "field", "words"), [
    ("value: 98.0", "value: 200 Nm", "disturbances.0.value",
     "got '200 Nm'; a number in N or N m (the field's unit), written without its unit: 200"),
    ("value: 98.0", 'value: "200 N m"', "disturbances.0.value",
     "got '200 N m'; a number in N or N m (the field's unit), written without its unit: 200"),
    ("duration: 10.0", "duration: 10 s", "duration",
     "got '10 s'; a number in s (the field's unit), written without its unit: 10"),
])
def test_a_number_written_with_its_unit_is_told_the_fields_unit(tmp_path, old, new, field, words):
    """YAML reads `200 Nm` as a string, quoted or not: the fix is to drop the unit, which the
    schema declares, not quotes the file does not have."""
    text = BASE.read_text(encoding="utf-8")
    assert text.count(old) == 1
    path = tmp_path / "units.yaml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    proc = run_cli("run", str(path), "--out", str(tmp_path / "out"))
    line = refused(proc, f"{path}: field '{field}': ")
    assert line.endswith(words), line
    assert not (tmp_path / "out").exists()


FIELD_KINDS = {
    "number": ["duration", "plant.timestep", "robot.effort_limit", "robot.effort_scale",
               "controller.gains.kp", "disturbances.0.value", "reference.step", "reference.prefilter.a1",
               "model.mass_scale", "metrics.settling_band", "plant.friction.coulomb"],
    "integer": ["sensing.delay", "sensing.seed"],
    "boolean": ["plant.joint_limits", "robot.balance_inertia"],
    "string": ["name", "description", "robot.name", "disturbances.0.joint"],
}
WRONG = {
    "number": st.booleans() | st.text(max_size=6) | st.sampled_from(["100", "1e3", "yes", ""]),
    "integer": st.booleans() | st.floats(allow_nan=False) | st.sampled_from(["3", "0"]),
    "boolean": st.integers() | st.floats(allow_nan=False)
    | st.sampled_from(["yes", "no", "on", "off", "y", "true", ""]),
    "string": st.booleans() | st.integers() | st.floats(allow_nan=False),
}


@st.composite
def wrong_typed(draw):
    kind = draw(st.sampled_from(sorted(FIELD_KINDS)))
    return kind, draw(st.sampled_from(FIELD_KINDS[kind])), draw(WRONG[kind])


@settings(CHEAP, max_examples=80)
@given(wrong_typed())
def test_a_wrong_type_is_refused_naming_its_field(case):
    """A value of another type, written as `--set` writes it, is refused for that field, saying
    what the field takes; nothing is converted."""
    kind, field, value = case
    with pytest.raises(ScenarioError) as info:
        validate_scenario(paper(), file=str(BASE), overrides=[f"{field}={yaml_value(value)}"])
    (problem,) = [p for p in info.value.problems if p.field == field]
    article = "an" if kind == "integer" else "a"
    assert problem.file == str(BASE) and problem.allowed.startswith(f"{article} {kind}"), problem


@pytest.mark.parametrize(("value", "accepted"), [(0.1, True), ([0.1], True), (True, False), ("0.1", False)])
def test_a_plugin_laws_parameters_are_numbers_too(value, accepted, monkeypatch):
    """The extra keys of a `class:` entry are its law's parameters: a number or one per output."""
    monkeypatch.setattr(registry, "_USER", {})  # validating registers the law: not for later tests
    doc = paper()
    law = "dawr_mj.compensators.backcalc:BackCalculation"
    doc["compensators"] = ["none", {"name": "tracking", "class": law, "tracking_time": value}]
    if accepted:
        assert validate_scenario(doc, file=str(BASE)).compensators[1].tracking_time == value
    else:
        with pytest.raises(ScenarioError, match=r"field 'compensators.1.tracking_time': got .*; a number \("):
            validate_scenario(doc, file=str(BASE))


def test_an_integer_is_a_number():
    scenario = validate_scenario(paper(), file=str(BASE), overrides=["duration=5", "robot.effort_limit=[80]"])
    assert scenario.duration == 5.0 and isinstance(scenario.duration, float)


@pytest.mark.parametrize(("text", "value"), [
    ("off", "off"), ("yes", "yes"), ("No", "No"), ("on", "on"), ("y", "y"),
    ("true", True), ("False", False), ("TRUE", True),
    ("1e-3", 0.001), ("1.0e4", 1e4), ("-.5", -0.5), (".inf", math.inf), ("010", 10), ("0o17", 15),
    ("0x1f", 31), ("1_000", "1_000"), ("1:30", "1:30"), ("2001-12-14", "2001-12-14"), ("=", "="),
    ("~", None), ("null", None), ("", None),
])
def test_plain_scalars_read_as_yaml_1_2_core(text, value):
    assert parse_yaml(f"a: {text}") == {"a": value}


def test_yaml_1_1_booleans_tagged_explicitly_are_refused():
    with pytest.raises(yaml.YAMLError, match="'yes' is not a YAML 1.2 boolean"):
        parse_yaml("a: !!bool yes")


yaml_like = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False)
    | st.text(max_size=6) | st.sampled_from(["1e3", "0o17", "1_0", "yes", "<<", "~", "-.5", ".NaN"]),
    lambda children: st.lists(children, max_size=4)
    | st.dictionaries(st.text(max_size=4), children, max_size=4),
    max_leaves=20,
)


@CHEAP
@given(yaml_like)
def test_yaml_values_read_back_equal(value):
    """What the sweep writes as `--set` lines reads back as it was, strings that look like YAML
    1.2 numbers included (PyYAML's dumper alone would leave `1e3` unquoted)."""
    assert parse_yaml(yaml_value(value)) == value


def test_a_huge_integer_is_a_problem_not_a_value_error(tmp_path):
    """PyYAML's int() of more digits than Python converts raised ValueError (a traceback)."""
    path = tmp_path / "big.yaml"
    path.write_text("duration: " + "9" * 5000 + "\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match="line 1, column 11.*an integer of 5000 digits is too long"):
        read_yaml(path)


FIXED = "{duration: 2.0, disturbances.0.end: 1.5}"
"""A sweep spec's `set:` that shortens paper_position.yaml to 2 s (tests/conftest.py's SHORT)."""


def write_spec(folder: Path, body: str, fixed: str = FIXED) -> Path:
    """A sweep spec over paper_position.yaml: `body` (its axes) and `fixed` as its `set:`."""
    path = folder / "spec.yaml"
    path.write_text(f"scenario: {BASE}\nset: {fixed}\n{body}", encoding="utf-8")
    return path


@pytest.mark.slow
def test_sweep_axis_values_of_the_wrong_type_are_refused_before_running(tmp_path):
    spec = write_spec(tmp_path, "grid:\n  plant.friction.coulomb: [25.0, true]\n"
                                "  controller.gains.kd: [500.0, -1.0]\n")
    proc = run_cli("sweep", str(spec), "--out", str(tmp_path / "out"))
    refused(proc, str(spec),
            "field 'grid.plant.friction.coulomb': got True; a number (a boolean is not a number)")
    assert not (tmp_path / "out").exists()
    with pytest.raises(ScenarioError) as info:  # --dry-run's path alike
        prepare_job(load_sweep(spec))
    assert [(p.file, p.field, p.value) for p in info.value.problems] == [
        (str(spec), "grid.plant.friction.coulomb", True)]


@pytest.mark.parametrize(("body", "fixed", "field", "value"), [
    ("grid: {plant.joint_limits: [false, off]}", "{}", "grid.plant.joint_limits", "off"),
    ("grid: {sensing.delay: {start: 0, stop: 4, num: 5}}", "{}", "grid.sensing.delay", 0.0),  # floats
    ("grid: {description: [a, 3]}", "{}", "grid.description", 3),
    ("grid: {plant.friction.coulomb: [[1.0, '2']]}", "{}", "grid.plant.friction.coulomb.1", "2"),
    ("random: {seed: 1, n: 2, uniform: {sensing.seed: [0, 5]}}", "{}", "random.uniform.sensing.seed", 0.0),
    ("grid: {controller.gains.kd: [500.0]}", "{duration: true}", "set.duration", True),
])
def test_each_kind_of_axis_and_set_value_of_the_wrong_type_is_the_specs(tmp_path, body, fixed, field, value):
    spec = write_spec(tmp_path, body + "\n", fixed)
    with pytest.raises(ScenarioError) as info:
        prepare_job(load_sweep(spec))
    (problem,) = info.value.problems
    assert (problem.file, problem.field, problem.value) == (str(spec), field, value), problem


@pytest.mark.slow
def test_an_axis_that_leads_nowhere_in_the_base_is_refused_before_running(tmp_path):
    """`--set disturbances=[]` leaves no `disturbances.0` for the axis to set: every point would be
    an error row of a sweep that exits 0."""
    spec = write_spec(tmp_path, "grid: {disturbances.0.value: [80.0, 98.0]}\n", "{duration: 2.0}")
    proc = run_cli("sweep", str(spec), "--set", "disturbances=[]", "--out", str(tmp_path / "out"))
    line = refused(proc, str(spec), "field 'grid.disturbances.0.value'")
    assert line.endswith(f"a place in the base scenario ({BASE} with the spec's set and any --set): "
                         "at 'disturbances.0', no index: the list is empty"), line
    assert not (tmp_path / "out").exists()
    # an axis inside a place another axis makes is the points' to judge: the base has one disturbance
    push = "{kind: joint_force, joint: slider, value: 50.0, start: 0.5, end: 1.5}"
    axes = f"grid:\n  disturbances: [[{push}, {push}]]\n  disturbances.1.value: [80.0, 98.0]\n"
    assert prepare_job(load_sweep(write_spec(tmp_path, axes))).compensators == ("none", "daw")


@pytest.mark.parametrize(("fixed", "body", "field", "why"), [
    (FIXED, "random: {seed: 1, n: 2, uniform: {disturbances.3.value: [80.0, 98.0]}}",
     "random.uniform.disturbances.3.value", "at 'disturbances.3', an index from 0 to 0"),
    ("{duration: 2.0, disturbances: []}", "grid: {disturbances.0.value: [80.0]}",
     "grid.disturbances.0.value", "at 'disturbances.0', no index: the list is empty"),
    (FIXED, "grid: {duration.seconds: [2.0]}",
     "grid.duration.seconds", "at 'duration', a mapping or list to set 'seconds' in"),
])
def test_an_axis_path_missing_from_the_base_is_the_specs_problem(tmp_path, fixed, body, field, why):
    spec = write_spec(tmp_path, body + "\n", fixed)
    with pytest.raises(ScenarioError) as info:
        prepare_job(load_sweep(spec))
    (problem,) = info.value.problems
    assert (problem.file, problem.field) == (str(spec), field), problem
    assert problem.allowed.startswith("a place in the base scenario"), problem
    assert problem.allowed.endswith(why), problem


def test_a_wrong_value_of_the_right_type_stays_a_points_error_row(tmp_path):
    spec = load_sweep(write_spec(tmp_path, "grid: {controller.gains.kd: [500.0, -1.0]}\n"))
    assert prepare_job(spec).compensators == ("none", "daw")


def test_every_shipped_yaml_loads_and_validates():
    """Every YAML file of the checkout reads with the loader; the scenarios validate, the sweep
    specs load and prepare (their axis values have their fields' types)."""
    files = sorted(p for folder in ("scenarios", "examples") for pattern in ("*.yaml", "*.yml")
                   for p in (ROOT / folder).rglob(pattern))
    assert len(files) > 20
    for path in files:
        assert read_yaml(path) is not None, path
    for path in sorted(SCENARIOS.glob("*.yaml")):
        load_scenario(path)
    specs = sorted((SCENARIOS / "sweeps").glob("*.yaml"))
    assert specs
    for path in specs:
        prepare_job(load_sweep(path))


# ---------------------------------------------------------------------------------------------
# 11. Loader left-overs: names, indices, merge keys


@pytest.mark.slow
def test_a_name_that_leaves_runs_is_refused_and_nothing_is_written(tmp_path):
    """runs/.. is the working folder itself: the run would have written its files there."""
    proc = run_cli("run", str(BASE), "--set", "name=..", cwd=tmp_path)
    refused(proc, "field 'name': got '..'", "letters, digits, _, - and . (not first)")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("name", "accepted"), [
    ("a/b", False), (".", False), (".hidden", False), ("a\\b", False), ("", False), ("../x", False),
    ("a b", False),
    ("paper_position", True), ("run-2", True), ("v1.2", True), ("A_b.c-d", True), ("a..b", True),
])
def test_names_are_one_plain_folder(name, accepted):
    settings = [f"name={yaml_value(name)}"]
    if accepted:
        assert validate_scenario(paper(), file=str(BASE), overrides=settings).name == name
    else:
        with pytest.raises(ScenarioError, match="field 'name'.*letters, digits"):
            validate_scenario(paper(), file=str(BASE), overrides=settings)


def test_a_sweep_name_is_one_folder_too(tmp_path):
    spec = write_spec(tmp_path, "name: ..\ngrid: {controller.gains.kd: [500.0]}\n")
    with pytest.raises(ScenarioError, match="field 'name': got '..'; letters"):
        load_sweep(spec)
    dotted = tmp_path / "..yaml"  # a stem of '.': the label falls back
    dotted.write_text(spec.read_text().replace("name: ..\n", ""), encoding="utf-8")
    assert load_sweep(dotted).label == "sweep"


@CHEAP
@given(st.sampled_from(["-1", "+0", "0_0", " 0", "0 ", "-0", "1", "9", "", "x", "\u0661", "0x0"]))
def test_set_indices_are_plain_digits_in_range(index):
    """The one disturbance is at 0; anything but that position is refused, as the message says."""
    with pytest.raises(ScenarioError) as info:
        validate_scenario(paper(), file=str(BASE), overrides=[f"disturbances.{index}.value=5.0"])
    (problem,) = info.value.problems
    assert (problem.field, problem.value, problem.allowed) == (
        f"disturbances.{index}", index, "an index from 0 to 0")


@pytest.mark.slow
def test_merge_keys_are_refused_with_their_place(tmp_path):
    path = tmp_path / "merge.yaml"
    text = BASE.read_text(encoding="utf-8").replace(
        "plant:\n", "defaults: &d {timestep: 0.001}\nplant:\n  <<: *d\n", 1)
    path.write_text(text, encoding="utf-8")
    proc = run_cli("run", str(path), "--out", str(tmp_path / "out"))
    line = refused(proc, str(path), "merge keys (<<) are not supported: write the keys out")
    assert "line 12, column 3" in line, line
    assert parse_yaml("'<<': 1") == {"<<": 1}  # a quoted << is an ordinary key


def test_numpy_values_and_tuples_from_python_are_numbers_and_lists():
    """A document built in Python may hold numpy scalars and arrays, and tuples: they are the
    numbers, booleans and lists they hold; their type still counts (np.bool_ is no number)."""
    doc = paper()
    doc["duration"] = np.int64(5)
    doc["robot"]["effort_limit"] = np.array([80.0])
    doc["disturbances"][0]["value"] = np.float32(90.0)
    doc["compensators"] = ("none", "daw")
    scenario = validate_scenario(doc, file=str(BASE))
    assert scenario.duration == 5.0 and scenario.disturbances[0].value == 90.0
    assert [c.name for c in scenario.compensators] == ["none", "daw"]
    doc["duration"] = np.bool_(True)
    refused = r"field 'duration': got True; a number \(a boolean is not a number\)"
    with pytest.raises(ScenarioError, match=refused):
        validate_scenario(doc, file=str(BASE))
