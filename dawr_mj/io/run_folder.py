"""A run's output folder: owned by one run at a time, holding one run's files, never written through a link.

`dawr-mj run` and `compare` write a set of files (metrics.json, the figures, the recording, ...)
into `--out`. A `RunFolder` makes that set the folder's whole content as far as the harness goes:

- A lock (`fcntl.flock` on `LOCK_FILE` in the folder) is held from before the simulation until
  the files are in: a second run into the same folder is refused at once (`OutputError`, exit 2)
  rather than waiting, so two runs never interleave their files.
- A record (`RECORD_FILE`) lists the files the last run wrote. The next run removes those it does
  not write again (a `run` after a `compare` leaves no `conditional.png`, a `--no-rerun` run no
  stale `recording.rrd`), and never touches a file the record does not name: a user's own file
  stays, and one at a name the run would write is refused before anything moves.
- Staging folders of runs that were killed (`.staging-PID-*`, their process gone) are removed.
- The folder itself may not be a symbolic link; files are renamed into place, which replaces a
  link planted at a file's name, never the file it points to.
- A FIFO, a socket, a device or a folder at the lock's, the record's or a file's name is refused
  (`NotRegularFile`) when the folder is taken or before the run (`refuse_foreign`): reading a
  FIFO would wait for a writer for ever, and no file replaces a folder.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from dawr_mj.artifacts import STAGING_PREFIX, require_regular, require_regular_fd, staged, write_json
from dawr_mj.errors import OutputError

LOCK_FILE = ".dawr_mj-run.lock"
RECORD_FILE = ".dawr_mj-run.json"
_RECORD_TEMPORARY = f".{RECORD_FILE}."  # write_json's temporaries of the record, left by a kill


class RunFolder:
    """The output folder of one run, locked while the run holds it (a context manager).

    `with RunFolder(out) as folder:` refuses a symlinked folder, creates the folder if needed,
    takes the lock (or raises `OutputError` naming the folder and the run that holds it) and
    removes stale staging folders; `folder.staged()` then gives the folder to write the run's files
    into. If the block fails and this run created the folder, the folder is removed again while it
    holds nothing but the lock file: a failed run leaves no empty folder behind.
    """

    def __init__(self, path: Path):
        self.path = Path(path)
        self._lock_fd: int | None = None
        self._created = False

    def __enter__(self) -> RunFolder:
        self._created = _real_folder(self.path)
        self._lock_fd = _take_lock(self.path)
        remove_stale_staging(self.path)
        return self

    def __exit__(self, kind, exc, tb) -> None:
        try:
            if kind is not None and self._created and _only_the_lock_in(self.path):
                os.unlink(self.path / LOCK_FILE)
                os.rmdir(self.path)
        except OSError:
            pass  # tidying up after a failure: the failure itself is what the caller reports
        finally:
            if self._lock_fd is not None:
                os.close(self._lock_fd)  # closing the descriptor releases the flock
                self._lock_fd = None

    def recorded(self) -> set[str]:
        """The names of the files the last run wrote here (empty without a readable record)."""
        return read_record(self.path)

    def foreign(self, names: list[str] | set[str]) -> list[str]:
        """Those of `names` that exist here but that no run recorded writing: the user's files."""
        recorded = self.recorded()
        return sorted(name for name in names if os.path.lexists(self.path / name) and name not in recorded)

    def refuse_foreign(self, names: list[str] | set[str]) -> None:
        """An `OutputError` if writing `names` would replace files the harness did not write; a
        `NotRegularFile` if one of them is a folder, a FIFO, a socket or a device (no file can
        replace a folder; a link is replaced itself)."""
        for name in sorted(names):
            require_regular(self.path / name, follow_links=False)
        foreign = self.foreign(names)
        if foreign:
            raise OutputError(
                f"output folder {self.path} holds {', '.join(foreign)}, which dawr-mj did not write "
                f"(not in its {RECORD_FILE}); a run would replace them: move them away or choose "
                f"another --out"
            )

    def staged(self) -> contextlib.AbstractContextManager[Path]:
        """A hidden folder to write the run's files into (`artifacts.staged`). When the block ends
        without an error they become the run folder's files (`commit`); on an error the folder is
        left as it was. The staging folder is removed either way."""
        if self._lock_fd is None:
            raise RuntimeError("RunFolder.staged() needs the folder held: inside `with RunFolder(...)`")
        return staged(self.path, commit=self.commit)

    def commit(self, stage: Path) -> None:
        """Make the files in `stage` the folder's: refuse if one would replace a file the harness
        did not write, rename each into place, then remove the previous run's files that were not
        written again. The record is written before the renames (the old and the new names) and
        after the removals (the new ones), so that a kill at any point leaves every file the
        harness wrote named in it."""
        names = sorted(path.name for path in stage.iterdir())
        self.refuse_foreign(names)
        previous = self.recorded()
        write_record(self.path, previous | set(names))
        for name in names:
            os.replace(stage / name, self.path / name)
        for name in sorted(previous - set(names)):
            _remove_file(self.path / name)
        write_record(self.path, set(names))


