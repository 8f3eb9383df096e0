"""The `expect:` blocks of scenarios: bounds on the metrics, evaluated after a run.

A scenario's `expect:` maps compensator -> metric -> bound (schema: `scenario.Bound`):

    expect:
      none: {overshoot: {min: 0.2}}                          # the experiment does wind up
      daw:
        overshoot: {max: 0.04, relative_to: none, max_ratio: 0.2}
        J: {relative_to: none, max_ratio: 1.0e-12}           # Theorem 1
      clamp:
        overshoot: {max: 0.1, joints: {elbow: {max: 0.05}}}  # all outputs, and one of them

Each key of a bound is one `Check`: `max`/`min` bound the metric, `max_ratio`/`min_ratio` bound
metric / (the same metric of `relative_to`), output by output. Without `joints` a bound holds for
every output and the check reports the worst one; under `joints` for the named output only.
A `settling_time` of "never" counts as +infinity (shown "inf"). A check on a run that diverged fails,
and so does one on a metric that is undefined (a metric against the twin when the twin diverged),
saying why.

With the rows' sensitivity measured (`dawr_mj.analysis.sensitivity`; `dawr-mj check` always measures
it), a check on a sensitive metric is refused: it fails (REFUSED), saying which metric moved, from
what to what and by how much, and what to gate instead, whatever the numbers. Sensitive means
that the metric, on an output the check reads (one for a `joints:` bound, all without), moves by
more than `SENSITIVE_CHANGE` (1 %) when the initial state moves by a hair: such a number changes
with a MuJoCo release, and a gate on it passes or fails by luck. Refused are

- a ratio bound whose row's metric, or whose `relative_to` row's metric, is sensitive: a ratio
  to a chaotic number is itself chaotic;
- a `max`/`min` bound on a sensitive metric, unless it clears both the run's value and the
  perturbed run's by a factor of `ROBUST_FACTOR` (1.5): a `min` at most the smaller value / 1.5,
  a `max` at least the larger x 1.5 (for negative values the other way round).
  `none: overshoot: {min: 100}` when none overshoots by 435 N in one run and 344 N in the other
  is a physical statement ("it winds up") that no release will break; `{min: 300}` is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dawr_mj.analysis.outcome import ScenarioOutcome
from dawr_mj.analysis.sensitivity import PERTURBATION_TEXT, SENSITIVE_CHANGE, Sensitivity
from dawr_mj.builders.experiment import build
from dawr_mj.errors import Problem, ScenarioError, did_you_mean, did_you_mean_file
from dawr_mj.sim.experiment import Experiment
from dawr_mj.spec.bounds import Bound, JointBound
from dawr_mj.spec.documents import read_yaml
from dawr_mj.spec.loading import load_scenario
from dawr_mj.spec.rules import TWIN_NAME, expectation_problems
from dawr_mj.spec.schema import Scenario

KINDS = ("max", "min", "max_ratio", "min_ratio")
ROBUST_FACTOR = 1.5
"""A `max`/`min` bound on a sensitive metric stands when it clears both the run's and the
perturbed run's value by this factor (`_clears`)."""
_SYMBOL = {"max": "<=", "min": ">=", "max_ratio": "<=", "min_ratio": ">="}


@dataclass(frozen=True)
class Check:
    """One bound of one metric of one compensator, evaluated.

    `output` is the output the check reports: the named one, or the worst of all. `measured` is
    what is compared with `bound`: the metric itself, or for ratio kinds value / reference_value.
    """

    scenario: str
    compensator: str
    metric: str
    kind: str
    bound: float
    output: str
    every_output: bool
    """True when the bound holds for all outputs and `output` is the worst one."""
    value: float
    relative_to: str | None
    reference_value: float | None
    measured: float
    passed: bool
    note: str = ""
    """Why a check failed regardless of the numbers (a diverged run)."""
    refused: str = ""
    """Why the check was refused (it reads a sensitive metric), which fails it: "" if it was not."""

    def bound_text(self) -> str:
        text = f"{_SYMBOL[self.kind]} {_fmt(self.bound)}"
        return f"{text} x {self.relative_to}" if self.relative_to else text

    def measured_text(self) -> str:
        if self.relative_to is None:
            return _fmt(self.value)
        return f"{_fmt(self.measured)} ({_fmt(self.value)} / {_fmt(self.reference_value)})"


