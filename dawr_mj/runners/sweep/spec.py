"""Sweep specs: the YAML schema, its validation and the deterministic list of points.

A sweep is a base scenario and axes over dotted scenario keys (the keys `--set` takes):

    scenario: ../paper_position.yaml        # relative to the spec file
    set: {duration: 6.0}                    # fixed overrides for every point
    compensators: [none, daw]               # replaces the scenario's list
    grid:                                   # cartesian product, first key slowest
      plant.friction.coulomb: {start: 12.5, stop: 37.5, num: 11}
      disturbances.0.value: [80.0, 98.0]
    random:                                 # n uniform samples, crossed with the grid
      seed: 7
      n: 16
      uniform: {plant.friction.viscous: [24.27, 72.81]}
    plot: {x: plant.friction.coulomb, metrics: [overshoot, J], relative_to: 25.0}

A point is the base scenario plus one value per axis. Its id is a stable hash of those values
(not of its position in the list), so a spec that gains values keeps the ids, and the results, of
the points it had.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    StrictInt,
    Tag,
    field_validator,
    model_validator,
)

from dawr_mj.analysis.metrics import METRICS
from dawr_mj.errors import Problem, ScenarioError, did_you_mean, did_you_mean_file
from dawr_mj.spec.documents import apply_overrides, dump_yaml, read_yaml
from dawr_mj.spec.fields import RunName, is_folder_name
from dawr_mj.spec.loading import validate_document, validate_scenario
from dawr_mj.spec.messages import field_models, wrong_type_problems
from dawr_mj.spec.schema import Scenario

MAX_POINTS = 100_000
DottedKey = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z0-9_]+)*$")]
Finite = Annotated[float, Field(allow_inf_nan=False)]


class _Strict(BaseModel):
    """As the scenario's models: unknown keys refused, every value of its field's type."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Linspace(_Strict):
    """`num` evenly spaced values from `start` to `stop`, both included (numpy's linspace)."""

    start: Finite
    stop: Finite
    num: Annotated[StrictInt, Field(ge=1, le=MAX_POINTS)]

    @model_validator(mode="after")
    def _distinct(self) -> Linspace:
        if self.num > 1 and self.start == self.stop:
            raise ValueError(f"start and stop are both {self.start}: {self.num} equal values")
        return self

    def values(self) -> list[float]:
        return [float(v) for v in np.linspace(self.start, self.stop, self.num)]


class RandomSpec(_Strict):
    """`n` samples, each key drawn uniformly from its [low, high), from one seeded generator."""

    seed: Annotated[StrictInt, Field(ge=0)]
    n: Annotated[StrictInt, Field(ge=1, le=MAX_POINTS)]
    uniform: Annotated[dict[DottedKey, Annotated[list[Finite], Field(min_length=2, max_length=2)]],
                       Field(min_length=1)]

    @field_validator("uniform")
    @classmethod
    def _ordered(cls, v: dict[str, list[float]]) -> dict[str, list[float]]:
        for key, (low, high) in v.items():
            if not low < high:
                raise ValueError(f"'{key}': the range [{low}, {high}] needs low < high")
        return v

    def samples(self) -> list[dict[str, float]]:
        """(n,) dicts in draw order; numpy's PCG64 `random` stream is stable across versions."""
        keys = list(self.uniform)
        unit = np.random.Generator(np.random.PCG64(self.seed)).random((self.n, len(keys)))
        low = np.array([self.uniform[k][0] for k in keys])
        high = np.array([self.uniform[k][1] for k in keys])
        draws = low + (high - low) * unit
        return [{k: float(row[i]) for i, k in enumerate(keys)} for row in draws]


