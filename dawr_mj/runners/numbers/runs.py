"""The numbers README quotes from single runs of the shipped scenarios, as Markdown tables.

Each function takes `outcome(name, compensators)`, which returns the `ScenarioOutcome` of
`scenarios/NAME.yaml` with those compensators (None: the scenario's own list), and returns the
text of one generated block (`dawr_mj.runners.numbers.blocks`). Runs are deterministic, so the text is too.
Every function here is cheap: seconds of simulation, nothing written to disk.

Rows whose numbers are fragile (`ScenarioOutcome.sensitive_rows`) get a footnote mark after their label and a
footnote under the table.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence

import numpy as np

from dawr_mj.analysis.sensitivity import PERTURBATION_TEXT, SENSITIVE_CHANGE

Outcomes = Callable[[str, "tuple[str, ...] | None"], object]
"""`outcome(scenario_name, compensators)` -> ScenarioOutcome (None: the scenario's own list)."""

SENSITIVE_MARK = "†"
SENSITIVE_NOTE = (
    f"{SENSITIVE_MARK} sensitive: a change of the initial state by {PERTURBATION_TEXT} of each joint's "
    f"range moves this row's headline numbers by more than {SENSITIVE_CHANGE * 100:g} %; do not read "
    "more than their size into them (another MuJoCo release gives others)."
)


def number(value: float, digits: int = 3, *, never: str = "never") -> str:
    """`value` to `digits` significant digits: from 1e4 up and below 1e-3 with an exponent
    without padding (7.03e4, 4.3e-4, not 0.00043), between 1 and 1e4 without one (630, not
    6.3e2); `never` for NaN (a time metric that never happened), 0 as 0."""
    if not math.isfinite(value):
        return never
    text = f"{value:.{digits - 1}e}" if 0 < abs(value) < 1e-3 else f"{value:.{digits}g}"
    if "e" in text and 1 <= abs(value) < 1e4:  # 630, not 6.3e2
        text = f"{float(text):.0f}"
    if "e" in text:
        mantissa, exponent = text.split("e")
        text = (mantissa.rstrip("0").rstrip(".") if "." in mantissa else mantissa) + "e" + exponent
    return re.sub(r"e([+-])0*(\d+)", lambda m: "e" + ("-" if m[1] == "-" else "") + m[2], text)


def _label(label: str, marked: set[str], twin: str = "unsaturated twin") -> str:
    shown = twin if label == "unsaturated" else label
    return shown + (f" {SENSITIVE_MARK}" if label in marked else "")


def _footnote(marked: set[str]) -> list[str]:
    return ["", SENSITIVE_NOTE] if marked else []


def _table(header: Sequence[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + [
        "| " + " | ".join(row) + " |" for row in rows
    ]


PAPER_COLUMNS = (
    ("overshoot", "overshoot"),
    ("peak_error_after_release", "peak \\|e\\| after release"),
    ("peak_abs_xc", "peak \\|x_c\\|"),
    ("J", "J (eq. 12)"),
    ("settling_time", "settling [s]"),
    ("unwinding_time", "unwinding [s]"),
    ("tracking_deviation", "\\|\\|y - y_twin\\|\\|_2"),
)


def paper_table(outcome: Outcomes, name: str) -> str:
    """`dawr-mj compare scenarios/NAME.yaml`'s metrics (every built-in law, then the twin), one
    row each, 4 significant digits; times `never` when they did not happen."""
    from dawr_mj.compensators import COMPENSATORS

    run = outcome(name, tuple(COMPENSATORS))
    marked = set(run.sensitive_rows())
    rows = [
        [_label(label, marked)]
        + [number(float(run.metrics[label][metric][0]), 4) for metric, _ in PAPER_COLUMNS]
        for label in [*COMPENSATORS, "unsaturated"]
    ]
    header = ["compensator", *(title for _, title in PAPER_COLUMNS)]
    return "\n".join(_table(header, rows) + _footnote(marked))


ARM_SCENARIOS = (
    ("panda_push", "120 N down on the hand for 3 s; joint 6 saturates"),
    ("panda_push_stops", "same, the URDF's joint ranges enforced (hard stops)"),
    (
        "panda_push_real_arm",
        "same, with 19-bit encoders, noise, 200 Hz filtered velocities, 1 ms delay, "
        "1000 N m/s 300 Hz drives and stops",
    ),
    ("panda_push_uncertain", "same, model 20 % heavier, LuGre plant friction"),
    ("panda_wall", "hand driven 5 cm into a 5000 N/m wall, retracted at 3 s"),
    ("ur5_payload", "5 kg payload, fast shoulder move saturates (eq. 10)"),
    ("panda_step", "saturating 7-joint step, no disturbance (Theorem 1)"),
)
"""The arm table's scenarios and what happens in each (their inputs, not results)."""


def joint_label(name: str) -> str:
    """A joint's name as the tables show it: `panda_joint6` -> `joint 6`, `elbow_joint` -> `elbow`."""
    match = re.fullmatch(r"(?:panda_)?joint(\d+)", name)
    if match:
        return f"joint {match[1]}"
    return name.removesuffix("_joint")


def _worst(none: np.ndarray, daw: np.ndarray, names: list[str]) -> tuple[str, str]:
    """(`joint: none -> daw` at the joint where none is largest, the largest daw/none over the
    joints where none is not 0)."""
    k = int(np.argmax(none))
    moved = none > 0
    ratio = float(np.max(daw[moved] / none[moved])) if moved.any() else math.nan
    return f"{joint_label(names[k])}: {number(none[k])} -> {number(daw[k])}", number(ratio, never="-")


def arm_table(outcome: Outcomes) -> str:
    """The shipped arm scenarios, none -> daw: the worst joint's overshoot and two-sided peak
    error after release with the largest daw/none ratio over the joints, J summed over the
    joints, and the largest peak |x_c| over the joints."""
    header = [
        "scenario",
        "what happens",
        "overshoot (worst joint)",
        "worst ratio",
        "peak \\|e\\| after release",
        "worst ratio",
        "J",
        "peak \\|x_c\\|",
    ]
    rows, marked_any = [], set()
    for name, what in ARM_SCENARIOS:
        run = outcome(name, None)
        names = run.output_names
        none, daw = run.metrics["none"], run.metrics["daw"]
        marked = set(run.sensitive_rows()) & {"none", "daw"}
        marked_any |= marked
        cells = [name + (f" {SENSITIVE_MARK}" if marked else ""), what]
        for metric in ("overshoot", "peak_error_after_release"):
            cells += _worst(np.asarray(none[metric]), np.asarray(daw[metric]), names)
        cells.append(f"{number(float(np.sum(none['J'])), 2)} -> {number(float(np.sum(daw['J'])), 2)}")
        peaks = [number(float(np.max(row["peak_abs_xc"]))) for row in (none, daw)]
        cells.append(" -> ".join(peaks))
        rows.append(cells)
    return "\n".join(_table(header, rows) + _footnote(marked_any))


def arm_remarks(outcome: Outcomes) -> str:
    """The numbers README's arm section quotes beside its table: panda_push's swing past the
    Panda's range, where DAW's two-sided peak error is larger than none's (ur5_payload,
    panda_step), and J(daw)/J(none) summed over the joints."""
    push = outcome("panda_push", None)
    k = push.output_names.index("panda_joint6")
    upper = float(push.judging.joint_range[k, 1])
    peak = float(np.max(push.result.traces["none"].q[:, k]))
    lines = [
        f"- panda_push without stops: the uncompensated swing carries joint 6 to {number(peak)} rad, past "
        "the "
        f"real Panda's upper limit of {upper:g} rad for "
        f"{number(float(push.metrics['none']['time_at_joint_limit'][k]), 2)} s (`time_at_joint_limit`)."
    ]
    for name in ("ur5_payload", "panda_step"):
        run = outcome(name, None)
        none, daw = (np.asarray(run.metrics[law]["peak_error_after_release"]) for law in ("none", "daw"))
        worse = [
            f"{joint_label(j)} {number(float(daw[i]))} against {number(float(none[i]))} rad "
            f"(+{100 * (daw[i] / none[i] - 1):.2g} %)"
            for i, j in enumerate(run.output_names)
            if daw[i] > none[i]
        ]
        over = np.asarray(run.metrics["daw"]["overshoot"]), np.asarray(run.metrics["none"]["overshoot"])
        lines.append(
            f"- {name}: DAW's two-sided peak error after release is larger than none's on "
            + ("; ".join(worse) if worse else "no joint")
            + f"; its largest overshoot is {number(float(over[0].max()))} rad against none's "
            f"{number(float(over[1].max()))}."
        )
    ratios = []
    for name in ("panda_step", "ur5_payload", "panda_push", "panda_wall"):
        run = outcome(name, None)
        ratio = float(np.sum(run.metrics["daw"]["J"]) / np.sum(run.metrics["none"]["J"]))
        ratios.append(f"{name} {number(ratio, 2)}")
    lines.append("- `J(daw)/J(none)`, J summed over the joints: " + ", ".join(ratios) + ".")
    return "\n".join(lines)


def _largest(run, law: str, metric: str, digits: int = 2) -> str:
    """The largest value of `metric` over `run`'s outputs for row `law`, as the tables show it."""
    return number(float(np.max(run.metrics[law][metric])), digits)


def stops_and_scale(outcome: Outcomes) -> str:
    """What the joint stops and the `scale` policy do on the Panda push: joint 6 striking its stop
    (panda_push_stops against panda_push), and the scaled push (panda_push_scale) against clip."""
    free, stops, scale = (outcome(name, None) for name in ("panda_push", "panda_push_stops",
                                                           "panda_push_scale"))
    k = stops.output_names.index("panda_joint6")
    trace, upper = stops.result.traces["none"], float(stops.judging.joint_range[k, 1])
    beyond = np.flatnonzero((trace.t >= stops.result.release_time) & (trace.q[:, k] > upper))
    strike = "(never after the release)"
    if beyond.size:
        strike = f"at {number(float(trace.qd[beyond[0], k]))} rad/s"
    same = np.array_equal(stops.result.traces["daw"].q, free.result.traces["daw"].q)
    none_stops, none_free = stops.metrics["none"], free.metrics["none"]
    lines = [f"- panda_push_stops: joint 6 of the uncompensated run strikes its stop after the release "
             f"{strike}, goes {number(float(trace.q[:, k].max() - upper), 2)} rad past it and spends "
             f"{number(float(none_stops['time_at_joint_limit'][k]), 2)} s beyond it; its overshoot is "
             f"{number(float(none_stops['overshoot'][k]))} rad instead of "
             f"{number(float(none_free['overshoot'][k]))} without stops. DAW's run is "
             + ("the same to the bit as without stops." if same else "not the same as without stops.")]
    names = scale.output_names
    peaks = np.asarray(scale.metrics["none"]["peak_error_after_release"])
    first, second = np.argsort(peaks)[::-1][:2]
    clip_over = np.asarray(none_free["overshoot"])
    others = max(float(v) for i, v in enumerate(clip_over) if i != k)
    daw = scale.result.traces["daw"]
    swing = float(np.ptp(daw.q[(daw.t >= 1.0) & (daw.t < scale.result.release_time), k]))
    lines.append(
        f"- panda_push_scale (5 s): without compensation {joint_label(names[first])} and "
        f"{joint_label(names[second])} swing {number(float(peaks[first]))} and "
        f"{number(float(peaks[second]))} rad after the release (with clip, over 7 s, joint 6 overshoots "
        f"{number(float(clip_over[k]))} rad and the others at most {number(others, 2)}). DAW keeps every "
        f"joint within {_largest(scale, 'daw', 'peak_error_after_release')} rad after the release "
        f"({_largest(free, 'daw', 'peak_error_after_release')} with clip), overshoot at most "
        f"{_largest(scale, 'daw', 'overshoot')} rad ({_largest(free, 'daw', 'overshoot')} with clip); "
        f"during the push its joint 6 swings over a range of {number(swing, 2)} rad (peak to peak).")
    return "\n".join(lines)


def task_space_table(outcome: Outcomes, name: str = "panda_force_wall") -> str:
    """The task-space force scenario's rows (its own compensators) on the output f_e [N]."""
    run = outcome(name, None)
    k = run.output_names.index("f_e")
    marked = set(run.sensitive_rows())
    header = [
        "compensator",
        "force overshoot after release",
        "peak \\|e\\| of f_e after release",
        "peak \\|x_c\\| of f_e",
        "J of f_e (eq. 12)",
    ]
    rows = [
        [
            _label(label, marked),
            f"{number(float(run.metrics[label]['overshoot'][k]))} N",
            f"{number(float(run.metrics[label]['peak_error_after_release'][k]))} N",
            number(float(run.metrics[label]["peak_abs_xc"][k])),
            number(float(run.metrics[label]["J"][k]), 2),
        ]
        for label in run.result.traces
    ]
    return "\n".join(_table(header, rows) + _footnote(marked))


SIZED_RUNS = (
    ("traces.parquet", "panda_push", False, "`dawr-mj run scenarios/panda_push.yaml`: 7 s at 1 ms, 7 joints"),
    ("traces.parquet", "panda_push", True, "`dawr-mj compare scenarios/panda_push.yaml`"),
    ("traces.parquet", "paper_position", False, "`dawr-mj run scenarios/paper_position.yaml`: 10 s at 1 ms"),
    ("recording.rrd", "panda_push", False, "`dawr-mj run scenarios/panda_push.yaml`, meshes included"),
)
"""(file, scenario, compare?, the command that writes it) for each size the sizes table gives."""


def file_size(outcome, file: str) -> int:
    """The size [bytes] of the file `file` a run of `outcome` writes (traces.parquet or
    recording.rrd), made in memory or in a temporary folder."""
    if file == "traces.parquet":
        from dawr_mj.sim.tables import traces_parquet

        return len(traces_parquet(outcome.result))
    import tempfile
    from pathlib import Path

    from dawr_mj.io.recording import write_recording

    with tempfile.TemporaryDirectory() as folder:
        return write_recording(outcome, Path(folder) / file).stat().st_size


def sizes_table(outcome: Outcomes) -> str:
    """The sizes of the files a run writes (`SIZED_RUNS`), in MB (10^6 bytes) to 0.1 MB: a
    recording's bytes vary by a few kB from run to run (rerun's ids), its size to 0.1 MB does not."""
    from dawr_mj.compensators import COMPENSATORS

    rows = []
    for file, name, compare, command in SIZED_RUNS:
        run = outcome(name, tuple(COMPENSATORS) if compare else None)
        rows_in = len(run.result.traces) + 1
        count = f"{rows_in} rows" if file == "traces.parquet" else f"{rows_in} runs"
        rows.append([f"`{file}`", command, count, f"{file_size(run, file) / 1e6:.1f} MB"])
    return "\n".join(_table(["file", "written by", "rows", "size"], rows))
