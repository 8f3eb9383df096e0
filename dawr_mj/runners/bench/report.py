"""The whole bench as one JSON document (`report`, what `dawr-mj bench --json` prints) and as
a short text (`format_report`)."""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from dawr_mj.runners.bench.common import FULL, Sizes
from dawr_mj.runners.bench.end_to_end import end_to_end
from dawr_mj.runners.bench.floor import FLOOR
from dawr_mj.runners.bench.mujoco_batch import mujoco_batch
from dawr_mj.runners.bench.recording import recording_cost
from dawr_mj.runners.bench.scaling import scaling
from dawr_mj.runners.bench.stages import STAGED_SCENARIOS, stage_times
from dawr_mj.runners.bench.sweeps import SWEEPS, sweep_throughput
from dawr_mj.runners.bench.workloads import measure
from dawr_mj.sim.progress import Progress, announce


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
        "load_average": list(os.getloadavg()),
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
    }


def report(sizes: Sizes = FULL, *, quick: bool = False, progress: Progress | None = None) -> dict:
    """The whole bench; `quick` runs the workloads only. `progress` is told each stage."""
    start = time.perf_counter()
    out = {"machine": machine(), **measure(sizes, progress=progress)}
    if not quick:
        out["scaling"] = scaling(sizes=sizes, progress=progress)
        announce(progress, "MuJoCo batch stepping")
        out["mujoco_batch"] = mujoco_batch(sizes)
        announce(progress, "recording cost (panda_push)")
        out["recording"] = recording_cost(sizes=sizes)
        announce(progress, f"sweep throughput ({', '.join(SWEEPS)}), {sizes.sweep_rounds} rounds")
        out["sweeps"] = sweep_throughput(sizes)
        announce(progress, f"end to end: commands in fresh processes, {sizes.end_to_end_repeats} rounds")
        out["end_to_end"] = end_to_end(sizes=sizes)
        announce(progress, f"stages of `run` ({', '.join(STAGED_SCENARIOS)}), "
                           f"{sizes.end_to_end_repeats} rounds")
        out["stages"] = stage_times(sizes)
    out["load_average_end"] = list(os.getloadavg())
    out["elapsed_s"] = time.perf_counter() - start
    return out


def _met(entry: dict, key: str) -> str:
    target = entry["targets"][key]
    return f"(target <= {target['max']:g}: {'met' if target['met'] else 'MISSED'})"


def _met_bytes(entry: dict) -> str:
    target = entry["targets"]["file_bytes"]
    return f"(target <= {target['max'] / 1e6:g} MB: {'met' if target['met'] else 'MISSED'})"