def joint_problems(scenario: Scenario, output_names: list[str]) -> list[Problem]:
    """`joints:` keys that are not outputs of the built scenario (known only after `build`)."""
    problems = []
    for comp, metrics in scenario.expect.items():
        for metric, bound in metrics.items():
            for joint in bound.joints:
                if joint not in output_names:
                    problems.append(Problem(
                        scenario.source, f"expect.{comp}.{metric}.joints.{joint}", joint,
                        f"one of the scenario's outputs: {', '.join(output_names)}"
                        + did_you_mean(joint, output_names),
                    ))
    return problems


@dataclass(frozen=True)
class Measured:
    """What expectations are judged on: metrics per compensator (each an (m,) array, as
    `ScenarioOutcome.metrics`, the twin under 'unsaturated'), the output names, and why a
    compensator's run is unusable ("" when it finished), and {metric: why} for each label's
    metrics that are undefined (`ScenarioOutcome.undefined`: the twin or the row diverged)."""

    scenario: str
    metrics: dict[str, dict[str, np.ndarray]]
    output_names: list[str]
    failures: dict[str, str]
    undefined: dict[str, dict[str, str]] = field(default_factory=dict)
    sensitivity: Sensitivity | None = None
    """The rows' sensitivity (`ScenarioOutcome.sensitivity`); None: not measured, nothing refused."""


def measured(outcome: ScenarioOutcome) -> Measured:
    """The outcome's metrics, with a note for every run that diverged and every metric that is
    undefined for it."""
    runs = {**outcome.result.traces, TWIN_NAME: outcome.result.twin}
    failures = {
        label: f"{label} {trace.status} at t = {trace.diverged_at:.6g} s"
        for label, trace in runs.items()
        if trace.status != "ok"
    }
    undefined = {label: outcome.undefined(label) for label in runs}
    return Measured(outcome.experiment.scenario.name, outcome.metrics, outcome.output_names, failures,
                    {label: reasons for label, reasons in undefined.items() if reasons},
                    sensitivity=outcome.sensitivity)


def evaluate(outcome: ScenarioOutcome) -> list[Check]:
    """Every check of the scenario's `expect:` block against the outcome's metrics, in order."""
    return evaluate_expect(outcome.experiment.scenario.expect, measured(outcome))


def evaluate_expect(expect: dict[str, dict[str, Bound]], data: Measured) -> list[Check]:
    """Every check of an `expect:` block (validated, joint names known to exist), in order."""
    names = data.output_names
    checks = []
    for comp, metrics in expect.items():
        for metric, bound in metrics.items():
            scopes = [(None, bound)] + [(names.index(j), jb) for j, jb in bound.joints.items()]
            for index, joint_bound in scopes:
                checks += _evaluate_bound(data, comp, metric, joint_bound, index)
    return checks


