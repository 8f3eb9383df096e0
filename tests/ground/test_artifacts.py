"""Results are written whole or not at all: a failure part-way leaves the old files as they were
and no temporary file behind."""

import errno
import io
import json
import os

import pytest

from dawr_mj import artifacts
from dawr_mj.artifacts import staged, write_atomic, write_json
from dawr_mj.io import recording
from dawr_mj.io.recording import writer
from dawr_mj.io.run_folder import LOCK_FILE, RECORD_FILE
from dawr_mj.runners.cli import main
from dawr_mj.runners.run import planned_files, write_outputs
from tests.conftest import paper_outcome


def snapshot(folder):
    """{name: bytes} of every entry in folder, hidden ones included (a folder maps to None)."""
    return {p.name: p.read_bytes() if p.is_file() else None for p in sorted(folder.iterdir())}


class _FailingHalfway(io.FileIO):
    """A file whose write stores the first half of the data, then reports a full disk."""

    def write(self, data):
        super().write(bytes(data[: len(data) // 2]))
        raise OSError(errno.ENOSPC, "No space left on device")


def test_a_write_failing_halfway_keeps_the_old_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "metrics.json"
    target.write_bytes(b'{"old": true}\n')
    # the module's `open` (the builtin otherwise) is the injection point
    monkeypatch.setattr(artifacts, "open", lambda path, mode: _FailingHalfway(path, "wb"), raising=False)
    with pytest.raises(OSError, match="No space left"):
        write_atomic(target, b"x" * 10_000)
    assert snapshot(tmp_path) == {"metrics.json": b'{"old": true}\n'}


def test_a_document_failing_to_serialize_keeps_the_old_file(tmp_path):
    target = tmp_path / "metrics.json"
    write_json(target, {"scenario": "a", "J": 1.0})
    before = snapshot(tmp_path)
    with pytest.raises(TypeError):
        write_json(target, {"scenario": "b", "J": object()})  # fails in the middle of the document
    assert snapshot(tmp_path) == before


def test_an_interrupted_rename_leaves_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "metrics.json"

    def interrupted(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(artifacts.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_atomic(target, b"{}")
    assert snapshot(tmp_path) == {}


def test_written_files_are_readable_as_a_plain_open_would_make_them(tmp_path):
    mask = os.umask(0o022)
    try:
        write_atomic(tmp_path / "a.json", b"{}")
    finally:
        os.umask(mask)
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o644


def test_a_staged_set_moves_in_whole_or_not_at_all(tmp_path):
    (tmp_path / "a.txt").write_text("old a")
    with pytest.raises(RuntimeError):
        with staged(tmp_path) as stage:
            write_atomic(stage / "a.txt", b"new a")
            write_atomic(stage / "b.txt", b"new b")
            raise RuntimeError("crash before the set is complete")
    assert snapshot(tmp_path) == {"a.txt": b"old a"}
    with staged(tmp_path) as stage:
        write_atomic(stage / "a.txt", b"new a")
        write_atomic(stage / "b.txt", b"new b")
    assert snapshot(tmp_path) == {"a.txt": b"new a", "b.txt": b"new b"}


@pytest.mark.slow
def test_a_crash_while_writing_the_recording_keeps_every_old_output(tmp_path, monkeypatch):
    """metrics.json and the figures are complete by then; none of them replaces the old ones."""
    outcome = paper_outcome("paper_position")
    write_outputs(outcome, tmp_path, recording=False)
    (tmp_path / recording.RECORDING_FILE).write_bytes(b"previous recording")
    before = snapshot(tmp_path)
    real = writer.log_outcome

    def crash_midway(rec, *args, **kwargs):
        real(rec, *args, **kwargs)  # the stream holds the whole run, the footer is not written
        raise KeyboardInterrupt

    monkeypatch.setattr(writer, "log_outcome", crash_midway)  # where write_recording calls it
    with pytest.raises(KeyboardInterrupt):
        write_outputs(outcome, tmp_path, recording=True)
    assert snapshot(tmp_path) == before


def test_a_full_disk_exits_2_with_a_message_and_no_traceback(tmp_path, monkeypatch, capsys):
    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(artifacts.os, "fsync", full)
    out = tmp_path / "out"
    code = main(["run", "scenarios/paper_position.yaml", "--out", str(out), "--no-rerun",
                 "--set", "duration=5.0"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith(f"error: cannot write the results to {out}: ") and "No space left on device" in err
    assert "Traceback" not in err
    assert not out.exists()  # nothing half-written: the folder the run made is gone, staging and all


def test_outputs_name_what_was_written(tmp_path):
    outcome = paper_outcome("paper_position")
    written = write_outputs(outcome, tmp_path, recording=False, info={"command": ["x"]})
    names = ["metrics.json", "traces.parquet", "overlay.png", "none.png", "daw.png", "run_info.json",
             "report.html"]
    assert [p.name for p in written] == names
    assert snapshot(tmp_path).keys() == {p.name for p in written} | {LOCK_FILE, RECORD_FILE}
    assert planned_files(["none", "daw"], recording=False) == names
    assert json.loads((tmp_path / "run_info.json").read_text()) == {"command": ["x"]}
