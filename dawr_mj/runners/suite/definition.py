"""The benchmark suite: every anti-windup law on a fixed, versioned set of scenarios.

`dawr-mj suite` runs the scenarios of `scenarios/suite/` (`SUITE_VERSION`), each once, with every
law of the registry (the built-ins, registered and installed plugins) as rows of one batch beside
the unsaturated twin, prints each law's mean rank per metric (`league.league_summary`) and writes
into DIR (`runner.run_suite` runs it, `table` writes the files, `league` formats what people read):

    DIR/league.md               a section per metric (`TABLE_METRICS`): a row per scenario, a
                                column per law, the best in bold (`league.league_markdown`)
    DIR/league.csv              one row per law, one column group per scenario (`TABLE_METRICS`)
    DIR/suite_heatmap.png       laws x scenarios: tracking_deviation from the twin, per scenario
                                divided by its largest value among the rows shown
    DIR/suite.json              version, scenarios, laws, every table value (byte-stable: no times,
                                no absolute paths)
    DIR/timing.json             the wall times, whole suite and per scenario
    DIR/NAME.metrics.json       each scenario's metrics.json, every row and output (the table's source)

DIR is held as a run's folder is (`run_folder.RunFolder`): one suite at a time, its files staged
and renamed in together, a file at one of their names that dawr-mj did not write refused.

A suite scenario is an ordinary scenario file whose first lines say, as comments, what the suite
needs beyond the schema (the scenario schema refuses unknown keys, so these cannot be fields):

    # suite-version: 2              must equal SUITE_VERSION: a changed suite changes its number
    # suite-joint: NAME             the output the table reads on a multi-output scenario
    # suite-short: KEY=VALUE ...    `--set` overrides of the short form (`--short`, for CI)
    # suite-variant: V KEY=VALUE ...  also run the scenario with these `--set` overrides, as the
                                    scenario `NAME+V` (its own column group); one line per variant

A variant measures the same scenario under one changed setting (`+tanh`: the smoothed friction
estimate of `controller.friction_estimate`), with every law and every scan, in short form too.

Multi-output scenarios are reduced to the one output the file names: the joint (or task output)
its comment says saturates, so the number means the same thing in every row.

Baselines at their best (`SCANS`): each baseline that runs also runs at every value of a scan of
its own parameter, as extra rows of the same batch (plugin entries naming the same class); the
value with the smallest `BEST_CRITERION` on the scenario's output is shown beside the default.
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from dawr_mj.artifacts import read_regular
from dawr_mj.errors import Problem, ScenarioError, did_you_mean

SUITE_VERSION = 2
"""The suite's version: raise it whenever a scenario of the suite changes what it measures."""
SUITE_DIR = Path(__file__).resolve().parents[3] / "scenarios" / "suite"
"""The suite's scenarios in a source checkout."""

TABLE_METRICS = ("overshoot", "peak_error_after_release", "iae", "error_at_release", "settling_time",
                 "tracking_deviation", "J")
"""The league table's metric vector, in column order: the runs' metrics.json values
(definitions: `dawr_mj.analysis.metrics`)."""
BEST_CRITERION = "tracking_deviation"
"""What "best" means for a scanned baseline: the smallest distance from the unsaturated twin."""
HEADER = re.compile(r"^#\s*suite-(version|joint|short|variant):\s*(.*?)\s*$")
VARIANT_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
VARIANT_SEPARATOR = "+"
"""A variant's scenario is named FILE+VARIANT (`paper_position+tanh`)."""
WHAT = "# Benchmark suite:"
"""The comment that says what a suite scenario tests begins so."""