def _evaluate_bound(data: Measured, comp: str, metric: str, bound: JointBound,
                    index: int | None) -> list[Check]:
    names = data.output_names
    selected = list(range(len(names))) if index is None else [index]
    values = _values(data, comp, metric)[selected]
    ref = bound.relative_to
    ref_values = _values(data, ref, metric)[selected] if ref else np.full(len(selected), np.nan)
    labels = [comp, *([ref] if ref else [])]
    undefined = [
        f"{metric} of '{label}' is undefined: {data.undefined[label][metric]}"
        for label in labels if metric in data.undefined.get(label, {})
    ]
    note = "; ".join(filter(None, [*(data.failures.get(label) for label in labels), *undefined]))
    checks = []
    for kind in KINDS:
        limit = getattr(bound, kind)
        if limit is None:
            continue
        relative = kind.endswith("ratio")
        upper = kind.startswith("max")
        compared = _ratio(values, ref_values) if relative else values
        pick = _worst(compared, upper=upper)
        value = float(compared[pick])
        holds = value <= limit if upper else value >= limit  # False for NaN: undefined fails
        refused = _refusal(data, comp, metric, kind, float(limit), ref if relative else None, selected)
        checks.append(Check(
            scenario=data.scenario, compensator=comp, metric=metric, kind=kind,
            bound=float(limit), output=names[selected[pick]],
            every_output=index is None and len(names) > 1,
            value=float(values[pick]), relative_to=ref if relative else None,
            reference_value=float(ref_values[pick]) if relative else None,
            measured=value, passed=bool(holds and not note and not refused), note=note, refused=refused,
        ))
    return checks


def _refusal(data: Measured, comp: str, metric: str, kind: str, limit: float, ref: str | None,
             selected: list[int]) -> str:
    """Why a check of `kind` at `limit` on `metric` of `comp` (relative to `ref` for a ratio),
    reading outputs `selected`, is refused (the module's docstring gives the rule); "" if not."""
    sensitivity = data.sensitivity
    if sensitivity is None:
        return ""
    moved = []
    for label in [comp, *([ref] if ref else [])]:
        for j in selected:
            change = float(sensitivity.change[label][metric][j])
            if change <= SENSITIVE_CHANGE:
                continue
            value = float(data.metrics[label][metric][j])
            perturbed = float(sensitivity.perturbed[label][metric][j])
            if ref is None and _clears(kind, limit, value, perturbed):
                continue
            moved.append((change, label, j, value, perturbed))
            break  # the first output that moves names the row's metric; one per row is enough
    if not moved:
        return ""
    parts = [
        f"{metric} of '{label}' ({data.output_names[j]}) is sensitive: {_fmt(value)} here, "
        f"{_fmt(perturbed)} from an initial state {PERTURBATION_TEXT} of each joint's range away "
        f"({_percent(change)} change)"
        for change, label, j, value, perturbed in moved
    ]
    if ref is not None:
        instead = (f"a ratio to a sensitive number is not reproducible: bound it by a physical value, or "
                   f"relative to a row whose {metric} is not sensitive (e.g. unsaturated)")
    else:
        instead = (f"a bound on it must clear both values by a factor of {ROBUST_FACTOR:g}: gate a physical "
                   "bound with that margin, or a row that is not sensitive")
    return "; ".join(parts) + "; " + instead


def _clears(kind: str, limit: float, value: float, perturbed: float) -> bool:
    """Whether a `max` bound lies at least `ROBUST_FACTOR` beyond the larger of both values, or a
    `min` bound that far below the smaller (False for NaN or infinite values)."""
    if kind == "max":
        high = max(value, perturbed)
        return limit >= (high * ROBUST_FACTOR if high > 0 else high / ROBUST_FACTOR)
    low = min(value, perturbed)
    return limit <= (low / ROBUST_FACTOR if low > 0 else low * ROBUST_FACTOR)


def _percent(change: float) -> str:
    return "infinite" if math.isinf(change) else f"{100 * change:.3g} %"


def _worst(measured: np.ndarray, *, upper: bool) -> int:
    """The output nearest to breaking the bound: the largest against an upper bound, the
    smallest against a lower one; an undefined (NaN) value is the worst of all."""
    nan = np.nonzero(np.isnan(measured))[0]
    if nan.size:
        return int(nan[0])
    return int(np.argmax(measured) if upper else np.argmin(measured))


def _values(data: Measured, comp: str, metric: str) -> np.ndarray:
    values = np.array(data.metrics[comp][metric], dtype=float)
    if metric == "settling_time":
        values = np.where(np.isnan(values), np.inf, values)  # "never settles" is slower than any bound
    return values


