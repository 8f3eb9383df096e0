"""`end_to_end`: wall times of whole commands in fresh processes (imports, `run` with and without
its recording, the `compare` ratio)."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import rows_of
from dawr_mj.conventions import TWIN
from dawr_mj.runners.bench.common import FULL, ROOT, SCENARIOS, Sizes, interleaved_medians, targets_met
from dawr_mj.sim.loop import run_rows
from dawr_mj.spec.loading import load_scenario

COMPARE_TARGET = 3.0  # `compare paper_force` / `compare paper_position`, wall time


def _process(command: list[str]) -> Callable[[], None]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return lambda: subprocess.run(command, env=env, check=True, capture_output=True)


def end_to_end(scenario: Path = SCENARIOS / "paper_position.yaml", sizes: Sizes = FULL) -> dict:
    """Wall times of whole commands in fresh processes, interleaved, no warm-up (the in-process
    sections have filled the caches): `dawr-mj run SCENARIO` with and without the recording, the
    `--no-rerun` run split into imports, simulation and the rest (build, metrics, figures), and
    `dawr-mj compare --no-rerun` of the paper's force and position scenarios, and their ratio.
    """
    imports = ("import dawr_mj.runners.cli, dawr_mj.runners.run, dawr_mj.spec.loading, "
               "dawr_mj.io.terminal_table")
    sets = [arg for o in sizes.overrides for arg in ("--set", o)]
    cli = [sys.executable, "-m", "dawr_mj"]
    with tempfile.TemporaryDirectory() as out:
        schedule = [
            ("imports", _process([sys.executable, "-c", imports])),
            ("run", _process([*cli, "run", str(scenario), *sets, "--no-rerun", "--out", f"{out}/plain"])),
            ("recorded", _process([*cli, "run", str(scenario), *sets, "--out", f"{out}/recorded"])),
        ]
        for name in ("paper_force", "paper_position"):
            command = [*cli, "compare", str(SCENARIOS / f"{name}.yaml"), *sets, "--no-rerun"]
            schedule.append((name, _process([*command, "--out", f"{out}/compare_{name}"])))
        medians = interleaved_medians(schedule, sizes.end_to_end_repeats, warmup=False)
    exp = build(load_scenario(scenario, list(sizes.overrides)))
    names = exp.scenario.compensator_names
    rows = [*names, TWIN], [True] * len(names) + [False]
    sim_s = interleaved_medians([("simulation", lambda: run_rows(rows_of(exp, *rows)))], 1)["simulation"]
    ratio = medians["paper_force"] / medians["paper_position"]
    return {
        "scenario": str(scenario),
        "repeats": sizes.end_to_end_repeats,
        "total_s": medians["run"],
        "imports_s": medians["imports"],
        "simulation_s": sim_s,
        "other_s": max(0.0, medians["run"] - medians["imports"] - sim_s),
        "with_recording_s": medians["recorded"],
        "recording_overhead": medians["recorded"] / medians["run"] - 1.0,
        "compare_force_s": medians["paper_force"],
        "compare_position_s": medians["paper_position"],
        "compare_ratio": ratio,
        "targets": targets_met({"compare_ratio": ratio}, {"compare_ratio": COMPARE_TARGET}),
    }