class PlotSpec(_Strict):
    """The summary figure: `metrics` against the axis `x`, one line per compensator."""

    x: DottedKey
    metrics: Annotated[list[str], Field(min_length=1)] = ["overshoot", "J"]
    relative_to: Annotated[float, Field(allow_inf_nan=False)] | None = None
    """If set, x is drawn as the mismatch 100 (x / relative_to - 1) [%]."""
    x_label: str | None = None
    x_scale: Literal["linear", "log"] = "linear"
    """`log` for an axis whose values span decades (they must then be positive)."""
    y_scale: Literal["linear", "log"] = "linear"
    """`log` draws every metric on a logarithmic axis (J always is): laws that differ by decades
    stay apart."""

    @field_validator("relative_to")
    @classmethod
    def _nonzero(cls, v: float | None) -> float | None:
        if v == 0:
            raise ValueError("a mismatch is relative to a nonzero value")
        return v

    @field_validator("metrics")
    @classmethod
    def _known(cls, v: list[str]) -> list[str]:
        for name in v:
            if name.split(".", 1)[0] not in METRICS:
                raise ValueError(f"unknown metric '{name}'; allowed: {', '.join(METRICS)} "
                                 "(or METRIC.OUTPUT for one output)")
        return v


MAX_FACETS = 6
"""A map shows at most this many facet values (columns of panels); more need `facet_values`."""


class MapSpec(_Strict):
    """A map of one law's metrics over two axes (`dawr_mj.runners.sweep.maps`): `x` across, `y` up, a
    column of panels per value of `facet` (a third axis), a row per metric, and the points where
    condition (11) holds marked.

    A metric is `METRIC` (or `METRIC.OUTPUT`), the `compensator`'s value, or `METRIC/LAW`, its
    ratio to law LAW's at the same point (e.g. `overshoot/none`).
    """

    kind: Literal["map"]
    x: DottedKey
    y: DottedKey
    facet: DottedKey | None = None
    facet_values: Annotated[list[Finite], Field(min_length=1)] | None = None
    """The facet's values shown; default every value (at most `MAX_FACETS`)."""
    compensator: str = "daw"
    metrics: Annotated[list[str], Field(min_length=1)] = ["overshoot/none", "tracking_deviation"]
    x_label: str | None = None
    y_label: str | None = None
    facet_label: str | None = None

    @field_validator("metrics")
    @classmethod
    def _known(cls, v: list[str]) -> list[str]:
        for name in v:
            metric = name.split("/", 1)[0].split(".", 1)[0]
            if metric not in METRICS or name.count("/") > 1:
                raise ValueError(f"unknown metric '{name}'; allowed: METRIC, METRIC.OUTPUT or METRIC/LAW "
                                 f"with METRIC one of {', '.join(METRICS)}")
        return v

    @property
    def ratio_laws(self) -> list[str]:
        """The laws named after a '/' (the denominators)."""
        return [name.split("/", 1)[1] for name in self.metrics if "/" in name]


def _plot_kind(value: Any) -> str:
    return "map" if isinstance(value, dict) and value.get("kind") == "map" else "lines"


AnyPlot = Annotated[
    Annotated[PlotSpec, Tag("lines")] | Annotated[MapSpec, Tag("map")],
    Discriminator(_plot_kind),
]


# The tags make pydantic try only the member that fits (a mapping is a linspace), so an error
# says what is wrong with that member instead of listing why each member failed.
GridValues = Annotated[
    Annotated[list[Any], Tag("values"), Field(min_length=1)] | Annotated[Linspace, Tag("linspace")],
    Discriminator(lambda v: "linspace" if isinstance(v, dict) else "values"),
]
_TAG_PARTS = re.compile(r"\.(values|linspace)(?=\.|$)|(?<=^plot)\.(lines|map)(?=\.|$)")


