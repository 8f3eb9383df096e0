"""`dawr-mj bench`: the closed loop's cost per step against the compiled floor, in one process.

The floor is what the compiled libraries cost anyway, per plant-step: one `mujoco.mj_step` plus
Pinocchio's `M` (crba) and nonlinear effects (C qd + G) on the same model. Everything is timed
in this process, after a warm-up, `repeats` times; medians are reported, and ratios are taken
between medians of one run of this command (absolute times on a shared machine mean little).

- `single_ratio`: one saturated run with DAW and its unsaturated twin (two plant-steps per
  time step), time per plant-step / floor. `single_step_ratio` is the same per time step.
- `batch_ratio`: a batch of `batch` rows (DAW rows and one twin), time per run-step / floor.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from dawr_mj import loop
from dawr_mj.build import Experiment, build
from dawr_mj.conventions import TWIN
from dawr_mj.plant import compile_plant
from dawr_mj.scenario import load_scenario, read_yaml, validate_scenario

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENARIO = ROOT / "scenarios" / "bench_panda.yaml"


def _median_time(fn, repeats: int) -> float:
    fn()  # warm-up: JIT compilation, caches, first-touch of buffers
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def floor_loop(exp: Experiment, steps: int) -> None:
    """The bare loop the ratios are taken against: mj_step + crba + nonLinearEffects."""
    model = compile_plant(exp.plant, saturated=True)
    data = mujoco.MjData(model)
    data.qpos[:] = exp.q0
    pm, pd = exp.model.model, exp.model.data
    for _ in range(steps):
        mujoco.mj_step(model, data)
        pin.crba(pm, pd, data.qpos)
        pin.nonLinearEffects(pm, pd, data.qpos, data.qvel)


def _with_steps(exp: Experiment, steps: int) -> Experiment:
    """The same experiment cut to `steps` plant steps."""
    return dataclasses.replace(exp, steps=steps)


def measure(
    scenario: Path = DEFAULT_SCENARIO, *, steps: int = 2000, repeats: int = 5, batch: int = 16
) -> dict:
    """All the loop timings on one scenario's robot; see the module docstring for the keys."""
    exp = _with_steps(build(load_scenario(scenario)), steps)
    floor = _median_time(lambda: floor_loop(exp, steps), repeats) / steps
    single = _median_time(lambda: loop.run_rows(exp, ["daw", TWIN], [True, False]), repeats) / steps
    rows = ["daw"] * (batch - 1) + [TWIN]
    batched = (
        _median_time(lambda: loop.run_rows(exp, rows, [True] * (batch - 1) + [False]), repeats) / steps
    )
    us = 1e6
    return {
        "scenario": str(scenario),
        "robot_dof": exp.model.nv,
        "steps": steps,
        "repeats": repeats,
        "batch": batch,
        "floor_us": floor * us,
        "single_us_per_step": single * us,
        "single_us_per_plant_step": single / 2 * us,
        "single_ratio": single / 2 / floor,
        "single_step_ratio": single / floor,
        "batch_us_per_run_step": batched / batch * us,
        "batch_ratio": batched / batch / floor,
    }


def _panda_with(dof: int, scenario: Path) -> Experiment:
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
    scenario: Path = DEFAULT_SCENARIO,
    *,
    dofs=(1, 2, 6, 7),
    batches=(1, 4, 16, 64),
    steps: int = 1000,
    repeats: int = 3,
) -> list[dict]:
    """Per run-step cost and its ratio to that arm's floor, by joint count and batch size.

    The arms are the bench Panda with joints locked from the tip down, so only the joint count
    changes. A batch of b > 1 is b - 1 DAW rows and the twin; b = 1 is one DAW row alone.
    """
    table = []
    for dof in dofs:
        exp = _with_steps(_panda_with(dof, scenario), steps)
        floor = _median_time(lambda exp=exp: floor_loop(exp, steps), repeats) / steps
        for b in batches:
            rows = ["daw"] * (b - 1) + [TWIN] if b > 1 else ["daw"]
            sat = [True] * (b - 1) + [False] if b > 1 else [True]
            t = _median_time(lambda exp=exp, rows=rows, sat=sat: loop.run_rows(exp, rows, sat), repeats)
            t /= steps
            table.append(
                {
                    "dof": dof,
                    "batch": len(rows),
                    "floor_us": floor * 1e6,
                    "us_per_run_step": t / len(rows) * 1e6,
                    "ratio": t / len(rows) / floor,
                }
            )
    return table


