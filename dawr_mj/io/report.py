"""report.html: one self-contained page per run (and per compare), beside the files it shows.

Its sections: the scenario's name and description and what ran; the metrics table (every metric
of every row, the twin included, per output for several outputs, each value with its unit,
`metrics.METRIC_UNITS`); the figures, linked by relative paths to the PNGs in the same folder (so
the page stays a few kB and the folder moves as one); the scenario as run (the source file's
text, the `--set` overrides, the validated scenario with every default filled in); where the run
came from (run_info.json without its times); the files; how to replay the recording.

No scripts and nothing fetched from elsewhere: plain HTML and one <style> block. Every string
that comes from the scenario, the command line or the machine is HTML-escaped. The page depends
on the run alone (the start and end times stay in run_info.json): the same run gives the same
bytes.
"""

from __future__ import annotations

import html
import math
import shlex
from pathlib import Path

import numpy as np
import yaml

from dawr_mj.analysis.metrics import metric_unit
from dawr_mj.analysis.outcome import ScenarioOutcome
from dawr_mj.artifacts import write_atomic
from dawr_mj.builders.output import joint_units
from dawr_mj.conventions import METRICS, TWIN
from dawr_mj.io.locked_versions import describe
from dawr_mj.io.terminal_table import SENSITIVE, SENSITIVE_NOTE