@contextlib.contextmanager
def folder_held(path: Path) -> Iterator[Path]:
    """The folder's lock alone, for a writer that owns a folder without a run's set of files (a
    sweep): a run or another sweep into the same folder is refused while it is held. The folder
    is made if needed, and may not be a symbolic link."""
    path = Path(path)
    _real_folder(path)
    fd = _take_lock(path)
    try:
        yield path
    finally:
        os.close(fd)  # releases the flock


def _real_folder(path: Path) -> bool:
    """Make `path` a folder if it is none, refusing a link; whether it was made."""
    refuse_link(path)
    created = not path.exists()
    path.mkdir(parents=True, exist_ok=True)
    refuse_link(path)  # made a link between the check and mkdir: refuse it all the same
    return created


def refuse_link(path: Path) -> None:
    """An `OutputError` if `path` itself is a symbolic link (a link above it is the user's layout)."""
    if os.path.islink(path):
        raise OutputError(
            f"output folder {path} is a symbolic link (to {os.readlink(path)}); dawr-mj writes only into "
            f"a real folder: give the folder itself as --out"
        )


def _take_lock(folder: Path) -> int:
    """Open and lock `folder`'s lock file (never through a link, never waiting on a FIFO: it must
    be a regular file); the descriptor holds the lock."""
    path = folder / LOCK_FILE
    require_regular(path, follow_links=False)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC, 0o666)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise OutputError(
                f"output folder {folder}: its lock file {LOCK_FILE} is a symbolic link; remove it"
            ) from None
        raise
    try:
        require_regular_fd(fd, path)  # swapped in after the check above
        os.set_blocking(fd, True)
    except BaseException:
        os.close(fd)
        raise
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode("ascii", errors="replace").strip()
        os.close(fd)
        who = f" (pid {holder})" if holder.isdigit() else ""
        raise OutputError(
            f"output folder {folder} is in use: another dawr-mj run{who} holds it; wait for that run "
            f"to finish or choose another --out"
        ) from None
    os.ftruncate(fd, 0)  # the holder's pid, for the message of a run that is refused
    os.pwrite(fd, str(os.getpid()).encode("ascii"), 0)
    return fd


def _only_the_lock_in(folder: Path) -> bool:
    return [entry.name for entry in os.scandir(folder)] == [LOCK_FILE]


def read_record(folder: Path) -> set[str]:
    """The file names `RECORD_FILE` in `folder` lists; empty if it is missing, a link, or not a
    record (then no file counts as the harness's: nothing is removed, collisions are refused).
    Only plain names of visible files count: a record cannot point outside the folder. A FIFO, a
    folder or a device at its name is a `NotRegularFile` (reading a FIFO would wait for ever, and
    the record could not be written over a folder)."""
    path = folder / RECORD_FILE
    require_regular(path, follow_links=False)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError:
        return set()
    try:
        with os.fdopen(fd, "rb") as fh:
            require_regular_fd(fh.fileno(), path)
            os.set_blocking(fh.fileno(), True)
            document = json.loads(fh.read(1 << 20))
    except (OSError, ValueError):
        return set()
    files = document.get("files") if isinstance(document, dict) else None
    if not isinstance(files, list):
        return set()
    return {name for name in files if isinstance(name, str) and _plain_name(name)}


def write_record(folder: Path, names: set[str]) -> None:
    """Record (atomically) that the files `names` in `folder` are the harness's."""
    write_json(folder / RECORD_FILE, {"written_by": "dawr-mj", "files": sorted(names)})


def _plain_name(name: str) -> bool:
    return bool(name) and name == os.path.basename(name) and not name.startswith(".") and "\\" not in name


def _remove_file(path: Path) -> None:
    """Remove a previous run's file (a link itself, not what it points to); never a folder."""
    with contextlib.suppress(FileNotFoundError, IsADirectoryError, PermissionError):
        if not path.is_dir() or path.is_symlink():
            os.unlink(path)


def remove_stale_staging(folder: Path) -> list[str]:
    """Remove the staging folders (and temporaries of the record) that killed runs left in
    `folder`; called with the folder's lock held, so no live run of this harness is staging here.
    A staging folder whose name carries the pid of a process that still runs is kept all the same.
    Returns the names removed."""
    removed = []
    for entry in os.scandir(folder):
        staging = entry.name.startswith(STAGING_PREFIX) and entry.is_dir(follow_symlinks=False)
        temporary = entry.name.startswith(_RECORD_TEMPORARY) and entry.is_file(follow_symlinks=False)
        if not (staging or temporary) or (staging and _owner_alive(entry.name)):
            continue
        if staging:
            shutil.rmtree(entry.path, ignore_errors=True)
        else:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(entry.path)
        removed.append(entry.name)
    return removed


def _owner_alive(staging_name: str) -> bool:
    """Whether the pid in `.staging-PID-xxxx` is a process other than this one that still runs."""
    pid = staging_name[len(STAGING_PREFIX):].split("-", 1)[0]
    if not pid.isdigit() or int(pid) == os.getpid():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process: alive
        return True
    return True