def recording_cost(scenario: Path = DEFAULT_SCENARIO, *, repeats: int = 3) -> dict:
    """Median run time and recording time of one scenario (all its compensators and the twin)."""
    from dawr_mj.recording import measure_overhead
    from dawr_mj.run import run_scenario

    outcome = run_scenario(load_scenario(scenario))
    samples = [measure_overhead(outcome) for _ in range(repeats)]
    run_s = statistics.median(s.run_seconds for s in samples)
    record_s = statistics.median(s.recording_seconds for s in samples)
    return {
        "scenario": str(scenario),
        "run_s": run_s,
        "record_s": record_s,
        "overhead": record_s / run_s,
        "file_bytes": samples[0].file_bytes,
    }


def _wall_time(command: list[str], repeats: int) -> float:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}

    def once() -> None:
        subprocess.run(command, env=env, check=True, capture_output=True)

    return _median_time(once, repeats)


def end_to_end(scenario: Path, *, repeats: int = 3) -> dict:
    """Wall time of `dawr-mj run SCENARIO` in fresh processes: with and without the recording,
    and the `--no-rerun` run split into imports, simulation and the rest (build, metrics, figures).
    """
    imports = "import dawr_mj.cli, dawr_mj.run, dawr_mj.scenario, dawr_mj.table"
    with tempfile.TemporaryDirectory() as out:
        run = [sys.executable, "-m", "dawr_mj", "run", str(scenario)]
        import_s = _wall_time([sys.executable, "-c", imports], repeats)
        total_s = _wall_time([*run, "--no-rerun", "--out", f"{out}/plain"], repeats)
        with_recording_s = _wall_time([*run, "--out", f"{out}/recorded"], repeats)
    exp = build(load_scenario(scenario))
    names = exp.scenario.compensator_names
    sim_s = _median_time(lambda: loop.run_rows(exp, [*names, TWIN], [True] * len(names) + [False]), 1)
    return {
        "scenario": str(scenario),
        "total_s": total_s,
        "imports_s": import_s,
        "simulation_s": sim_s,
        "other_s": max(0.0, total_s - import_s - sim_s),
        "with_recording_s": with_recording_s,
        "recording_overhead": with_recording_s / total_s - 1.0,
    }


def machine() -> dict:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
    }


def format_report(report: dict) -> str:
    """The bench's numbers as a short human-readable report."""
    m = report["machine"]
    lines = [
        f"machine: {m['cpu']} ({m['cores']} cores); python {m['python']}, mujoco {m['mujoco']}, "
        f"pinocchio {m['pinocchio']}, numpy {m['numpy']}, numba {m['numba']}",
        f"robot: {report['robot_dof']}-DOF ({report['scenario']}); {report['steps']} steps x "
        f"{report['repeats']} repeats, medians",
        f"floor (mj_step + crba + nonLinearEffects): {report['floor_us']:.2f} us per plant-step",
        f"single run + twin:  {report['single_us_per_plant_step']:.2f} us per plant-step  "
        f"= {report['single_ratio']:.2f} x floor  ({report['single_us_per_step']:.2f} us per time step "
        f"= {report['single_step_ratio']:.2f} x)",
        f"batch of {report['batch']}:       {report['batch_us_per_run_step']:.2f} us per run-step    "
        f"= {report['batch_ratio']:.2f} x floor",
    ]
    if "recording" in report:
        r = report["recording"]
        lines.append(
            f"recording ({Path(r['scenario']).name}, in process): simulation {r['run_s']:.3f} s, "
            f"recording {r['record_s']:.3f} s = +{100 * r['overhead']:.1f} % of the simulation"
        )
    if "scaling" in report:
        lines.append("scaling (us per run-step, ratio to that arm's floor):")
        lines.append("  dof  batch  floor_us  us/run-step  ratio")
        for row in report["scaling"]:
            lines.append(
                f"  {row['dof']:>3}  {row['batch']:>5}  {row['floor_us']:8.2f}  "
                f"{row['us_per_run_step']:11.2f}  {row['ratio']:5.2f}"
            )
    if "end_to_end" in report:
        e = report["end_to_end"]
        lines.append(
            f"end to end `dawr-mj run {Path(e['scenario']).name} --no-rerun`: {e['total_s']:.2f} s = "
            f"imports {e['imports_s']:.2f} s + simulation {e['simulation_s']:.2f} s + "
            f"other {e['other_s']:.2f} s (build, metrics, figures)"
        )
        lines.append(
            f"end to end with the recording: {e['with_recording_s']:.2f} s = "
            f"+{100 * e['recording_overhead']:.1f} %"
        )
    return "\n".join(lines)
