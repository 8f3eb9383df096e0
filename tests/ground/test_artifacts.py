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


# ---- regular files only


def _fifo(path):
    os.mkfifo(path)


def _socket(path):
    import socket

    server = socket.socket(socket.AF_UNIX)
    server.bind(str(path))  # listening or not, the file is a socket
    server.close()


@pytest.mark.parametrize(("make", "kind"), [(_fifo, "a FIFO"), (os.mkdir, "a folder"), (_socket, "a socket")])
def test_read_regular_refuses_what_is_no_regular_file_without_waiting(tmp_path, make, kind):
    """A FIFO without a writer would block a plain open for ever: refused, named, and left as it was."""
    from dawr_mj.artifacts import read_regular, require_regular
    from dawr_mj.errors import NotRegularFile

    odd = tmp_path / "odd"
    make(odd)
    for check in (read_regular, require_regular):
        with pytest.raises(NotRegularFile) as info:
            check(odd)
        assert str(info.value) == f"{odd}: {kind}, not a regular file" and info.value.kind == kind


def test_a_device_is_named_and_a_regular_file_or_a_link_to_one_is_read(tmp_path):
    from dawr_mj.artifacts import read_regular, require_regular, require_regular_fd
    from dawr_mj.errors import NotRegularFile

    with pytest.raises(NotRegularFile, match="^/dev/null: a character device, not a regular file$"):
        read_regular("/dev/null")
    (tmp_path / "file").write_bytes(b"a\r\nb")
    (tmp_path / "link").symlink_to(tmp_path / "file")
    assert read_regular(tmp_path / "link") == b"a\r\nb"  # bytes as stored: no newline translation
    require_regular(tmp_path / "missing")  # the open that follows says it is missing
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    (tmp_path / "to_fifo").symlink_to(fifo)
    require_regular(tmp_path / "to_fifo", follow_links=False)  # a writer replaces the link itself
    with pytest.raises(NotRegularFile, match="a FIFO"):
        require_regular(tmp_path / "to_fifo")
    fd = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # what read_regular holds if a FIFO is swapped in
    try:
        with pytest.raises(NotRegularFile, match=f"^{tmp_path / 'swapped'}: a FIFO, not a regular file$"):
            require_regular_fd(fd, tmp_path / "swapped")
    finally:
        os.close(fd)


def test_a_folder_where_a_result_goes_is_refused_before_anything_is_written(tmp_path):
    from dawr_mj.errors import NotRegularFile

    (tmp_path / "metrics.json").mkdir()
    with pytest.raises(NotRegularFile, match="metrics.json: a folder, not a regular file"):
        write_json(tmp_path / "metrics.json", {"a": 1})
    assert snapshot(tmp_path) == {"metrics.json": None}


def test_a_write_through_a_link_replaces_its_target_and_keeps_the_link(tmp_path):
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "README.md"
    target.write_text("old")
    link = tmp_path / "README.md"
    link.symlink_to(target)
    write_atomic(link, b"new", through_link=True)
    assert link.is_symlink() and target.read_text() == "new"
    assert [p.name for p in (tmp_path / "real").iterdir()] == ["README.md"]  # its temporary was beside it
    write_atomic(link, b"own")  # by default a link is replaced itself, never written through
    assert not link.is_symlink() and link.read_text() == "own" and target.read_text() == "new"


def test_require_writable_names_the_file_and_the_folder_that_is_a_file(tmp_path):
    from dawr_mj.artifacts import require_writable
    from dawr_mj.errors import OutputError

    (tmp_path / "plain").write_text("")
    figure = tmp_path / "plain" / "sub" / "study.png"
    with pytest.raises(OutputError) as info:
        require_writable(figure)
    assert str(info.value) == (f"{figure} cannot be written: its folder {figure.parent} lies under "
                               f"{tmp_path / 'plain'}, which is a file")
    require_writable(tmp_path / "new" / "study.png")  # a folder that will be made
