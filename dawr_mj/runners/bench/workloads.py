"""The workloads (`joint`, `wall_force`, `task_force`): each one's floor, `single_ratio` and
`batch_ratio`, timed interleaved; the `joint` workload's are the report's top-level keys."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dawr_mj.analysis.metrics import clamped_steps
from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import rows_of
from dawr_mj.runners.bench.common import (
    FULL,
    WORKLOADS,
    Sizes,
    daw_rows,
    interleaved_medians,
    targets_met,
    with_steps,
)
from dawr_mj.runners.bench.floor import FLOOR, Floor
from dawr_mj.sim.loop import run_rows
from dawr_mj.sim.progress import Progress, announce
from dawr_mj.sim.trace import GIB, Trace, budget_text, memory_budget, trace_bytes
from dawr_mj.spec.loading import load_scenario

WORKLOAD_OVERRIDES = {"wall_force": ("disturbances.0.start=0.05",)}
"""Moves a workload's saturation into the timed window: the slider's 98 N push starts at 1 s, after
the first 2000 steps of 0.1 ms, so without this nothing would clamp there (no M^-1 solves)."""
TARGETS = {
    "joint": {"single_ratio": 2.5, "batch_ratio": 1.5},
    "wall_force": {"single_ratio": 4.0, "batch_ratio": 1.5},
    "task_force": {"single_ratio": 6.0, "batch_ratio": 1.5},
}
"""Each workload's most `single_ratio` and `batch_ratio` (the performance issue's table): the
wall-force and task-space outputs have work per step of their own (the wall's force sensor, the
task Jacobians), which a single run of two rows cannot spread."""


def _saturated_fraction(trace: Trace, effort_limit: np.ndarray) -> float:
    """Fraction of the steps in which some actuator of the row clamped (as the metrics count it)."""
    if not len(trace.u):
        return 0.0
    return float(clamped_steps(trace, effort_limit).any(axis=1).mean())


def workload(
    scenario: Path, *, steps: int, repeats: int, batch: int, overrides: tuple[str, ...] = (),
    targets: dict[str, float] = TARGETS["joint"],
) -> dict:
    """One workload's entry: its floor and the loop under test, timed interleaved, against `targets`."""
    exp = with_steps(build(load_scenario(scenario, list(overrides))), steps)
    floor = Floor(exp, steps)
    single_rows, batch_rows = daw_rows(2), daw_rows(batch)
    last: list[list[Trace]] = []

    def single() -> None:
        last[:] = [run_rows(rows_of(exp, *single_rows))]

    def batched() -> None:
        run_rows(rows_of(exp, *batch_rows))

    medians = interleaved_medians(
        [("floor", floor), ("single", single), ("floor", floor), ("batch", batched)], repeats
    )
    floor_s, single_s, batch_s = (medians[key] / steps for key in ("floor", "single", "batch"))
    us = 1e6
    ratios = {"single_ratio": single_s / 2 / floor_s, "batch_ratio": batch_s / batch / floor_s}
    return {
        "scenario": str(scenario),
        "overrides": list(overrides),
        "robot_dof": exp.model.nv,
        "timestep": exp.timestep,
        "steps": steps,
        "simulated_s": steps * exp.timestep,
        "repeats": repeats,
        "batch": batch,
        "floor": FLOOR,
        "saturated_fraction": _saturated_fraction(last[0][0], exp.plant.effort_limit),
        "floor_us": floor_s * us,
        "single_us_per_step": single_s * us,
        "single_us_per_plant_step": single_s / 2 * us,
        "single_ratio": ratios["single_ratio"],
        "single_step_ratio": single_s / floor_s,
        "batch_us_per_run_step": batch_s / batch * us,
        "batch_ratio": ratios["batch_ratio"],
        "targets": targets_met(ratios, targets),
    }


def too_large(sizes: Sizes) -> str | None:
    """Why the workloads' timed runs cannot be had, or None: their largest, the batch of
    `sizes.batch` rows of `sizes.steps` steps, would need more memory for its traces than runs
    and sweeps may take (`trace.trace_bytes` against `trace.memory_budget`). Checked before any
    row is made: a huge `--batch` or `--steps` is refused at once, not met by a MemoryError."""
    budget = memory_budget()
    for name, path in WORKLOADS.items():
        exp = build(load_scenario(path, list(WORKLOAD_OVERRIDES.get(name, ()))))
        nv, m, measured = exp.model.nv, len(exp.output.names), not exp.scenario.sensing.is_exact
        row_step = trace_bytes(1, 1, nv, m, measured=measured)
        need = row_step * sizes.steps * sizes.batch
        if need <= budget:
            continue
        most_rows = int(budget // (row_step * sizes.steps))
        flag, value, allowed = (
            ("--batch", sizes.batch, f"at --steps {sizes.steps}, --batch from 2 to {most_rows}")
            if most_rows >= 2
            else ("--steps", sizes.steps, f"--steps at most {int(budget // (row_step * 2))} (with --batch 2)")
        )
        return (
            f"{flag} {value}: the {name} workload's batch of {sizes.batch} rows x {sizes.steps} steps "
            f"({path.name}, {nv} joints) would need about {need / GIB:.3g} GiB of traces, above "
            f"{budget_text(budget)}; {allowed}"
        )
    return None


def measure(sizes: Sizes = FULL, *, progress: Progress | None = None) -> dict:
    """The `joint` workload's keys at the top level, and `workloads` with all three; `progress`
    is told each workload as it starts."""
    workloads = {}
    for name, path in WORKLOADS.items():
        announce(progress, f"workload {name} ({path.name}, {sizes.repeats} rounds of {sizes.steps} steps)")
        workloads[name] = workload(
            path,
            steps=sizes.steps,
            repeats=sizes.repeats,
            batch=sizes.batch,
            overrides=WORKLOAD_OVERRIDES.get(name, ()),
            targets=TARGETS[name],
        )
    return {**workloads["joint"], "workloads": workloads}
