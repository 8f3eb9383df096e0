"""The suite's league as people read it: a section per metric (league.md, README's suite tables)
and the mean ranks `dawr-mj suite` prints.

A metric's section is one table: a row per scenario (its output's unit y in brackets; which
output that is, the scenarios section says), a column per row of the league (the laws, each
scanned baseline's best right after it as `(best)`, the twin last), the best law of each scenario
in bold. Its width grows with the laws, not the scenarios: about 130 columns for the nine rows of
the built-ins, where league.csv's one table has 129 columns of values.

"Best" is the smallest magnitude (error_at_release is signed, the rest are >= 0) among the laws:
the twin is the reference every law is measured against, not one of them, and an undefined value
(`-`: never settled, or diverged) is never the best. The ranks `dawr-mj suite` prints are by the
same order, per scenario: 1 is the best law, tied laws share the mean of their places, undefined
values come last; each law's rank is then averaged over the scenarios, one column per metric.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from dawr_mj.analysis.metrics import METRIC_UNITS, NEEDS_TWIN
from dawr_mj.conventions import TWIN
from dawr_mj.runners.suite.definition import (
    BEST_CRITERION,
    SCANS,
    SUITE_VERSION,
    TABLE_METRICS,
    ScenarioResult,
    SuiteResult,
    best_label,
)

BEST = "(best)"
"""The column header of a scanned baseline at its best setting (its row label: `best_label`)."""
OBJECTIVE_NOTE = ("J (eq. 12, the integrator state's distance from the twin's) is DAW's own design "
                  "objective: Theorem 1 makes it zero for DAW, so it is no neutral score.")


@dataclass(frozen=True)
class Metric:
    """How a table metric is named to people (metrics.json's name stays the key everywhere)."""

    title: str
    """league.md's section heading and README's table caption."""
    column: str
    """The header of its column of mean ranks on stdout."""


METRICS = {
    "overshoot": Metric("Overshoot past the reference after the release", "overshoot"),
    "peak_error_after_release": Metric("Peak error after the release, max |e|", "peak |e|"),
    "iae": Metric("IAE, the integral of |e| over the run", "IAE"),
    "error_at_release": Metric("Error at the release, e = y - y_d (0 without a release)", "e(t_r)"),
    "settling_time": Metric("Settling time after the release", "settling"),
    "tracking_deviation": Metric("Deviation from the unsaturated twin, ||y - y_twin||_2", "dev. twin"),
    "J": Metric("J (eq. 12), DAW's own design objective", "J (eq.12)"),
}
"""Each of `TABLE_METRICS`, in its order (definitions: `dawr_mj.analysis.metrics`)."""


def unit(metric: str, output_unit: str) -> str:
    """The metric's unit for an output in `output_unit` (m, rad or N)."""
    return METRIC_UNITS[metric].format(y=output_unit)


EXPONENT = re.compile(r"e\+?(-?)0*(\d)")


def cell_text(value: float) -> str:
    """A value as the Markdown tables show it: 3 significant digits, below 1e-3 as a power of ten
    without the exponent's padding (`6.56e-5`, not `6.56e-05` or `0.0000656`: narrower columns),
    `-` if undefined."""
    if not math.isfinite(value):
        return "-"
    text = f"{value:.2e}" if 0 < abs(value) < 1e-3 else f"{value:.3g}"
    return EXPONENT.sub(r"e\1\2", text)


def _order(value: float) -> float:
    """What "smaller is better" compares: the magnitude; an undefined value after every other."""
    return abs(value) if math.isfinite(value) else math.inf


def laws_of(suite: SuiteResult) -> list[str]:
    """The rows that compete: every row of the league but the twin."""
    return [label for label in suite.row_labels() if label != TWIN]


def best_laws(suite: SuiteResult, result: ScenarioResult, metric: str) -> set[str]:
    """The laws with the smallest defined magnitude of `metric` on one scenario (ties: each);
    none when every law has the same (the metric does not tell them apart there)."""
    orders = {label: _order(suite.value(result, label, metric)) for label in laws_of(suite)}
    smallest = min(orders.values(), default=math.inf)
    best = {label for label, order in orders.items() if order == smallest < math.inf}
    return best if len(best) < len(orders) else set()


def column_header(label: str) -> str:
    """A row of the league as its column is headed: a baseline's best is `(best)`, right after
    the baseline's own column (`SuiteResult.row_labels`), so that the table stays narrow."""
    return next((BEST for scan in SCANS if label == best_label(scan.law)), label)


def metric_table(suite: SuiteResult, metric: str) -> list[str]:
    """A Markdown table of one metric: a row per scenario, a column per row of the league (but the
    twin's where the metric measures the distance from it, 0 by definition)."""
    labels = laws_of(suite) if metric in NEEDS_TWIN else suite.row_labels()
    lines = ["| scenario (y) | " + " | ".join(map(column_header, labels)) + " |",
             "|---|" + "---:|" * len(labels)]
    for result in suite.scenarios:
        best = best_laws(suite, result, metric)
        cells = [cell_text(suite.value(result, label, metric)) for label in labels]
        cells = [f"**{cell}**" if label in best else cell for label, cell in zip(labels, cells, strict=True)]
        lines.append(f"| {result.scenario.name} ({result.unit}) | " + " | ".join(cells) + " |")
    return lines


def heading(metric: str) -> str:
    """`Title [unit]`, y standing for each scenario's output unit."""
    return f"{METRICS[metric].title} [{unit(metric, 'y')}]"


def league_markdown(suite: SuiteResult) -> str:
    """league.md: a section per metric (`metric_table`), the best settings, then the notes."""
    lines = [f"# Benchmark suite, version {SUITE_VERSION}{' (short form)' if suite.short else ''}", "",
             "One section per metric: a row per scenario (y, the unit of the output it is read at, in "
             "brackets), a column per law; the best law of each scenario in **bold** (the smallest "
             f"magnitude; `{TWIN}` is the reference, never bold, and has no column where the metric is "
             f"its distance from it); `{BEST}`: the law to its left at its best setting (the settings "
             "section says which). Every value at full precision: league.csv and suite.json.", ""]
    for metric in TABLE_METRICS:
        lines += [f"## {heading(metric)}", "", *metric_table(suite, metric), ""]
    scanned = [scan.law for scan in SCANS if scan.law in suite.laws]
    if scanned:
        labels = [best_label(law) for law in scanned]
        lines += ["## The settings of the baselines at their best", "",
                  "| scenario | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
        lines += [f"| {r.scenario.name} | " + " | ".join(r.settings[label] for label in labels) + " |"
                  for r in suite.scenarios]
        lines.append("")
    lines += ["## Notes", ""]
    for note in _notes(suite):
        lines += [note, ""]
    lines += ["## The scenarios", "",
              "Each is read at the output its file names (`# suite-joint:`), the one in brackets.", ""]
    lines += [f"- {r.scenario.name} ({r.scenario.joint}): {r.scenario.what}" for r in suite.scenarios]
    return "\n".join(lines) + "\n"


def _notes(suite: SuiteResult) -> list[str]:
    scans = "; ".join(f"{scan.law}: {scan.symbol} ({scan.parameter})"
                      for scan in SCANS if scan.law in suite.laws)
    notes = [
        "Every value is the run's metrics.json value (`NAME.metrics.json`; the error at the release is "
        "e = y - y_d at the release sample, 0 without a release). `-`: undefined (never settled, or "
        "diverged).",
        OBJECTIVE_NOTE,
    ]
    if scans:
        notes.append(f"`LAW (best)`: the baseline at the value of its scan ({scans}) with the smallest "
                     f"{BEST_CRITERION} from the twin on that scenario; the settings section says which.")
    return notes


def mean_ranks(suite: SuiteResult) -> dict[str, dict[str, float]]:
    """Law -> metric -> its rank among the laws (see the module doc), averaged over the scenarios."""
    laws = laws_of(suite)
    places = {law: dict.fromkeys(TABLE_METRICS, 0.0) for law in laws}  # sums of halves: exact
    for result in suite.scenarios:
        for metric in TABLE_METRICS:
            orders = {law: _order(suite.value(result, law, metric)) for law in laws}
            for law, order in orders.items():
                ahead = sum(other < order for other in orders.values())
                tied = sum(other == order for other in orders.values())  # itself included
                places[law][metric] += ahead + (tied + 1) / 2
    count = max(len(suite.scenarios), 1)
    return {law: {metric: total / count for metric, total in by_metric.items()}
            for law, by_metric in places.items()}


def league_summary(suite: SuiteResult) -> str:
    """What `dawr-mj suite` prints: each law's mean rank per metric, the best of each column
    starred, in fewer than 100 columns."""
    ranks = mean_ranks(suite)
    laws = list(ranks)
    header = ["law", *(METRICS[m].column + " " for m in TABLE_METRICS)]  # " ": above the stars
    rows = []
    for law in laws:
        cells = [law]
        for metric in TABLE_METRICS:
            best = min(ranks[other][metric] for other in laws)
            cells.append(f"{ranks[law][metric]:.1f}" + ("*" if ranks[law][metric] == best else " "))
        rows.append(cells)
    widths = [max(len(row[i]) for row in [header, *rows]) for i in range(len(header))]

    def line(cells: list[str]) -> str:  # the law left-aligned, the ranks right-aligned
        aligned = [cell.rjust(width) if i else cell.ljust(width)
                   for i, (cell, width) in enumerate(zip(cells, widths, strict=True))]
        return "  ".join(aligned).rstrip()

    form = "short form" if suite.short else "full form"
    lines = [f"Benchmark suite v{SUITE_VERSION} ({form}): each law's mean rank over {len(suite.scenarios)} "
             f"scenarios, per metric", f"(1: the best of the {len(laws)} on every scenario; *: the best "
             "mean of the column)", "",
             line(header), line(["-" * w for w in widths])]
    lines += [line(row) for row in rows]
    lines += ["", "Ranked by magnitude per scenario, ties sharing their places, an undefined value last;",
              f"the twin ({TWIN}) is the reference, not ranked. J is DAW's own design objective."]
    return "\n".join(lines)