@dataclass(frozen=True)
class SuiteScenario:
    """One scenario of the suite, as its file's header comments describe it."""

    name: str
    """The file's stem: what `--scenarios` names and the table's column group says."""
    path: Path
    joint: str
    """The output the table reads."""
    short: tuple[str, ...]
    """`--set` overrides of the short form."""
    what: str
    """What it tests: the comment from `# Benchmark suite:` to the first line that ends a sentence."""
    overrides: tuple[str, ...] = ()
    """A variant's `--set` overrides (applied after the short form's); none for the file itself."""
    variants: tuple[tuple[str, tuple[str, ...]], ...] = ()
    """The file's `# suite-variant:` lines: (variant, its overrides); `suite_scenarios` runs each."""

    def variant(self, name: str, overrides: tuple[str, ...]) -> SuiteScenario:
        """This scenario with a variant's overrides, named FILE+VARIANT, its `what` saying so."""
        return replace(self, name=f"{self.name}{VARIANT_SEPARATOR}{name}", overrides=overrides, variants=(),
                       what=f"{self.what} Variant {name}: the same with {' '.join(overrides)}.")


@dataclass(frozen=True)
class Scan:
    """A baseline's own parameter, scanned to find its best setting per scenario."""

    law: str
    parameter: str
    symbol: str
    values: Callable[[object], list[np.ndarray]]
    """The experiment (built with the default laws) -> the parameter's values, (m,) each."""
    shown: Callable[[np.ndarray, object, int], str]
    """A value as the table shows it, given the experiment and the output the table reads."""


def _tracking_times(experiment) -> list[np.ndarray]:
    """T_t from the control period h to 2 s, 8 log-spaced values (h itself is stable: 1 - h/T_t = 0),
    and the default sqrt(kd / ki) last, so that the best is never worse than the default."""
    m = len(experiment.output.names)
    gains = experiment.gains
    return [*(np.full(m, t) for t in np.geomspace(experiment.control_period, 2.0, 8)),
            np.sqrt(gains.kd / gains.ki)]


CLAMP_FACTORS = (0.01, 0.03, 0.1, 0.3, 1.0, 3.0)
"""The clamp's limit as multiples of its default (the x_c whose integral term alone demands the
actuator's limit), so that one scan fits outputs in m, rad and N alike."""


def _clamp_limits(experiment) -> list[np.ndarray]:
    from dawr_mj.builders.laws import loop_facts
    from dawr_mj.compensators.clamp import default_limit

    default = default_limit(loop_facts(experiment))
    return [factor * default for factor in CLAMP_FACTORS]


def _clamp_shown(value: np.ndarray, experiment, j: int) -> str:
    from dawr_mj.builders.laws import loop_facts
    from dawr_mj.compensators.clamp import default_limit

    factor = float(value[j] / default_limit(loop_facts(experiment))[j])
    return f"L={factor:g} x default ({float(value[j]):.3g})"


SCANS = (
    Scan("backcalc", "tracking_time", "T_t", _tracking_times, lambda v, _, j: f"T_t={float(v[j]):.3g} s"),
    Scan("clamp", "limit", "L", _clamp_limits, _clamp_shown),
)


def suite_scenarios(folder: Path = SUITE_DIR) -> dict[str, SuiteScenario]:
    """Every suite scenario in `folder`, by name, sorted by file, each file's variants right after
    it; a header that is missing or wrong is a `ScenarioError` naming the file and the line."""
    found = {}
    for path in sorted(Path(folder).glob("*.yaml")):
        entry = read_header(path)
        found[entry.name] = entry
        for name, overrides in entry.variants:
            variant = entry.variant(name, overrides)
            found[variant.name] = variant
    if not found:
        raise ScenarioError([Problem(str(folder), "", str(folder), "a folder of suite scenarios (*.yaml)")])
    return found


