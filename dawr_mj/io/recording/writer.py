"""Writing a finished scenario's recording, and measuring what that costs."""

from __future__ import annotations

import tempfile
import time
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import rerun as rr

from dawr_mj.artifacts import replacing
from dawr_mj.builders.rows import simulate
from dawr_mj.conventions import TWIN
from dawr_mj.io.recording.blueprint import build_blueprint
from dawr_mj.io.recording.info import info_markdown
from dawr_mj.io.recording.layout import RecordingLayout
from dawr_mj.io.recording.scene import VIEW_PERIOD, SceneGeometry, log_scene
from dawr_mj.io.recording.signals import SERIES_TOLERANCE, log_events, log_signals
from dawr_mj.io.recording.viewer_urdf import tinted, viewer_urdf
from dawr_mj.io.rrd_file import APPLICATION_ID, RECORDING_FILE

if TYPE_CHECKING:
    from dawr_mj.analysis.outcome import ScenarioOutcome


def write_recording(
    outcome: ScenarioOutcome,
    path: Path,
    *,
    view_period: float = VIEW_PERIOD,
    tolerance: float = SERIES_TOLERANCE,
) -> Path:
    """Write `outcome` as a rerun recording with its blueprint to `path`, atomically.

    `tolerance`: how far the viewer's line may stray from a sample, as a fraction of each series'
    range (`dawr_mj.io.recording.signals`; 0 sends every sample not exactly on a straight stretch).
    Rerun streams to the file as data is logged, so it writes to a temporary file beside `path`
    and renames it when the stream is closed: a crash never leaves half a recording.
    """
    path = Path(path)
    layout = RecordingLayout.of(outcome)
    traces = {**outcome.result.traces, TWIN: outcome.result.twin}
    scene = SceneGeometry.of(outcome, traces, view_period=view_period)
    # An explicit stream with its own id: never the global recording, and two recordings written
    # by one process stay two recordings.
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
    with replacing(path) as tmp:
        try:
            rec.save(tmp)
            # Active, not only default: the viewer keeps one blueprint per application, and a layout
            # left from another robot's recording would name entities this one does not have.
            blueprint = build_blueprint(layout, eye=scene.camera(len(layout.runs)))
            rec.send_blueprint(blueprint, make_active=True, make_default=True)
            rec.send_recording_name(outcome.experiment.scenario.name)
            log_outcome(rec, outcome, layout, scene, traces, tolerance=tolerance)
            rec.flush()
        finally:
            rec.disconnect()  # closes the file and writes its footer (or releases it on failure)
    return path


def log_outcome(
    rec: rr.RecordingStream,
    outcome: ScenarioOutcome,
    layout: RecordingLayout,
    scene: SceneGeometry,
    traces: dict,
    *,
    tolerance: float = SERIES_TOLERANCE,
) -> None:
    """Log every run's signals and 3D scene, the limits, the events and `info` to `rec`."""
    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)  # URDFs are z-up
    log_signals(rec, layout, traces, tolerance=tolerance)
    log_events(rec, layout, traces)
    with viewer_urdf(scene.urdf, outcome.experiment.meshes) as urdf:
        for i, run in enumerate(layout.runs):
            offset = scene.offset(i, len(layout.runs))
            arm = tinted(urdf, layout.tint(run), rr.escape_entity_path_part(run))
            log_scene(rec, layout, run, traces[run], scene, offset=offset, urdf=arm)
    info = info_markdown(outcome, layout, scene, traces, tolerance=tolerance)
    rec.log("info", rr.TextDocument(info, media_type="text/markdown"), static=True)


class RecordingOverhead(NamedTuple):
    """The cost of writing the recording, measured in one process."""

    run_seconds: float
    """Wall time of the simulation (all compensators and the twin) [s]."""
    recording_seconds: float
    """Wall time of `write_recording` for that outcome [s]."""
    ratio: float
    """(run + recording) / run: how much longer `dawr-mj run` takes with the recording."""
    file_bytes: int
    """Size of the written `.rrd` [bytes]."""


def measure_overhead(outcome: ScenarioOutcome) -> RecordingOverhead:
    """Time the simulation of `outcome`'s experiment again, then its recording, in this process.

    The run is timed as `simulate` of the same experiment and compensators (build and metrics
    are small beside it); the recording goes to a temporary folder that is removed.
    """
    start = time.perf_counter()
    simulate(outcome.experiment, list(outcome.result.traces))
    run_seconds = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / RECORDING_FILE
        start = time.perf_counter()
        write_recording(outcome, path)
        recording_seconds = time.perf_counter() - start
        size = path.stat().st_size
    ratio = (run_seconds + recording_seconds) / run_seconds
    return RecordingOverhead(run_seconds, recording_seconds, ratio, size)
