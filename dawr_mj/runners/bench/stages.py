"""`stages`: where the wall time of one `dawr-mj run` goes, stage by stage, in fresh processes.

Each measurement is a fresh interpreter running this module (`python -m
dawr_mj.runners.bench.stages SCENARIO OUT [--set ...]`): it imports what `dawr-mj run` imports
before it builds, then does what the command does (read the scenario, build, simulate with the
sensitivity rows, the metrics, and `write_outputs`: metrics.json, traces.parquet, the figures,
run_info.json, the recording, report.html) with a `StageClock` as its progress, and prints the
seconds of each stage as JSON. The stages are the ones a terminal shows (`sim.progress`); the
simulation starts at the loop's first progress report, 1/`PROGRESS_UPDATES` into it, as the
terminal's bar does. An import a stage makes lazily (rerun in the recording, matplotlib in the
figures) counts in that stage. `interpreter_s` is the rest of the process's wall time: Python's
start and exit, outside what the process can time itself (the child ends as `dawr-mj` does,
without the interpreter's teardown: `runners.lifetime.exit_skipping_teardown`).

`stage_times` runs paper_position and panda_push in turn, `end_to_end_repeats` rounds, and takes
each stage's median; the targets (issue: a run costs its simulation) are `total_s <= 2 x (imports_s +
simulation_s)` and `imports_s <= 1.0` for each.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_STARTED = time.perf_counter()  # a child's imports are timed from here: import nothing heavy above
STAGED_SCENARIOS = ("paper_position", "panda_push")
TOTAL_OVER_WORK_TARGET = 2.0  # a run's wall time / (its imports + its simulation)
IMPORTS_TARGET = 1.0  # [s] what `dawr-mj run` imports before it builds


class StageClock:
    """A `Progress` that keeps the wall time of each stage (`times`, seconds by stage name: the
    text before any " (" detail, dots as underscores: "figures (4 PNG)" is "figures",
    "traces.parquet" "traces_parquet"), and of the simulation (from its
    first `simulated` call to the next stage). `clock` is `time.perf_counter` unless a test says."""

    def __init__(self, clock=time.perf_counter):
        self.times: dict[str, float] = {}
        self._clock = clock
        self._open: str | None = None
        self._since = 0.0

    def simulated(self, t: float) -> None:
        if self._open != "simulation":
            self._switch("simulation")

    def stage(self, text: str) -> None:
        self._switch(text.split(" (", 1)[0])

    def close(self) -> None:
        self._switch(None)

    def _switch(self, name: str | None) -> None:
        now = self._clock()
        if self._open is not None:
            key = self._open.replace(".", "_")  # "traces.parquet": traces_parquet, a JSON-friendly key
            self.times[key] = self.times.get(key, 0.0) + now - self._since
        self._open, self._since = name, now


def measure_one(scenario: Path, out: Path, overrides: list[str]) -> dict:
    """One run's stages in this process, as the module docstring says (this process must be
    fresh, and this module its first, for `imports_s` to mean anything)."""
    from dawr_mj.artifacts import require_output_folder
    from dawr_mj.builders.experiment import build
    from dawr_mj.io.figures.options import FigureOptions
    from dawr_mj.io.run_folder import RunFolder
    from dawr_mj.runners.run import run_experiment, run_info, utc_now, write_outputs
    from dawr_mj.spec.loading import load_scenario

    clock = StageClock()
    imports_s = time.perf_counter() - _STARTED
    clock.stage("read")
    spec = load_scenario(scenario, overrides)
    require_output_folder(out)
    clock.stage("build")
    experiment = build(spec)
    outcome = run_experiment(experiment, progress=clock, sensitivity=True)
    info = run_info(spec, command=["bench", "stages", str(scenario)], started=utc_now(), overrides=overrides)
    with RunFolder(out) as folder:
        clock.stage("metrics.json")
        write_outputs(outcome, folder, info=info, progress=clock, figures=FigureOptions(),
                      figure_workers=None)  # as the command does
    clock.close()
    return {"imports_s": imports_s, **{f"{name}_s": seconds for name, seconds in clock.times.items()}}


def _child(scenario: Path, out: Path, overrides: list[str]) -> tuple[float, dict]:
    """The process's wall time and the stages it measured."""
    from dawr_mj.runners.bench.common import ROOT

    sets = [arg for o in overrides for arg in ("--set", o)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    start = time.perf_counter()
    command = [sys.executable, "-m", "dawr_mj.runners.bench.stages", str(scenario), str(out), *sets]
    proc = subprocess.run(command, env=env, check=True, capture_output=True, text=True)
    return time.perf_counter() - start, json.loads(proc.stdout)


def stage_times(sizes=None, scenarios: tuple[str, ...] = STAGED_SCENARIOS) -> dict:
    """Each scenario's median stage times (see the module docstring) and its target; `sizes`
    (`bench.common.Sizes`, default `FULL`) gives the rounds and the scenarios' overrides."""
    from dawr_mj.runners.bench.common import FULL, SCENARIOS, targets_met

    sizes = sizes or FULL
    samples: dict[str, list[dict]] = {name: [] for name in scenarios}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(sizes.end_to_end_repeats):
            for name in scenarios:  # interleaved: the machine's load moves both alike
                scenario, out = SCENARIOS / f"{name}.yaml", Path(tmp) / f"{name}_{r}"
                total, stages = _child(scenario, out, list(sizes.overrides))
                samples[name].append({"total_s": total, **stages,
                                      "interpreter_s": max(0.0, total - sum(stages.values()))})
    out = {}
    for name, runs in samples.items():
        keys = list(dict.fromkeys(key for run in runs for key in run))
        entry = {key: statistics.median(run.get(key, 0.0) for run in runs) for key in keys}
        work = entry["imports_s"] + entry.get("simulation_s", 0.0)
        entry["total_over_work"] = entry["total_s"] / work
        measured = {"total_over_work": entry["total_over_work"], "imports_s": entry["imports_s"]}
        entry["targets"] = targets_met(measured, {"total_over_work": TOTAL_OVER_WORK_TARGET,
                                                  "imports_s": IMPORTS_TARGET})
        out[name] = entry
    return {"repeats": sizes.end_to_end_repeats, "overrides": list(sizes.overrides), "scenarios": out}


def main(argv: list[str]) -> int:
    scenario, out, *rest = argv
    overrides = [value for flag, value in zip(rest[::2], rest[1::2], strict=True) if flag == "--set"]
    print(json.dumps(measure_one(Path(scenario), Path(out), overrides)))
    return 0


if __name__ == "__main__":  # started and ended as `dawr-mj` is, so that the times are its
    from dawr_mj.runners.lifetime import exit_skipping_teardown, prepare_process

    prepare_process()
    exit_skipping_teardown(main(sys.argv[1:]))
