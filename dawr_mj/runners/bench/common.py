"""What the benchmarks share: the scenarios they time, how much they run (`Sizes`), the
interleaved timing, the rows of a timed batch and the targets' verdicts."""

from __future__ import annotations

import dataclasses
import statistics
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from dawr_mj.conventions import TWIN
from dawr_mj.sim.experiment import Experiment

ROOT = Path(__file__).resolve().parents[3]  # the checkout: dawr_mj/runners/bench/ is three below it
SCENARIOS = ROOT / "scenarios"
DEFAULT_SCENARIO = SCENARIOS / "bench_panda.yaml"
WORKLOADS = {
    "joint": DEFAULT_SCENARIO,
    "wall_force": SCENARIOS / "paper_force.yaml",
    "task_force": SCENARIOS / "panda_force_wall.yaml",
}


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much the bench runs; `FULL` and `QUICK` are the command's, tests pass smaller ones."""

    steps: int = 2000  # plant steps of each workload's timed runs
    repeats: int = 5  # interleaved rounds; medians
    batch: int = 16
    scaling_dofs: tuple[int, ...] = (1, 2, 6, 7)
    scaling_batches: tuple[int, ...] = (1, 4, 16, 64)
    scaling_steps: int = 1000
    mujoco_rows: tuple[int, ...] = (2, 16, 64)
    mujoco_steps: int = 1000
    end_to_end_repeats: int = 3
    overrides: tuple[str, ...] = ()  # `--set` for the recording's and end-to-end runs' scenarios
    sweep_workers: tuple[int, ...] = (1, 2)
    sweep_rounds: int = 2  # interleaved rounds of the sweep throughput; medians
    sweep_limit: int | None = None  # the sweeps' first N points only (tests); None: every point
    sweep_set: tuple[str, ...] = ()  # `--set` for the sweeps' base scenario (tests)


FULL = Sizes()
QUICK = Sizes(steps=500, repeats=3)


def interleaved_medians(
    schedule: Sequence[tuple[str, Callable[[], object]]], repeats: int, *, warmup: bool = True
) -> dict[str, float]:
    """Median seconds per name of `schedule`'s callables, timed in turn.

    With `warmup`, each name's callable runs once first (JIT compilation, caches, first touch of
    buffers); then `repeats` rounds each run the whole schedule in its order. A name listed
    several times (the floor between loops) pools its samples.
    """
    if warmup:
        for fn in dict(schedule).values():
            fn()
    samples: dict[str, list[float]] = {name: [] for name, _ in schedule}
    for _ in range(repeats):
        for name, fn in schedule:
            start = time.perf_counter()
            fn()
            samples[name].append(time.perf_counter() - start)
    return {name: statistics.median(s) for name, s in samples.items()}


def with_steps(exp: Experiment, steps: int) -> Experiment:
    """The same experiment cut to `steps` plant steps."""
    return dataclasses.replace(exp, steps=steps)


def daw_rows(batch: int) -> tuple[list[str], list[bool]]:
    """`batch - 1` DAW rows and the twin; a batch of 1 is one DAW row alone."""
    if batch == 1:
        return ["daw"], [True]
    return ["daw"] * (batch - 1) + [TWIN], [True] * (batch - 1) + [False]


def targets_met(values: dict[str, float], targets: dict[str, float]) -> dict[str, dict]:
    """Each target's limit and whether its value is within it (at most the limit)."""
    return {key: {"max": limit, "met": bool(values[key] <= limit)} for key, limit in targets.items()}