def read_header(path: Path) -> SuiteScenario:
    """The suite's header comments of one scenario file (see the module doc)."""
    fields: dict[str, str] = {}
    variants: dict[str, tuple[str, ...]] = {}
    what: list[str] = []  # from "# Benchmark suite:" to the first line that ends a sentence
    for line in read_regular(path).decode("utf-8").splitlines():  # a FIFO there: refused, not waited on
        match = HEADER.match(line)
        if match and match.group(1) == "variant":
            name, overrides = _variant(path, match.group(2), variants)
            variants[name] = overrides
        elif match:
            fields[match.group(1)] = match.group(2)
        elif line.startswith(WHAT) or what and not what[-1].endswith("."):
            if not line.startswith("#"):
                break
            what.append(line.lstrip("#").strip())
    version = fields.get("version")
    if version != str(SUITE_VERSION):
        raise ScenarioError([Problem(str(path), "# suite-version", version,
                                     f"{SUITE_VERSION}, the suite's version (SUITE_VERSION of {__name__})")])
    if not fields.get("joint"):
        raise ScenarioError([Problem(str(path), "# suite-joint", fields.get("joint"),
                                     "the output the league table reads (a joint or task output name)")])
    if not what:
        raise ScenarioError([Problem(str(path), "comment", None,
                                     f"a comment '{WHAT} ...' saying what the scenario tests")])
    return SuiteScenario(name=path.stem, path=path, joint=fields["joint"],
                         short=tuple(fields.get("short", "").split()),
                         what=" ".join(what)[len(WHAT) - 1:].strip(), variants=tuple(variants.items()))


def _variant(path: Path, text: str, seen: dict[str, tuple[str, ...]]) -> tuple[str, tuple[str, ...]]:
    """A `# suite-variant: NAME KEY=VALUE ...` line's (name, overrides); the overrides' values are
    checked when the scenario is planned (`load_scenario` names the field)."""
    name, *overrides = text.split() or [""]
    if not VARIANT_NAME.match(name) or name in seen:
        allowed = "a new variant name of lower-case letters, digits and _ (then its KEY=VALUE overrides)"
        raise ScenarioError([Problem(str(path), "# suite-variant", name, allowed)])
    wrong = next((item for item in overrides if "=" not in item[1:]), None)
    if not overrides or wrong is not None:
        raise ScenarioError([Problem(str(path), f"# suite-variant {name}", wrong,
                                     "one or more `--set` overrides KEY=VALUE (no spaces inside one)")])
    return name, tuple(overrides)


def choose(given: Sequence[str] | None, known: Sequence[str], option: str) -> list[str]:
    """`given` names (all of `known` if None), in the order given; an unknown one is refused."""
    if given is None:
        return list(known)
    unknown = [name for name in given if name not in known]
    if unknown:
        name = unknown[0]
        allowed = f"one of {', '.join(known)}{did_you_mean(name, known)}"
        raise ScenarioError([Problem("", option, name, allowed)])
    return list(dict.fromkeys(given))


def suite_laws() -> list[str]:
    """Every law a scenario may name: built-ins, registered and installed plugins, in that order;
    an installed one that does not load is left out, with a warning (`loadable_installed_laws`)."""
    from dawr_mj.compensators.registry import installed_laws, known_names, loadable_installed_laws

    broken = installed_laws().keys() - loadable_installed_laws().keys()
    return [name for name in known_names() if name not in broken]


@dataclass(frozen=True)
class ScenarioResult:
    """One scenario's run: the table's values per row label, the best settings, the outcome."""

    scenario: SuiteScenario
    unit: str
    """The output's unit (m, rad or N)."""
    values: dict[str, dict[str, float]]
    """Row label -> metric -> value on the scenario's output (NaN: undefined, e.g. diverged)."""
    settings: dict[str, str]
    """Row label -> the parameter setting it ran with: `default`, or a best row's scanned value."""
    metrics_document: dict
    seconds: float


def best_label(law: str) -> str:
    """The row of a baseline at its best setting (which differs per scenario: `settings`)."""
    return f"{law} (best)"


@dataclass(frozen=True)
class ScenarioPlan:
    """A suite scenario validated and built, ready to run: every law and scan row in one batch."""

    entry: SuiteScenario
    experiment: object
    """The built `Experiment` with every row."""
    laws: tuple[str, ...]
    scanned: dict[str, list[tuple[str, str]]]
    """Scanned law -> [(its scan row's label, the value as the table shows it)]."""
    output: int
    """The index of the output the table reads."""
    seconds: float
    """[s] spent validating and building."""