class SweepSpec(_Strict):
    """A validated sweep file; `source` is set by the loader."""

    name: RunName | None = None
    description: str = ""
    scenario: Annotated[str, Field(min_length=1)]
    """The base scenario, relative to the spec file."""
    set: dict[DottedKey, Any] = {}
    compensators: Annotated[list[Any], Field(min_length=1)] | None = None
    """Replaces the scenario's list; its entries are checked by the scenario's own schema."""
    grid: dict[DottedKey, GridValues] = {}
    random: RandomSpec | None = None
    plot: AnyPlot | None = None

    source: str = ""

    @field_validator("grid")
    @classmethod
    def _distinct_values(cls, v: dict[str, Any]) -> dict[str, Any]:
        for key, values in v.items():
            if isinstance(values, list):
                encoded = [canonical_json(x) for x in values]
                if len(set(encoded)) != len(encoded):
                    raise ValueError(f"'{key}': each value may be listed once")
        return v

    @property
    def axis_keys(self) -> list[str]:
        """Grid keys then random keys, in the file's order: the table's axis columns."""
        return [*self.grid, *(self.random.uniform if self.random else {})]

    @property
    def label(self) -> str:
        """The name, else the spec file's stem if it is a plain folder name (`..yaml`'s is '.'),
        else 'sweep': the default output folder is runs/LABEL."""
        stem = Path(self.source).stem
        return self.name or (stem if is_folder_name(stem) else "sweep")

    @property
    def scenario_path(self) -> Path:
        """The base scenario's path, `..` folded away: it names the file in every point's error."""
        path = (Path(self.source).parent / self.scenario) if self.source else Path(self.scenario)
        return Path(os.path.normpath(path))

    def grid_values(self) -> dict[str, list[Any]]:
        """Each grid key's values in the order the spec lists them (a linspace's from start)."""
        return {key: values.values() if isinstance(values, Linspace) else list(values)
                for key, values in self.grid.items()}

    def points(self) -> list[Point]:
        """Every point in a fixed order: the grid's product (first key slowest) x the samples."""
        grid_axes = [[(key, value) for value in values] for key, values in self.grid_values().items()]
        samples = self.random.samples() if self.random else [{}]
        points = [
            Point.of([*combo, *sample.items()])
            for combo in itertools.product(*grid_axes)
            for sample in samples
        ]
        if len({p.id for p in points}) != len(points):
            raise ScenarioError([Problem(self.source, "grid", len(points), "points with distinct values")])
        return points

    def table_order(self) -> list[int]:
        """Indices into `points()` in the order the results table lists them: by each grid axis in
        turn (first key slowest), then by random sample in draw order (not by the drawn values).
        Within a grid axis numbers ascend (NaN last) and booleans go False first; any other values
        (strings, lists, null, a mix) keep the order the spec lists them in, as do equal numbers
        (0.0 and -0.0, 1 and 1.0)."""
        ranks = []
        for values in self.grid_values().values():
            rank = [0] * len(values)
            for position, index in enumerate(_value_order(values)):
                rank[index] = position
            ranks.append(rank)
        sizes = [len(rank) for rank in ranks]
        samples = self.random.n if self.random else 1

        def key(i: int) -> tuple[int, ...]:
            listed = np.unravel_index(i // samples, sizes) if sizes else ()
            return (*(rank[j] for rank, j in zip(ranks, listed, strict=True)), i % samples)

        return sorted(range(self.count()), key=key)

    def count(self) -> int:
        sizes = [v.num if isinstance(v, Linspace) else len(v) for v in self.grid.values()]
        return math.prod(sizes) * (self.random.n if self.random else 1)


@dataclass(frozen=True)
class Point:
    """One point of a sweep: `overrides` are (dotted key, value) in axis order; `id` their hash."""

    id: str
    overrides: tuple[tuple[str, Any], ...]

    @classmethod
    def of(cls, overrides: list[tuple[str, Any]]) -> Point:
        return cls(point_id(overrides), tuple(overrides))

    def set_lines(self) -> list[str]:
        """The overrides in `--set` form, values written as YAML so they read back exactly."""
        return [f"{key}={yaml_value(value)}" for key, value in self.overrides]


def canonical_json(value: Any) -> str:
    """One text per value: sorted keys, no spaces; YAML's dates and the like as their str()."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True, default=str)


def point_id(overrides: list[tuple[str, Any]]) -> str:
    """16 hex digits of SHA-256 over the sorted overrides: independent of order and position."""
    text = canonical_json(sorted([key, value] for key, value in overrides))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def yaml_value(value: Any) -> str:
    """One-line YAML for a value; floats keep every digit (repr), NaN is `.nan`."""
    text = dump_yaml(value, default_flow_style=True, width=math.inf).strip()
    return text.removesuffix("...").strip()


# --------------------------------------------------------------------------------------------
# Loading


@dataclass(frozen=True)
class SweepJob:
    """What a worker needs to run points: the base document with `set` applied, and its file."""

    base_doc: dict
    base_file: str
    compensators: tuple[str, ...]
    output_names: tuple[str, ...]
    batch_points: int | None = None
    """At most this many points per batched simulation (`sweep.run_points`); None: a chunk's.
    How points are grouped changes no number, so it is not in the fingerprint."""

    def scenario(self, point: Point) -> Scenario:
        """Validate base + the point's overrides; a bad point raises `ScenarioError`."""
        doc = copy.deepcopy(self.base_doc)
        return validate_scenario(doc, file=self.base_file, overrides=point.set_lines())

    def fingerprint(self, axis_keys: list[str]) -> str:
        """Hash of everything except the axis values: a resumed sweep must match it. The metric
        names and the point columns are in it: a table with other columns cannot be continued."""
        point_columns = ["condition_11"]  # sweep_table's column beside the metrics
        text = canonical_json([self.base_doc, list(self.compensators), axis_keys, list(METRICS),
                               point_columns])
        return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec; problems name the file, the field, the value, the fix."""
    file = str(path)
    doc = read_yaml(path, what="sweep spec file")
    spec = validate_document(SweepSpec, doc, file=file, what="sweep", tidy=_untagged)
    problems = _missing_scenario(spec) + _consistency(spec, file)
    if problems:
        raise ScenarioError(problems)
    return spec


def _missing_scenario(spec: SweepSpec) -> list[Problem]:
    """The base scenario must exist; a typo in its name is the spec's `scenario` field's problem."""
    path = spec.scenario_path
    if path.exists():
        return []  # a folder or a device: `read_yaml` names the file and says what it is
    hint = did_you_mean_file(path, written=spec.scenario)
    return [Problem(spec.source, "scenario", spec.scenario, f"no such scenario file: {path}{hint}")]


def _numeric(values: list[Any] | Linspace) -> bool:
    if isinstance(values, Linspace):
        return True
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _value_order(values: list[Any]) -> list[int]:
    """Listed indices in table order: numbers ascending with NaN last, booleans False first,
    anything else as listed; ties keep the listed order."""
    listed = range(len(values))
    if all(isinstance(v, bool) for v in values):
        return sorted(listed, key=lambda i: (values[i], i))
    if _numeric(values):
        # NaN (v != v) compares with nothing: it is keyed apart, after every number
        return sorted(listed, key=lambda i: (True, 0, i) if values[i] != values[i] else (False, values[i], i))
    return list(listed)


def _untagged(problem: Problem) -> Problem:
    """Drop the union tags from the field path; name a linspace's fields for a typo inside it."""
    field = _TAG_PARTS.sub("", problem.field)
    allowed = problem.allowed
    if ".linspace." in problem.field and allowed.startswith("unknown field"):
        allowed = "unknown field; a linspace has start, stop, num (or give a list of values)"
    elif problem.field.endswith(".values") and allowed == "a list":
        allowed = "a list of values, or a linspace {start, stop, num}"
    return Problem(problem.file, field, problem.value, allowed)


def _consistency(spec: SweepSpec, file: str) -> list[Problem]:
    """What no single field shows: axes exist, keys are scenario fields and appear once."""
    sections = {"set": list(spec.set), "grid": list(spec.grid),
                "random.uniform": list(spec.random.uniform) if spec.random else []}
    axes = spec.axis_keys
    if not axes:
        return [Problem(file, "grid", spec.grid, "at least one axis, under 'grid' or 'random.uniform'")]
    problems = []
    seen: dict[str, str] = {}
    for section, keys in sections.items():
        for key in keys:
            field = f"{section}.{key}"
            if key == "compensators" or key.startswith("compensators."):
                problems.append(Problem(file, field, key,
                                        "the spec's own 'compensators' field, not a key here"))
            elif key in seen:
                problems.append(Problem(file, field, key, f"each key once; it is also under '{seen[key]}'"))
            elif (problem := _unknown_key(file, field, key)) is not None:
                problems.append(problem)
            seen.setdefault(key, section)
    if isinstance(spec.plot, MapSpec):
        problems += _map_problems(spec, spec.plot, file)
    elif spec.plot is not None and spec.plot.x not in axes:
        problems.append(Problem(file, "plot.x", spec.plot.x, f"one of the axes: {', '.join(axes)}"))
    elif spec.plot is not None and not _numeric(spec.grid.get(spec.plot.x, [0.0])):
        problems.append(Problem(file, "plot.x", spec.plot.x, "an axis whose values are all numbers"))
    if spec.count() > MAX_POINTS:
        problems.append(Problem(file, "grid", spec.count(), f"at most {MAX_POINTS} points"))
    return problems


def _map_problems(spec: SweepSpec, plot: MapSpec, file: str) -> list[Problem]:
    """A map's axes are distinct numeric grid axes, its facet values on the grid, its laws the spec's."""
    problems = []
    grid = spec.grid_values()
    fields = {"x": plot.x, "y": plot.y, **({"facet": plot.facet} if plot.facet else {})}
    for name, key in fields.items():
        if key not in grid or not _numeric(grid[key]):
            problems.append(Problem(file, f"plot.{name}", key,
                                    f"one of the numeric grid axes: {', '.join(grid)}"))
    if len(set(fields.values())) < len(fields):
        problems.append(Problem(file, "plot", dict(fields), "x, y and facet: three different axes"))
    if plot.facet in grid:
        values = grid[plot.facet]
        chosen = plot.facet_values or values
        missing = [v for v in chosen if not any(math.isclose(v, w, rel_tol=1e-9) for w in values)]
        if missing:
            problems.append(Problem(file, "plot.facet_values", missing, f"values of {plot.facet}: {values}"))
        elif len(chosen) > MAX_FACETS:
            problems.append(Problem(file, "plot.facet_values", plot.facet_values,
                                    f"at most {MAX_FACETS} values of {plot.facet} (it has {len(values)}): "
                                    "list them"))
    elif plot.facet_values is not None:
        problems.append(Problem(file, "plot.facet_values", plot.facet_values,
                                "a facet axis to take them from"))
    if spec.compensators is not None:
        names = [c if isinstance(c, str) else (c.get("name") if isinstance(c, dict) else None)
                 for c in spec.compensators]
        laws = [("compensator", plot.compensator), *(("metrics", law) for law in plot.ratio_laws)]
        for field, law in laws:
            if law not in names:
                problems.append(Problem(file, f"plot.{field}", law,
                                        f"one of the spec's compensators: {names}"))
    return problems


def prepare_job(spec: SweepSpec, overrides: Sequence[str] = ()) -> SweepJob:
    """Validate the base scenario and find its outputs (one build, no run).

    The base is the spec's scenario with its `set` and `compensators` applied, then `overrides`
    (`--set key.path=value` lines, parsed as `dawr-mj run --set` parses them); a point's axis
    values come last, so an override of an axis (or of a field inside one) is refused.
    """
    from dawr_mj.builders.experiment import build

    shadowed = [p for item in overrides if (p := _shadowed(spec, item)) is not None]
    if shadowed:
        raise ScenarioError(shadowed)
    base_file = str(spec.scenario_path)
    doc = read_yaml(base_file)
    if not isinstance(doc, dict):
        raise ScenarioError([Problem(base_file, "", type(doc).__name__, "a mapping of scenario fields")])
    doc = apply_overrides(doc, [f"{k}={yaml_value(v)}" for k, v in spec.set.items()], file=base_file)
    if spec.compensators is not None:
        doc["compensators"] = list(spec.compensators)
    doc = apply_overrides(doc, list(overrides), file=base_file)
    try:
        experiment = build(validate_scenario(copy.deepcopy(doc), file=base_file))
    except ScenarioError as exc:
        raise ScenarioError([_blame_spec(p, spec) for p in exc.problems]) from None
    wrong = _axis_type_problems(spec, doc, base_file)
    if wrong:
        raise ScenarioError(wrong)
    return SweepJob(
        base_doc=doc,
        base_file=base_file,
        compensators=compensator_labels(experiment.scenario),
        output_names=tuple(experiment.output.names),
    )


def _axis_type_problems(spec: SweepSpec, base_doc: dict, base_file: str) -> list[Problem]:
    """Axis values of the wrong type for their field (a `true` for a number), found before any
    point runs: a typo in the spec, not a result. A wrong value of the right type (a negative
    gain) stays the error row of its point. Each listed value is tried on the base alone; a
    linspace's or a random axis's values are all floats, so one of them stands for the rest.

    An axis that leads nowhere in the base (`disturbances.0.value` once `--set disturbances=[]`
    emptied the list) would make every point an error row: it is refused too, unless another
    axis above it (`disturbances`) makes the place."""
    axes = {**spec.grid_values(), **{key: [float(low)] for key, (low, _) in
                                      (spec.random.uniform.items() if spec.random else [])}}
    sections = {key: "grid" if key in spec.grid else "random.uniform" for key in axes}
    problems = []
    for key, values in axes.items():
        tried = values[:1] if isinstance(spec.grid.get(key), Linspace) else values
        for value in tried:
            try:
                doc = apply_overrides(copy.deepcopy(base_doc), [f"{key}={yaml_value(value)}"], file=base_file)
            except ScenarioError as exc:
                if not any(key.startswith(f"{other}.") for other in axes):  # else the points' to judge
                    problems += [_nowhere(spec, f"{sections[key]}.{key}", p) for p in exc.problems]
                break
            problems += [Problem(spec.source, f"{sections[key]}.{p.field}", p.value, p.allowed)
                         for p in wrong_type_problems(doc, file=base_file, under=key)]
    return problems


def _nowhere(spec: SweepSpec, field: str, problem: Problem) -> Problem:
    """An axis whose path is not in the base scenario: `problem` says where it stops."""
    return Problem(spec.source, field, problem.value,
                   f"a place in the base scenario ({problem.file} with the spec's set and any --set): "
                   f"at '{problem.field}', {problem.allowed}")


def _shadowed(spec: SweepSpec, item: str) -> Problem | None:
    """A Problem if the `--set` line sets an axis, or a field inside one: every point replaces it."""
    key = item.partition("=")[0]
    for axis in spec.axis_keys:
        if key == axis or key.startswith(f"{axis}."):
            section = "grid" if axis in spec.grid else "random.uniform"
            return Problem(spec.source, "--set", item,
                           f"a key that is not an axis: every point sets '{axis}' (under '{section}'), "
                           "which would replace it; drop the --set or the axis")
    return None


def compensator_labels(scenario: Scenario) -> tuple[str, ...]:
    """The scenario's compensators by name, as its traces are labelled."""
    # the list holds names, or specs that carry their name (laws with parameters)
    names = getattr(scenario, "compensator_names", None)
    return tuple(names if names is not None else scenario.compensators)


def _blame_spec(problem: Problem, spec: SweepSpec) -> Problem:
    """A problem in what the spec put into the scenario (its compensators, a `set:` value) belongs
    to the spec."""
    if spec.compensators is not None and problem.field.split(".")[0] == "compensators":
        return Problem(spec.source, problem.field, problem.value, problem.allowed)
    for key in spec.set:
        if problem.field == key or problem.field.startswith(key + "."):
            return Problem(spec.source, f"set.{problem.field}", problem.value, problem.allowed)
    return problem


def _unknown_key(file: str, field: str, key: str) -> Problem | None:
    """A Problem if the dotted key names no scenario field (typos are caught before any run).

    Through a union (a reference or disturbance of any kind) a key is known if any member has it.
    """
    models: list[Any] = [Scenario]
    mapping_levels = 0
    for depth, part in enumerate(key.split(".")):
        if mapping_levels:  # a key of a mapping field (e.g. the `daw` of expect.daw): any key
            mapping_levels -= 1
            continue
        if part.isdigit():
            continue
        fields = {k: v for m in models for k, v in m.model_fields.items() if k != "source"}
        if part not in fields:
            hint = did_you_mean(part, fields)
            where = ".".join(key.split(".")[:depth]) or "the scenario"
            return Problem(file, field, part, f"no field '{part}' in {where}{hint}; allowed: "
                                              f"{', '.join(sorted(fields))}")
        models, mapping_levels = field_models(fields[part].annotation)
        if not models:  # a leaf (number, string, list of numbers): nothing more to check
            return None
    return None