def _ratio(values: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """values / reference; 0 / 0 is 1 (equal), x / 0 is +-infinity."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = values / reference
    return np.where((values == 0) & (reference == 0), 1.0, ratio)


def checks_table(checks: list[Check]) -> str:
    """One row per check: compensator, metric, output, measured, bound, PASS/FAIL."""
    header = ["compensator", "metric", "output", "measured", "bound", "result"]
    rows = []
    for c in checks:
        output = f"{c.output} (worst)" if c.every_output else c.output
        if c.refused:
            result = f"REFUSED ({c.refused})"
        else:
            result = "PASS" if c.passed else "FAIL" + (f" ({c.note})" if c.note else "")
        rows.append([c.compensator, c.metric, output, c.measured_text(), c.bound_text(), result])
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    lines = [
        "  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip() for r in [header, *rows]
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _fmt(value: float | None) -> str:
    if value is None:
        return "-"
    if math.isnan(value):
        return "undefined"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if value == 0 or 1e-3 <= abs(value) < 1e4:
        return f"{value:.4g}"
    return f"{value:.3e}"


# --------------------------------------------------------------------------------------------
# Finding and running scenarios


def scenario_files(paths: list[Path]) -> list[Path]:
    """The scenario files to check: named files as given; in a folder (searched recursively,
    sorted) every *.yaml / *.yml whose top level has an `expect:` key, so that sweep specs and
    scenarios without expectations beside them are passed over.
    """
    files = []
    for path in paths:
        if path.is_dir():
            found = [p for p in _yaml_files(path) if _has_expect(p)]
            if not found:
                raise ScenarioError([Problem(str(path), "expect", "no scenario with one",
                                             "a folder holding at least one scenario with an expect: block")])
            files += found
        elif path.is_file():
            files.append(path)
        else:
            hint = did_you_mean_file(path, folders=True)
            raise ScenarioError([Problem(str(path), "", str(path), f"no such scenario file or folder{hint}")])
    return files


def _yaml_files(folder: Path) -> list[Path]:
    """Every *.yaml / *.yml file under `folder`, recursively, sorted."""
    return sorted(p for p in folder.rglob("*") if p.suffix in (".yaml", ".yml") and p.is_file())


def _has_expect(path: Path) -> bool:
    doc = read_yaml(path)
    return isinstance(doc, dict) and "expect" in doc


def unchecked_scenarios(paths: list[Path]) -> list[tuple[str, Path]]:
    """(name, file) of each scenario in `paths`' folders that `scenario_files` passes over, having
    no `expect:` key, so that `check` can say it did not check them. Sweep specs (a `scenario:`
    key naming the base scenario) are not scenarios and are not listed."""
    unchecked = []
    for path in paths:
        if path.is_dir():
            for file in _yaml_files(path):
                doc = read_yaml(file)
                if isinstance(doc, dict) and "expect" not in doc and "scenario" not in doc:
                    unchecked.append((str(doc.get("name", file.stem)), file))
    return unchecked


def prepare(files: list[Path]) -> list[Experiment]:
    """Load and build every scenario, so that all bad input is reported before anything runs."""
    experiments, problems = [], []
    for file in files:
        try:
            scenario = load_scenario(file)
            if not scenario.expect:
                wanted = "an expect: block with at least one bound; nothing to check"
                raise ScenarioError([Problem(str(file), "expect", scenario.expect, wanted)])
            unlisted = expectation_problems(scenario, scenario.compensator_names)
            if unlisted:
                raise ScenarioError(unlisted)
            experiment = build(scenario)
            joint = joint_problems(scenario, list(experiment.output.names))
            if joint:
                raise ScenarioError(joint)
            experiments.append(experiment)
        except ScenarioError as exc:
            problems += exc.problems
    if problems:
        raise ScenarioError(problems)
    return experiments
