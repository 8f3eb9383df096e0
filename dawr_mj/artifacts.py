"""The files the harness reads and writes: regular files only, results written atomically (a crash
never leaves half a file) and deterministically.

Every file the harness opens expecting a regular file (a scenario, a spec, a README, a sweep's or
a run's own files) goes through `read_regular` or `require_regular`: a FIFO, a socket, a device
or a folder in its place is refused at once, naming it (`NotRegularFile`), instead of waiting for
a FIFO's writer for ever or failing after the work.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dawr_mj.errors import NotRegularFile, OutputError

if TYPE_CHECKING:
    import pyarrow as pa


@contextlib.contextmanager
def replacing(path: Path, *, through_link: bool = False) -> Iterator[str]:
    """Yield a temporary path beside `path`; on success it replaces `path`, on failure it is removed.

    The rename is atomic, so readers see the old file or the whole new one, never half of it.
    The file gets the permissions a plain `open` would give (mkstemp's are owner-only). A link
    at `path` is replaced itself, never what it points to, unless `through_link`: then its target
    is replaced (in the target's folder), and the link stays a link. Anything but a regular file
    (or a link) at `path` is refused before anything is written (`NotRegularFile`).
    """
    path = _written(path, through_link)
    require_regular(path, follow_links=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _written(path: Path, through_link: bool) -> Path:
    """The path a write to `path` replaces: through links to their final target, or `path` itself."""
    return Path(os.path.realpath(path)) if through_link else Path(path)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: Path, data: bytes, *, through_link: bool = False) -> None:
    """Write `data` to a temporary file beside `path`, then rename it over `path` (`replacing`:
    `through_link` replaces a link's target instead of the link)."""
    with replacing(path, through_link=through_link) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def json_ready(value: Any) -> Any:
    """Plain JSON values: NaN and infinities become None, numpy scalars become floats."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: Path, document: dict) -> None:
    text = json.dumps(json_ready(document), indent=2, sort_keys=False, allow_nan=False) + "\n"
    write_atomic(path, text.encode("utf-8"))


_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"))


def file_kind(mode: int) -> str:
    """What a file of `mode` (an `st_mode`) is, in words: "a regular file", "a folder", "a FIFO"..."""
    if stat.S_ISREG(mode):
        return "a regular file"
    return next((kind for test, kind in _KINDS if test(mode)), "a special file")


def require_regular(path: Path, *, follow_links: bool = True) -> None:
    """`NotRegularFile` if `path` exists and is not a regular file; a missing `path` passes (the
    caller's open says so). Without `follow_links` a link at `path` passes too: it is what a
    writer replaces, never what it points to."""
    try:
        mode = os.stat(path).st_mode if follow_links else os.lstat(path).st_mode
    except OSError:  # missing, or a folder above it is not one: the open that follows reports it
        return
    if not (stat.S_ISREG(mode) or (stat.S_ISLNK(mode) and not follow_links)):
        raise NotRegularFile(path, file_kind(mode))


def read_regular(path: Path, *, limit: int | None = None) -> bytes:
    """The bytes of the regular file `path` (at most `limit` of them), never waiting: it is
    checked before it is opened (opening a device may act on it) and again on what was opened,
    which a FIFO allows without a writer (O_NONBLOCK), so that a file swapped in between is caught
    too. `NotRegularFile` for a folder, a FIFO, a socket or a device; `OSError` as `open` raises."""
    require_regular(path)
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        require_regular_fd(fd, path)
        os.set_blocking(fd, True)
        with os.fdopen(os.dup(fd), "rb") as fh:
            return fh.read() if limit is None else fh.read(limit)
    finally:
        os.close(fd)


def require_regular_fd(fd: int, path: Path) -> None:
    """`NotRegularFile` naming `path` if the open descriptor `fd` is not a regular file."""
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        raise NotRegularFile(path, file_kind(mode))


def folder_problem(folder: Path) -> str | None:
    """Why no file can be written into `folder` (made if needed), or None: "is a file", "is not
    writable", "lies under X, which is a file" (the nearest folder above it that exists). Checked
    before the work, so that a long run does not end in a folder it cannot write."""
    folder = Path(folder)
    existing = next((p for p in (folder, *folder.absolute().parents) if p.exists()), None)
    if existing is None:
        return None
    what = None
    if not existing.is_dir():
        what = "a file" if existing.is_file() else file_kind(os.stat(existing).st_mode)
    if what is None and not os.access(existing, os.W_OK | os.X_OK):
        what = "not writable"
    if what is None:
        return None
    return f"is {what}" if existing == folder else f"lies under {existing}, which is {what}"


def require_writable(path: Path, *, through_link: bool = False) -> None:
    """Refuse, before the work, a file `write_atomic(path, through_link=...)` could not write:
    `NotRegularFile` for a folder, a FIFO, a socket or a device at `path`, `OutputError` naming
    `path` when its folder is a file or not writable (`folder_problem`)."""
    path = _written(path, through_link)
    require_regular(path, follow_links=False)
    problem = folder_problem(path.parent)
    if problem is not None:
        raise OutputError(f"{path} cannot be written: its folder {path.parent} {problem}")


def require_output_folder(folder: Path) -> None:
    """Refuse, before a run, an output folder that cannot be made: an `OutputError` if `folder`
    (or the nearest folder above it that exists) is a file or is not writable."""
    problem = folder_problem(folder)
    if problem is not None:
        raise OutputError(f"output folder {folder} {problem}; choose another --out")


def write_error(folder: Path, exc: OSError) -> OutputError:
    """The `OutputError` for a write into `folder` that failed with `exc` (nothing was left half-written)."""
    where = exc.filename or folder
    return OutputError(
        f"cannot write the results to {folder}: {where}: {exc.strerror or exc}; choose another --out"
    )


STAGING_PREFIX = ".staging-"
"""Staging folders are `.staging-PID-xxxxxxxx`: the pid says whether their writer still runs."""


@contextlib.contextmanager
def staged(out_dir: Path, *, commit: Callable[[Path], None] | None = None) -> Iterator[Path]:
    """A hidden folder inside `out_dir` to write a set of files into. When the block ends without
    an error, `commit(stage)` moves them in; by default every file in it is renamed into `out_dir`
    (each rename is atomic: one file system). On an error nothing in `out_dir` changes. The folder
    is removed either way."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(dir=out_dir, prefix=f"{STAGING_PREFIX}{os.getpid()}-"))
    try:
        yield stage
        if commit is not None:
            commit(stage)
        else:
            for path in stage.iterdir():
                os.replace(path, out_dir / path.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def parquet_bytes(
    table: pa.Table, *, dictionary: bool | list[str] = True, byte_stream_split: bool = False
) -> bytes:
    """The table as one zstd Parquet file in memory (one row group, no timestamps: reproducible).

    `dictionary`: dictionary-encode every column (True) or only those named; `byte_stream_split`:
    store floats byte plane by byte plane, which zstd then packs better (time series: a third less
    than dictionaries of unique values).
    """
    import pyarrow as pa  # here: the other writers need no pyarrow
    import pyarrow.parquet as pq

    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, row_group_size=max(1, table.num_rows), compression="zstd",
                   use_dictionary=dictionary, use_byte_stream_split=byte_stream_split)
    return sink.getvalue().to_pybytes()
