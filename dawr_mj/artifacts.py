"""Writing results: atomically (a crash never leaves half a file) and deterministically."""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dawr_mj.errors import OutputError

if TYPE_CHECKING:
    import pyarrow as pa


@contextlib.contextmanager
def replacing(path: Path) -> Iterator[str]:
    """Yield a temporary path beside `path`; on success it replaces `path`, on failure it is removed.

    The rename is atomic, so readers see the old file or the whole new one, never half of it.
    The file gets the permissions a plain `open` would give (mkstemp's are owner-only).
    """
    path = Path(path)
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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: Path, data: bytes) -> None:
    """Write `data` to a temporary file beside `path`, then rename it over `path`."""
    with replacing(path) as tmp, open(tmp, "wb") as fh:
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


def require_output_folder(folder: Path) -> None:
    """Refuse, before a run, an output folder that cannot be made: an `OutputError` if `folder`
    (or the nearest folder above it that exists) is a file or is not writable."""
    folder = Path(folder)
    existing = next((p for p in (folder, *folder.absolute().parents) if p.exists()), None)
    if existing is None:
        return
    if not existing.is_dir():
        what = "is a file" if existing == folder else f"lies under {existing}, which is a file"
        raise OutputError(f"output folder {folder} {what}; choose another --out")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise OutputError(f"output folder {folder}: {existing} is not writable; choose another --out")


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
