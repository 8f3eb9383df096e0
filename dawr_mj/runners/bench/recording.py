"""`recording`: what writing a scenario's recording costs in process, and its file's size."""

from __future__ import annotations

import statistics
from pathlib import Path

from dawr_mj.runners.bench.common import FULL, SCENARIOS, Sizes, targets_met
from dawr_mj.spec.loading import load_scenario

RECORDING_OVERHEAD_TARGET = 0.15  # writing panda_push's recording / its simulation, in one process
RECORDING_BYTES_TARGET = 10e6  # [bytes] panda_push's recording.rrd


def recording_cost(scenario: Path = SCENARIOS / "panda_push.yaml", sizes: Sizes = FULL) -> dict:
    """Median run time and recording time of one scenario (all its compensators and the twin),
    the file's size, and both against their targets (`RECORDING_OVERHEAD_TARGET`, `_BYTES_TARGET`)."""
    from dawr_mj.io.recording import measure_overhead
    from dawr_mj.runners.run import run_scenario

    outcome = run_scenario(load_scenario(scenario, list(sizes.overrides)))
    # the first recording of a process also pays rerun's start-up (what one `dawr-mj run` pays);
    # the median of the later ones is the steady cost (what each run of a sweep or study pays)
    first, *samples = [measure_overhead(outcome) for _ in range(1 + max(1, sizes.repeats // 2))]
    run_s = statistics.median(s.run_seconds for s in samples)
    record_s = statistics.median(s.recording_seconds for s in samples)
    values = {"overhead": record_s / run_s, "file_bytes": samples[0].file_bytes}
    return {
        "scenario": str(scenario),
        "run_s": run_s,
        "record_s": record_s,
        "record_first_s": first.recording_seconds,
        **values,
        "targets": targets_met(
            values, {"overhead": RECORDING_OVERHEAD_TARGET, "file_bytes": RECORDING_BYTES_TARGET}
        ),
    }