def format_report(report: dict) -> str:
    """The bench's numbers as a short human-readable report."""
    m = report["machine"]
    load = ", ".join(f"{x:.2f}" for x in m["load_average"])
    lines = [
        f"machine: {m['cpu']} ({m['cores']} cores, load {load}); python {m['python']}, "
        f"mujoco {m['mujoco']}, pinocchio {m['pinocchio']}, numpy {m['numpy']}, numba {m['numba']}",
        f"{report['steps']} steps x {report['repeats']} interleaved repeats, medians; "
        f"floor = {FLOOR} on each workload's own plant",
    ]
    for name, w in report["workloads"].items():
        batch = f"batch of {w['batch']}:"
        lines += [
            f"{name} ({Path(w['scenario']).name}, {w['robot_dof']}-DOF, h = {w['timestep'] * 1e3:g} ms, "
            f"DAW row saturated {100 * w['saturated_fraction']:.0f} % of the steps):",
            f"  {'floor:':<20}{w['floor_us']:8.2f} us per plant-step",
            f"  {'single run + twin:':<20}{w['single_us_per_plant_step']:8.2f} us per plant-step  "
            f"= {w['single_ratio']:5.2f} x floor {_met(w, 'single_ratio')}",
            f"  {batch:<20}{w['batch_us_per_run_step']:8.2f} us per run-step    "
            f"= {w['batch_ratio']:5.2f} x floor {_met(w, 'batch_ratio')}",
        ]
    if "scaling" in report:
        lines.append("scaling (us per run-step, ratio to that arm's floor):")
        lines.append("  dof  batch  floor_us  us/run-step  ratio")
        for row in report["scaling"]:
            lines.append(
                f"  {row['dof']:>3}  {row['batch']:>5}  {row['floor_us']:8.2f}  "
                f"{row['us_per_run_step']:11.2f}  {row['ratio']:5.2f}"
            )
    if "mujoco_batch" in report:
        mb = report["mujoco_batch"]
        lines.append(
            f"MuJoCo stepping, us per row-step (mj_step loop vs mujoco.batch.Batch on "
            f"{mb['threads']} threads and on 1, copies in and out included):"
        )
        lines.append("  workload    rows     loop    batch  batch_1t  speedup  speedup_1t  identical")
        for name, entry in mb["workloads"].items():
            for row in entry["table"]:
                lines.append(
                    f"  {name:<10}  {row['rows']:>4}  {row['loop_us_per_row_step']:7.2f}  "
                    f"{row['batch_us_per_row_step']:7.2f}  {row['batch_1thread_us_per_row_step']:8.2f}  "
                    f"{row['batch_speedup']:7.2f}  {row['batch_1thread_speedup']:10.2f}  {row['identical']}"
                )
    if "recording" in report:
        r = report["recording"]
        lines.append(
            f"recording ({Path(r['scenario']).name}, in process): simulation {r['run_s']:.3f} s, "
            f"recording {r['record_s']:.3f} s = +{100 * r['overhead']:.1f} % of the simulation "
            f"{_met(r, 'overhead')}, the first in the process {r['record_first_s']:.3f} s; "
            f"{r['file_bytes'] / 1e6:.1f} MB {_met_bytes(r)}"
        )
    if "sweeps" in report:
        lines.append("sweeps, whole `run_sweep`s (points/s wall, CPU s per point; medians):")
        for name, entry in report["sweeps"]["sweeps"].items():
            target = entry["targets"]["speedup"]
            lines.append(
                f"  {name} ({entry['points']} points): points as rows {entry['speedup']:.2f} x the points/s "
                f"of one simulation per point on one worker (target >= {target['min']:g}: "
                f"{'met' if target['met'] else 'MISSED'}), CPU {entry['cpu_speedup']:.2f} x; "
                f"tables identical: {entry['identical']}"
            )
            for row in entry["table"]:
                lines.append(f"    {row['workers']} worker{'s' if row['workers'] > 1 else ' '}  "
                             f"{row['batch']:<26}{row['points_per_s']:7.2f} points/s  "
                             f"{row['cpu_s_per_point']:.3f} CPU s/point")
    if "end_to_end" in report:
        e = report["end_to_end"]
        lines += [
            f"end to end `dawr-mj run {Path(e['scenario']).name} --no-rerun`: {e['total_s']:.2f} s = "
            f"imports {e['imports_s']:.2f} s + simulation {e['simulation_s']:.2f} s + "
            f"other {e['other_s']:.2f} s (build, metrics, figures)",
            f"end to end with the recording: {e['with_recording_s']:.2f} s = "
            f"{100 * e['recording_overhead']:+.1f} %",
            f"`dawr-mj compare --no-rerun`: paper_force {e['compare_force_s']:.2f} s, paper_position "
            f"{e['compare_position_s']:.2f} s, ratio {e['compare_ratio']:.2f} {_met(e, 'compare_ratio')}",
        ]
    if "stages" in report:
        lines.append("stages of `dawr-mj run` in a fresh process (s, medians; targets: total <= "
                     "2 x (imports + simulation), imports <= 1 s):")
        for name, entry in report["stages"]["scenarios"].items():
            parts = ", ".join(f"{key[:-2]} {value:.2f}" for key, value in entry.items()
                              if key.endswith("_s") and key != "total_s")
            lines.append(f"  {name}: total {entry['total_s']:.2f} = {parts}; "
                         f"total / (imports + simulation) {entry['total_over_work']:.2f} "
                         f"{_met(entry, 'total_over_work')}, imports {_met(entry, 'imports_s')}")
    lines.append(f"bench took {report['elapsed_s']:.0f} s")
    return "\n".join(lines)