REPORT_FILE = "report.html"
_NEVER = ("settling_time", "unwinding_time")
"""Metrics whose undefined value (NaN) means the run never got there."""
_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 90em; padding: 0 1em; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 0.9em; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.5em; text-align: right; vertical-align: top; }
th { background: #f4f4f4; } td.name, th.name { text-align: left; }
tbody.comp { border-top: 2px solid #999; }
.unit { color: #777; font-size: 0.85em; } .bad { color: #b00; }
pre { background: #f7f7f7; border: 1px solid #ddd; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
dl { display: grid; grid-template-columns: max-content auto; gap: 0.2em 1em; } dt { font-weight: bold; }
dd { margin: 0; }
"""


def _e(value) -> str:
    return html.escape(str(value), quote=True)


def _fmt(metric: str, value: float) -> str:
    if math.isnan(value):
        return "never" if metric in _NEVER else "-"
    return f"{value:.6g}"


def write_report(
    outcome: ScenarioOutcome, path: Path, *, files: list[str], info: dict | None, out_dir: Path
) -> Path:
    """Write `render_report(...)` to `path` atomically; returns `path`."""
    page = render_report(outcome, files=files, info=info, out_dir=out_dir)
    write_atomic(path, page.encode("utf-8"))
    return Path(path)


def render_report(outcome: ScenarioOutcome, *, files: list[str], info: dict | None, out_dir: Path) -> str:
    """The page for `outcome`, whose folder `out_dir` holds `files` (names) beside it; `info` is
    the run's `run.run_info`, or None."""
    scenario = outcome.experiment.scenario
    command = info.get("command", []) if info else []
    title = f"{scenario.name}: dawr-mj {command[1]}" if len(command) > 1 else scenario.name
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        f'<head>\n<meta charset="utf-8">\n<title>{_e(title)}</title>\n<style>{_STYLE}</style>\n</head>',
        "<body>",
        f"<h1>{_e(scenario.name)}</h1>",
        f"<p>{_e(scenario.description)}</p>" if scenario.description else "",
        _summary(outcome),
        "<h2>Metrics</h2>",
        _metrics_table(outcome),
        "<h2>Figures</h2>",
        _figures(outcome, files),
        "<h2>Scenario as run</h2>",
        _scenario(outcome, info),
        "<h2>Provenance</h2>",
        _provenance(info),
        "<h2>Files and replay</h2>",
        _files_and_replay(files, out_dir),
        "</body>",
        "</html>",
    ]
    return "\n".join(part for part in parts if part) + "\n"


def _summary(outcome: ScenarioOutcome) -> str:
    exp, result = outcome.experiment, outcome.result
    names, units = outcome.output_names, exp.output.units
    release = result.release_time
    rows = [
        ("robot", f"{exp.model.nv} joints: {', '.join(exp.model.joint_names)}"),
        ("duration", f"{exp.scenario.duration:g} s in {exp.steps} plant steps of {exp.timestep:g} s"
                     f" (control period {exp.control_period:g} s)"),
        ("outputs", ", ".join(f"{n} [{u}]" for n, u in zip(names, units, strict=True))),
        ("compensators", ", ".join([*result.traces, f"{TWIN} (the twin: actuators without limits)"])),
        ("release time", "none (step overshoot)" if release is None else f"{release:g} s"),
    ]
    parity = exp.parity
    if parity is not None:
        rows.append(("model parity", f"Pinocchio vs MuJoCo, {parity.samples} random states: max |dM| = "
                                     f"{parity.inertia:.1e}, max |d(C qd)| = {parity.coriolis:.1e}, "
                                     f"max |dG| = {parity.gravity:.1e}"))
    return _dl(rows)


def _dl(rows: list[tuple[str, str]]) -> str:
    items = "\n".join(f"<dt>{_e(k)}</dt><dd>{_e(v)}</dd>" for k, v in rows)
    return f"<dl>\n{items}\n</dl>"


def _metrics_table(outcome: ScenarioOutcome) -> str:
    """One row per compensator and output (a tbody per compensator), one column per metric."""
    exp = outcome.experiment
    names, units = outcome.output_names, exp.output.units
    forces = ["N" if unit == "m" else "N m" for unit in joint_units(exp.model)]
    any_force = " or ".join(sorted(set(forces)))
    several = len(names) > 1
    runs = {**outcome.result.traces, TWIN: outcome.result.twin}
    sensitive = set(outcome.sensitive_rows())
    head = ['<th class="name">compensator</th>', '<th class="name">status</th>']
    head += ['<th class="name">output</th>'] if several else []
    head += [f"<th>{_e(metric)}</th>" for metric in METRICS]
    bodies = []
    for comp, values in outcome.metrics.items():
        trace = runs[comp]
        ok = trace.status == "ok"
        undefined = outcome.undefined(comp)  # {metric: why}: measured against a twin that diverged
        status = "ok" if ok else trace.ended
        rows = []
        for j, name in enumerate(names):
            force = forces[j] if exp.output.is_joint_position else any_force
            cells = []
            if j == 0:
                span = f' rowspan="{len(names)}"' if several else ""
                mark = SENSITIVE if comp in sensitive else ""
                cells.append(f'<td class="name"{span}>{_e(comp + mark)}</td>')
                kind = "" if ok else " bad"
                cells.append(f'<td class="name{kind}"{span}>{_e(status)}</td>')
            if several:
                cells.append(f'<td class="name">{_e(name)}</td>')
            for metric in METRICS:
                if metric in undefined:
                    cells.append(f'<td class="bad" title="{_e(undefined[metric])}">undefined</td>')
                    continue
                value = float(np.asarray(values[metric])[j])
                unit = metric_unit(metric, units[j], force=force, disturbance=any_force)
                shown = f' <span class="unit">{_e(unit)}</span>' if unit and not math.isnan(value) else ""
                cells.append(f"<td>{_e(_fmt(metric, value))}{shown}</td>")
            rows.append(f'<tr data-compensator="{_e(comp)}">{"".join(cells)}</tr>')
        bodies.append('<tbody class="comp">\n' + "\n".join(rows) + "\n</tbody>")
    note = (
        "<p>Definitions: <code>dawr-mj metrics</code> (<code>dawr_mj.analysis.metrics.DEFINITIONS</code>); "
        "the same numbers are in "
        "<code>metrics.json</code>. <em>never</em>: the run did not settle (or unwind) within the band; "
        "-: undefined (e.g. an L2 gain without a disturbance); <em>undefined</em>: measured against "
        "the unsaturated twin, which (or the row itself) diverged (the cell's tooltip says when).</p>"
    )
    if sensitive:
        note += f"\n<p>{_e(SENSITIVE_NOTE)}</p>"
    return f'<table class="metrics">\n<thead><tr>{"".join(head)}</tr></thead>\n' + "\n".join(bodies) + (
        "\n</table>\n" + note
    )


def _figures(outcome: ScenarioOutcome, files: list[str]) -> str:
    captions = {"overlay": "every compensator together"}
    captions.update({label: f"{label} beside the unsaturated twin" for label in outcome.result.traces})
    shown = [name for name in files if Path(name).suffix in _FIGURE_SUFFIXES and Path(name).stem in captions]
    if not shown:
        return "<p>No figures.</p>"
    figures = [
        f"<figure>\n{_figure_view(name, captions[Path(name).stem])}\n"
        f"<figcaption><code>{_e(name)}</code>: {_e(captions[Path(name).stem])}; per output: y against y_d, "
        "the controller state x_c, u (band) and sat(u) (dashed)</figcaption>\n</figure>"
        for name in shown
    ]
    return "<p>The figure files beside this page, linked (not embedded).</p>\n" + "\n".join(figures)


_FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def _figure_view(name: str, caption: str) -> str:
    """An image for PNG and SVG; a link for a PDF, which browsers do not show in an <img>."""
    if name.endswith(".pdf"):
        return f'<a href="{_e(name)}">{_e(name)} (PDF)</a>'
    return f'<img src="{_e(name)}" alt="{_e(caption)}">'


def _scenario(outcome: ScenarioOutcome, info: dict | None) -> str:
    scenario = outcome.experiment.scenario
    parts = []
    source = Path(scenario.source) if scenario.source else None
    if source is not None and source.is_file():
        digest = info.get("source_sha256") if info else None
        parts.append(f"<p>Source file <code>{_e(scenario.source)}</code>"
                     + (f" (SHA-256 <code>{_e(digest)}</code>)" if digest else "") + ":</p>")
        parts.append(f"<pre>{_e(source.read_text(encoding='utf-8'))}</pre>")
    else:
        parts.append("<p>No source file (the scenario was built in Python).</p>")
    overrides = info.get("overrides") if info else None
    if overrides:
        items = "\n".join(f"<li><code>--set {_e(o)}</code></li>" for o in overrides)
        parts.append(f"<p>Overrides applied to it, in order:</p>\n<ul>\n{items}\n</ul>")
    elif info is not None:
        parts.append("<p>No <code>--set</code> overrides.</p>")
    validated = yaml.safe_dump(scenario.model_dump(mode="json", exclude={"source"}), sort_keys=False)
    parts.append("<details>\n<summary>The validated scenario, every field (defaults filled in)</summary>\n"
                 f"<pre>{_e(validated)}</pre>\n</details>")
    return "\n".join(parts)


def _provenance(info: dict | None) -> str:
    if info is None:
        return "<p>No run_info (written through the Python API without it).</p>"
    rows = [
        ("command", shlex.join(info.get("command", []))),
        ("python", info.get("python", "")),
        ("platform", info.get("platform", "")),
    ]
    rows += [(name, version or "not installed") for name, version in info.get("versions", {}).items()]
    if "lock" in info:
        rows.append(("against the lock", describe(info["lock"])))
    return (_dl(rows) + "\n<p>The start and end times are in <code>run_info.json</code> (kept off this page, "
            "which depends on the run alone).</p>")


def _files_and_replay(files: list[str], out_dir: Path) -> str:
    items = "\n".join(f'<li><a href="{_e(name)}">{_e(name)}</a></li>' for name in files)
    folder = Path(out_dir).absolute()
    if any(name.endswith(".rrd") for name in files):
        replay = (f"<p>Replay the recording in the rerun viewer:</p>\n"
                  f"<pre>dawr-mj replay {_e(shlex.quote(str(folder)))}</pre>")
    else:
        replay = "<p>No recording (made with <code>--no-rerun</code>): run again without it for one.</p>"
    return f"<ul>\n{items}\n</ul>\n{replay}"
