"""The recording a viewer is given: which file a path names, and whether it is a whole recording.

`resolve_recording` reads only the file system and the first bytes of the file (it imports
nothing heavy, so a wrong path is said at once); `check_recording` reads the whole file with
rerun's own reader, so that a damaged or truncated recording is refused in one line rather than
served, or waited for, by a viewer that cannot load it.
"""

from __future__ import annotations

from pathlib import Path

from dawr_mj.errors import DawrError

RECORDING_FILE = "recording.rrd"
"""The recording's name in a run folder."""
APPLICATION_ID = "dawr_mj"
"""The application id of every recording dawr-mj writes (rerun's name for the program)."""
RRD_SUFFIX = ".rrd"  # the viewer picks its loader by the name: another name is not read as a recording
RRD_MAGIC = b"RRF"  # every .rrd starts with it (then a format digit)
GIVE = "give a run folder or an .rrd file"


class RecordingNotFound(DawrError):
    """The path given to replay is not a recording, nor a folder holding one."""


class RecordingDamaged(DawrError):
    """The file looks like a recording (its name, its first bytes) but rerun cannot read it whole."""


def resolve_recording(path: Path) -> Path:
    """The `.rrd` file that `path` names: the file itself or `path/recording.rrd`, a regular file
    this process may read, named `*.rrd` and starting as one does; else `RecordingNotFound`."""
    path = Path(path)
    if path.is_dir():
        candidate = path / RECORDING_FILE
        if not candidate.is_file():
            raise RecordingNotFound(
                f"{path}: no {RECORDING_FILE} in this folder (was the run made with --no-rerun?); "
                f"give a run folder written by `dawr-mj run` or an .rrd file"
            )
        path = candidate
    elif not path.exists():
        raise RecordingNotFound(f"{path}: no such file or folder; {GIVE}")
    elif not path.is_file():  # reading a pipe or a device for the magic bytes could block forever
        raise RecordingNotFound(f"{path}: not a regular file; {GIVE}")
    if path.suffix.lower() != RRD_SUFFIX:
        raise RecordingNotFound(f"{path}: not a rerun recording (its name does not end in {RRD_SUFFIX}); "
                                f"{GIVE}")
    try:
        with path.open("rb") as fh:
            start = fh.read(len(RRD_MAGIC))
    except OSError as exc:
        raise RecordingNotFound(f"{path}: cannot be read ({exc.strerror or exc}); {GIVE}") from None
    if start != RRD_MAGIC:
        raise RecordingNotFound(f"{path}: not a rerun recording (an .rrd file starts with {RRD_MAGIC!r})")
    return path


def check_recording(rrd: Path) -> Path:
    """`rrd` if rerun's reader decodes every message of every store in it and, for one of
    dawr-mj's own recordings, finds the footer that rerun writes last (cut at a message boundary,
    a file still decodes: only the missing footer shows it was cut short); else
    `RecordingDamaged` saying what is wrong. Another program's file without a footer (rerun's
    older format) is whole if it decodes."""
    import warnings

    from rerun.chunk import RrdReader

    anew = "run the scenario again to write it anew"
    with warnings.catch_warnings():  # rerun warns of a file without a footer: said below, or fine
        warnings.simplefilter("ignore")
        try:
            reader = RrdReader(rrd)
            recordings = reader.recordings()
            stores = recordings + reader.blueprints()
            chunks = sum(1 for store in stores for _ in reader.stream(store=store))
        except (RuntimeError, ValueError, OSError) as exc:  # what rerun raises for what it cannot read
            raise RecordingDamaged(f"{rrd}: not a whole rerun recording, damaged or cut short (rerun: "
                                   f"{_rerun_says(exc, rrd)}); {anew}") from None
        if not recordings:
            raise RecordingDamaged(f"{rrd}: not a whole rerun recording: it holds no recording; {anew}")
        ours = any(store.application_id == APPLICATION_ID for store in stores)
        if ours and not _has_footer(reader, stores):
            raise RecordingDamaged(f"{rrd}: not a whole rerun recording, cut short: it lacks the footer that "
                                   f"ends every recording dawr-mj writes ({chunks} chunks before the cut); "
                                   f"{anew}")
    return rrd


def _has_footer(reader, stores) -> bool:
    """Whether the file ends with rerun's footer, the index of its stores (`store()` reads it)."""
    try:
        for store in stores:
            reader.store(store=store)
    except RuntimeError:  # "Legacy RRD without footer"
        return False
    return True


def _rerun_says(exc: Exception, rrd: Path) -> str:
    """rerun's reason on one short line, without the path it repeats."""
    text = " ".join(str(exc).split()).replace(f"Failed to read RRD file at {rrd}: ", "")
    return text if len(text) <= 200 else text[:197] + "..."


def open_recording(path: Path) -> Path:
    """The absolute path of the whole recording that `path` names (`resolve_recording`, then
    `check_recording`)."""
    return check_recording(resolve_recording(path).resolve())