def plan_scenario(entry: SuiteScenario, laws: Sequence[str], *, short: bool) -> ScenarioPlan:
    """Validate and build one suite scenario with `laws` and the scans of the baselines among them
    (the scan values need the built loop: the clamp's default limit, the control period)."""
    from dawr_mj.builders.experiment import build
    from dawr_mj.compensators.registry import compensator_class
    from dawr_mj.spec.loading import load_scenario

    start = time.perf_counter()
    # the file's expect: gates are `dawr-mj check`'s, on its own compensators, not the suite's laws
    given = [*(entry.short if short else ()), *entry.overrides, "expect={}"]
    base = build(load_scenario(entry.path, [*given, "compensators=" + json.dumps(list(laws))]))
    names = base.output.names
    if entry.joint not in names:
        raise ScenarioError([Problem(str(entry.path), "# suite-joint", entry.joint,
                                     f"one of the scenario's outputs ({', '.join(names)})"
                                     f"{did_you_mean(entry.joint, names)}")])
    scanned: dict[str, list[tuple[str, str]]] = {}
    entries: list = list(laws)
    for scan in SCANS:
        if scan.law not in laws:
            continue
        cls = compensator_class(scan.law)
        path = f"{cls.__module__}:{cls.__qualname__}"  # a plugin entry: the same law under another name
        scanned[scan.law] = []
        for k, value in enumerate(scan.values(base)):
            label = f"{scan.law}_scan{k}"
            entries.append({"name": label, "class": path, scan.parameter: [float(v) for v in value]})
            scanned[scan.law].append((label, scan.shown(value, base, names.index(entry.joint))))
    experiment = build(load_scenario(entry.path, [*given, "compensators=" + json.dumps(entries)]))
    return ScenarioPlan(entry, experiment, tuple(laws), scanned, names.index(entry.joint),
                        time.perf_counter() - start)


def run_plan(plan: ScenarioPlan) -> ScenarioResult:
    """Simulate a planned scenario and read the table's values; each scan's best is its row."""
    from dawr_mj.conventions import TWIN
    from dawr_mj.runners.run import run_experiment

    start = time.perf_counter()
    outcome = run_experiment(plan.experiment)
    j = plan.output
    rows = {label: _row(outcome, label, j) for label in [*plan.laws, TWIN]}
    settings = dict.fromkeys(rows, "default")
    for law, runs in plan.scanned.items():
        scan_rows = {label: _row(outcome, label, j) for label, _ in runs}
        label, shown = min(runs, key=lambda run: _criterion(scan_rows[run[0]]))
        rows[best_label(law)] = scan_rows[label]
        settings[best_label(law)] = f"{shown} ({label})"
    return ScenarioResult(plan.entry, plan.experiment.output.units[j], rows, settings,
                          outcome.metrics_document(), plan.seconds + time.perf_counter() - start)


def _criterion(values: dict[str, float]) -> float:
    value = values[BEST_CRITERION]
    return value if np.isfinite(value) else np.inf  # a diverged setting is never the best


def _row(outcome, label: str, j: int) -> dict[str, float]:
    metrics = outcome.metrics[label]
    return {name: float(metrics[name][j]) for name in TABLE_METRICS}


@dataclass(frozen=True)
class SuiteResult:
    scenarios: list[ScenarioResult]
    laws: list[str]
    short: bool
    seconds: float

    def row_labels(self) -> list[str]:
        """The table's rows: the laws in the order `--laws` gives them (default: the registry's, the
        palette's for the built-ins), each scanned baseline's best right after its default, then
        the twin."""
        from dawr_mj.conventions import TWIN

        scanned = {scan.law for scan in SCANS}
        labels = []
        for law in self.laws:
            labels += [law, best_label(law)] if law in scanned else [law]
        return [*labels, TWIN]

    def value(self, result: ScenarioResult, label: str, metric: str) -> float:
        return result.values[label][metric]
