"""The benchmark suite's files: the league table (Markdown, `league`; CSV), the heatmap, suite.json
and timing.json.

Every file but timing.json is a function of the suite's results alone (no times, no absolute
paths), so the same suite gives the same league.md, league.csv, suite.json and heatmap byte for
byte; the wall times go to timing.json.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from dawr_mj.artifacts import write_atomic, write_json
from dawr_mj.conventions import TWIN
from dawr_mj.runners.suite.definition import BEST_CRITERION, SUITE_VERSION, TABLE_METRICS, SuiteResult
from dawr_mj.runners.suite.league import league_markdown, unit

LEAGUE_MD, LEAGUE_CSV, SUITE_JSON, HEATMAP = "league.md", "league.csv", "suite.json", "suite_heatmap.png"
TIMING = "timing.json"


METRICS_SUFFIX = ".metrics.json"
"""Each scenario's metrics.json is NAME.metrics.json."""


def metrics_file(name: str) -> str:
    return f"{name}{METRICS_SUFFIX}"


def planned_files(scenarios: list[str]) -> list[str]:
    """The names `write_tables` writes for these scenarios, in its order."""
    return [LEAGUE_MD, LEAGUE_CSV, SUITE_JSON, TIMING, HEATMAP, *map(metrics_file, scenarios)]


def write_tables(suite: SuiteResult, folder: Path) -> list[str]:
    """Write every file of the suite into `folder`; returns their names (`planned_files`)."""
    folder = Path(folder)
    write_atomic(folder / LEAGUE_MD, league_markdown(suite).encode("utf-8"))
    write_atomic(folder / LEAGUE_CSV, league_csv(suite).encode("utf-8"))
    write_json(folder / SUITE_JSON, suite_document(suite))
    write_json(folder / TIMING, timing_document(suite))
    draw_heatmap(suite, folder / HEATMAP)
    for result in suite.scenarios:
        write_json(folder / metrics_file(result.scenario.name), result.metrics_document)
    return planned_files([result.scenario.name for result in suite.scenarios])


def league_csv(suite: SuiteResult) -> str:
    """The same table for programs: full precision, empty for undefined, one header row."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    header = ["law"]
    for result in suite.scenarios:
        name = result.scenario.name
        header += [f"{name}/{m} [{unit(m, result.unit)}]" for m in TABLE_METRICS] + [f"{name}/setting"]
    writer.writerow(header)
    for label in suite.row_labels():
        row = [label]
        for result in suite.scenarios:
            values = [suite.value(result, label, m) for m in TABLE_METRICS]
            row += [repr(v) if math.isfinite(v) else "" for v in values] + [result.settings[label]]
        writer.writerow(row)
    return buffer.getvalue()


def suite_document(suite: SuiteResult) -> dict:
    """What the suite measured, and nothing of where or when: the same suite, the same bytes."""
    return {
        "suite_version": SUITE_VERSION,
        "short": suite.short,
        "laws": list(suite.laws),
        "rows": suite.row_labels(),
        "metrics": list(TABLE_METRICS),
        "best_criterion": BEST_CRITERION,
        "scenarios": [
            {"name": r.scenario.name, "file": r.scenario.path.name, "overrides": list(r.scenario.overrides),
             "what": r.scenario.what, "output": r.scenario.joint, "unit": r.unit, "settings": r.settings,
             "values": {label: r.values[label] for label in suite.row_labels()}}
            for r in suite.scenarios
        ],
    }


def timing_document(suite: SuiteResult) -> dict:
    """The suite's wall times [s]: the whole (building included) and each scenario's."""
    return {"seconds": suite.seconds,
            "scenarios": {r.scenario.name: r.seconds for r in suite.scenarios}}


def heatmap_matrix(suite: SuiteResult) -> tuple[list[str], np.ndarray]:
    """(rows without the twin, (rows, scenarios) array): each row's tracking_deviation divided by
    the largest finite one in its scenario among these rows; NaN where undefined."""
    labels = [label for label in suite.row_labels() if label != TWIN]
    raw = np.array([[suite.value(r, label, "tracking_deviation") for r in suite.scenarios]
                    for label in labels])
    largest = np.where(np.isfinite(raw), raw, -np.inf).max(axis=0, initial=-np.inf)
    return labels, raw / np.where(largest > 0, largest, 1.0)  # a column without a positive value stays as is


def draw_heatmap(suite: SuiteResult, path: Path) -> None:
    """Laws x scenarios, coloured by `heatmap_matrix`, each cell annotated with its value."""
    from dawr_mj.runners.sweep.plot import _pyplot, _save

    plt = _pyplot()
    labels, matrix = heatmap_matrix(suite)
    columns = [f"{r.scenario.name}\n({r.scenario.joint})" for r in suite.scenarios]
    fig, ax = plt.subplots(figsize=(1.05 * len(columns) + 3.5, 0.45 * len(labels) + 2.4))
    cmap = plt.get_cmap("viridis").with_extremes(bad=(0.85, 0.85, 0.85))
    image = ax.imshow(np.ma.masked_invalid(matrix), cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto")
    for i in range(len(labels)):
        for j in range(len(columns)):
            value = matrix[i, j]
            text = f"{value:.2f}" if math.isfinite(value) else "n/a"
            ax.text(j, i, text, ha="center", va="center", fontsize=7,
                    color="white" if math.isfinite(value) and value < 0.5 else "black")
    ax.set_xticks(range(len(columns)), columns, fontsize=7, rotation=30, ha="right")
    ax.set_yticks(range(len(labels)), labels, fontsize=8)
    bar = fig.colorbar(image, ax=ax)
    bar.set_label("tracking_deviation from the twin / largest in the scenario\n(unitless; 0 = the twin, "
                  "1 = the worst row)", fontsize=8)
    ax.set_title(f"Benchmark suite v{SUITE_VERSION}{' (short)' if suite.short else ''}: distance from the "
                 "unsaturated twin", fontsize=9)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
