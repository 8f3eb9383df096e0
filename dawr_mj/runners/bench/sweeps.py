"""`sweeps`: the throughput of whole sweeps, one simulation per point against points as rows of one."""

from __future__ import annotations

import json
import statistics
import tempfile
from pathlib import Path

from dawr_mj.runners.bench.common import FULL, SCENARIOS, Sizes

SWEEPS = {
    "uncertainty_position": (SCENARIOS / "sweeps" / "uncertainty_position.yaml", 5.0),
    "uncertainty_lugre": (SCENARIOS / "sweeps" / "uncertainty_lugre.yaml", 10.0),
}
"""The sweeps whose throughput `sweep_throughput` measures, each with its target: points/s with
points as rows of one simulation over points/s with one simulation per point, on one worker."""


def sweep_throughput(sizes: Sizes = FULL) -> dict:
    """Points per second of whole sweeps (`run_sweep`, local workers, results written, figure
    drawn), with one simulation per point (`batch=1`, as before points became rows) and with
    points as rows, on 1 and 2 workers; interleaved rounds, medians of the wall time and of the
    workers' CPU time per point. `speedup` is the batched points/s over the per-point points/s on
    one worker, judged against each sweep's target (`SWEEPS`); `identical` says whether the two
    tables have the same bytes."""
    from dawr_mj.runners.sweep.runner import run_sweep
    from dawr_mj.runners.sweep.spec import load_sweep

    found = {}
    with tempfile.TemporaryDirectory() as scratch:
        for name, (path, target) in SWEEPS.items():
            spec = load_sweep(path)
            runs: dict[tuple[int, int | None], list] = {}
            for round_ in range(sizes.sweep_rounds):
                for workers in sizes.sweep_workers:
                    for batch in (1, None):
                        out = Path(scratch) / f"{name}-{workers}-{batch}-{round_}"
                        report = run_sweep(spec, out=out, workers=workers, batch=batch, progress=False,
                                           limit=sizes.sweep_limit, overrides=sizes.sweep_set)
                        timing = json.loads((out / "timing.json").read_text(encoding="utf-8"))
                        runs.setdefault((workers, batch), []).append(
                            (report.runs_per_second, timing["cpu_seconds_per_run"],
                             (out / "results.parquet").read_bytes()))
            table = [
                {"workers": workers, "batch": "one point per simulation" if batch == 1 else "points as rows",
                 "points_per_s": statistics.median(r[0] for r in samples),
                 "cpu_s_per_point": statistics.median(r[1] for r in samples)}
                for (workers, batch), samples in runs.items()
            ]
            one = {row["batch"]: row for row in table if row["workers"] == sizes.sweep_workers[0]}
            speedup = one["points as rows"]["points_per_s"] / one["one point per simulation"]["points_per_s"]
            tables = {samples[0][2] for samples in runs.values()}
            found[name] = {
                "spec": str(path), "points": len(spec.points()[: sizes.sweep_limit]), "table": table,
                "speedup": speedup,
                "cpu_speedup": one["one point per simulation"]["cpu_s_per_point"]
                / one["points as rows"]["cpu_s_per_point"],
                "identical": len(tables) == 1,
                "targets": {"speedup": {"min": target, "met": bool(speedup >= target)}},
            }
    return {"rounds": sizes.sweep_rounds, "sweeps": found}
