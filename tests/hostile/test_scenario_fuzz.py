"""Property: whatever a scenario file holds, loading, validating and building it either succeed or
raise the project's own errors (ScenarioError, or another DawrError), never anything else.

The shipped scenarios are mutated at random paths (keys deleted, types changed, unknown keys
inserted, NaN, negative, huge and tiny numbers put in); random documents, random `--set` overrides
and random text and bytes go to the loader. Examples are derandomized so CI sees the same ones.
"""

import copy
import dataclasses
import math
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate
from dawr_mj.errors import DawrError, ScenarioError
from dawr_mj.spec.laws import SPEC_MODELS
from dawr_mj.spec.loading import load_scenario, validate_scenario
from dawr_mj.spec.schema import Scenario
from dawr_mj.spec.signals import KIND_MODELS
from tests.conftest import SCENARIOS

SHIPPED = {path: yaml.safe_load(path.read_text()) for path in sorted(SCENARIOS.glob("*.yaml"))}
FIELD_NAMES = sorted({
    name for model in (Scenario, *KIND_MODELS.values(), *SPEC_MODELS.values())
    for name in model.model_fields
} | {"timestep", "gains", "kp", "kd", "ki", "wn", "level", "law", "wall", "urdf", "joint", "moves"}
  # names pydantic gives union members in error locations: a key may be called so too
  | {"str", "float", "int", "bool", "list[float]", "function-after", "tagged-union"})

FUZZ = settings(
    max_examples=200, derandomize=True, deadline=None, database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

EVIL_NUMBERS = [math.nan, math.inf, -math.inf, -1.0, 0.0, -1e300, 1e300, 1e-300, 10**400, -(10**400), 1e-9]
EVIL_OTHERS = ["", "x", None, True, [], {}, [1.0, 2.0, 3.0], {"a": 1}, "slider", "panda"]
evil = (
    st.sampled_from(EVIL_NUMBERS + EVIL_OTHERS)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.integers()
    | st.text(max_size=8)
).map(copy.deepcopy)  # a mutation may edit the value in place: never the strategy's own copy


def paths(node, prefix=()):
    """Every path into a document: (key or index, ...) down to each value, the root included."""
    yield prefix
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, child in items:
        yield from paths(child, (*prefix, key))


def at(doc, path):
    for part in path:
        doc = doc[part]
    return doc


@st.composite
def mutated(draw):
    """(file, document): a shipped scenario with one to three random mutations."""
    file, original = draw(st.sampled_from(list(SHIPPED.items())))
    doc = copy.deepcopy(original)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(list(paths(doc))))
        node = at(doc, path)
        op = draw(st.sampled_from(["replace", "delete", "insert", "wrap", "stringify"]))
        if op == "insert" and isinstance(node, dict):
            node[draw(st.sampled_from(FIELD_NAMES) | st.text(max_size=6))] = draw(evil)
        elif not path:
            continue
        elif op == "delete":
            parent = at(doc, path[:-1])
            del parent[path[-1]]
        else:
            new = [node] if op == "wrap" else str(node) if op == "stringify" else draw(evil)
            at(doc, path[:-1])[path[-1]] = new
    return str(file), doc


def only_our_errors(action) -> None:
    try:
        action()
    except DawrError:
        pass


@FUZZ
@given(mutated())
def test_mutated_scenarios_validate_or_raise_scenario_errors(case):
    file, doc = case
    try:
        validate_scenario(doc, file=file)
    except ScenarioError as exc:
        assert exc.problems and all(p.file == file for p in exc.problems)


@settings(FUZZ, max_examples=120)
@given(mutated())
def test_mutated_scenarios_build_and_step_or_raise_our_errors(case):
    """What validates also builds (or is refused by build) and runs a few steps: a row that blows
    up is marked diverged, nothing raises."""
    file, doc = case

    def run():
        experiment = build(validate_scenario(doc, file=file))
        # a few steps say whether the loop copes with the values; the full run is not the point
        short = dataclasses.replace(experiment, steps=min(experiment.steps, 12))
        simulate(short)

    only_our_errors(run)


keys = st.sampled_from(FIELD_NAMES) | st.text(max_size=6) | st.integers(-2, 5)
scalars = st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=12)
documents = st.recursive(
    scalars,
    lambda children: st.lists(children, max_size=4) | st.dictionaries(keys, children, max_size=5),
    max_leaves=40,
)


@pytest.mark.slow
@FUZZ
@given(st.dictionaries(st.sampled_from(FIELD_NAMES), documents, max_size=8) | documents)
def test_random_documents_raise_scenario_errors(doc):
    only_our_errors(lambda: validate_scenario(doc, file="random.yaml"))


NASTY_VALUES = [
    "[", "{a: [", ".nan", "-1", "!!python/name:os.system", "&a [*a]", "off", "!!bool yes", "{<<: {a: 1}}",
    "9" * 5000, "[&a [x, x, x, x], " + ", ".join(f"&b{i} [{', '.join([f'*b{i - 1}' if i else '*a'] * 4)}]"
                                                 for i in range(14)) + "]",  # 4^15 x's from 56 aliases
]


@settings(FUZZ, max_examples=150)
@given(st.lists(st.tuples(
    st.lists(keys.map(str) | st.sampled_from(["0", "-1", "9", ""]), min_size=1, max_size=4),
    st.text(max_size=12) | st.sampled_from(NASTY_VALUES),
), min_size=1, max_size=3))
def test_random_set_overrides_raise_scenario_errors(overrides):
    file, doc = next(iter(SHIPPED.items()))
    items = [".".join(key) + "=" + value for key, value in overrides]
    only_our_errors(lambda: validate_scenario(copy.deepcopy(doc), file=str(file), overrides=items))


YAML_ALPHABET = "[]{}:,-&*!|>'\"#%? \n\tabkmnp01.e+"


@FUZZ
@given(st.text(alphabet=YAML_ALPHABET, max_size=80) | st.text(max_size=80) | st.binary(max_size=80))
def test_random_files_raise_scenario_errors(content):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "random.yaml"
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
        only_our_errors(lambda: load_scenario(path))
