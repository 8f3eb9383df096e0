"""`scaling`: the loop's cost by joint count and batch size, each arm against its own floor."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import rows_of
from dawr_mj.runners.bench.common import (
    DEFAULT_SCENARIO,
    FULL,
    Sizes,
    daw_rows,
    interleaved_medians,
    with_steps,
)
from dawr_mj.runners.bench.floor import Floor
from dawr_mj.sim.experiment import Experiment
from dawr_mj.sim.loop import run_rows
from dawr_mj.sim.progress import Progress, announce
from dawr_mj.spec.documents import read_yaml
from dawr_mj.spec.loading import validate_scenario


def panda_with(dof: int, scenario: Path) -> Experiment:
    """The bench scenario's Panda with all but its first `dof` joints locked at their start."""
    doc = read_yaml(scenario)
    q0 = list(doc["robot"]["initial_q"])
    doc["robot"]["locked"] = {f"panda_joint{j + 1}": q0[j] for j in range(dof, 7)}
    doc["robot"]["locked"].update({"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0})
    doc["robot"]["initial_q"] = q0[:dof]
    for move in doc["reference"]["moves"]:
        move["to"] = move["to"][:dof]
    return build(validate_scenario(doc, file=str(scenario)))


def scaling(
    scenario: Path = DEFAULT_SCENARIO, sizes: Sizes = FULL, *, progress: Progress | None = None
) -> list[dict]:
    """Per run-step cost and its ratio to that arm's floor, by joint count and batch size.

    The arms are the bench Panda with joints locked from the tip down, so only the joint count
    changes. A batch of b > 1 is b - 1 DAW rows and the twin; b = 1 is one DAW row alone. Each
    batch is timed interleaved with the arm's floor.
    """
    steps, table = sizes.scaling_steps, []
    for dof in sizes.scaling_dofs:
        announce(progress, f"scaling: {dof} joints, batches of {', '.join(map(str, sizes.scaling_batches))}")
        exp = with_steps(panda_with(dof, scenario), steps)
        floor = Floor(exp, steps)
        schedule: list[tuple[str, Callable[[], object]]] = []
        for b in sizes.scaling_batches:
            rows = daw_rows(b)
            batch = lambda rows=rows, exp=exp: run_rows(rows_of(exp, *rows))  # noqa: E731
            schedule += [("floor", floor), (f"batch {b}", batch)]
        medians = interleaved_medians(schedule, sizes.repeats)
        floor_s = medians["floor"] / steps
        for b in sizes.scaling_batches:
            per_run_step = medians[f"batch {b}"] / steps / b
            table.append(
                {
                    "dof": dof,
                    "batch": b,
                    "floor_us": floor_s * 1e6,
                    "us_per_run_step": per_run_step * 1e6,
                    "ratio": per_run_step / floor_s,
                }
            )
    return table
