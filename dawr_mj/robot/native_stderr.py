"""What C++ parsers print on the process's stderr, turned into one line of the harness's own.

urdfdom (Pinocchio's URDF parser) writes its complaints straight to file descriptor 2, several
lines each with the C++ source location, and MuJoCo's errors span lines; either would break the
rule of one line per problem. `native_call` runs such a call with fd 2 sent to a temporary file,
then raises its failure as one `ValueError` line (the printed complaints first: they name the
element, where the exception often says only "not a valid model"), or, after a success that
printed something, says it once as one warning line.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
import threading
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

_fd2 = threading.Lock()
"""fd 2 belongs to the whole process: one capture at a time, or a nested one would restore the
other's temporary file as stderr."""

_warned: set[str] = set()
"""Warnings already said by this process: a sweep parses the same URDF once per run."""

_SOURCE_LOCATION = re.compile(r"^\s*at line \d+ in \S+$")
"""urdfdom's second line of each message: where in its C++ sources it was raised."""


def native_call(what: str, call: Callable[..., T], *args) -> T:
    """`call(*args)` with what it prints on fd 2 captured; `what` names the caller and file
    (e.g. "PATH: Pinocchio's URDF parser") at the head of the error or warning line.

    A `ValueError` or `RuntimeError` of the call becomes one `ValueError` line: `what`, then the
    captured messages and the exception's text, each line once, joined by "; ".
    """
    sys.stderr.flush()
    with _fd2, tempfile.TemporaryFile() as sink:
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        try:
            result, failure = call(*args), None
        except (ValueError, RuntimeError) as exc:
            result, failure = None, exc
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        sink.seek(0)
        printed = sink.read().decode("utf-8", errors="replace")
    if failure is not None:
        raise ValueError(f"{what}: {one_line(printed, str(failure))}") from None
    said = one_line(printed)
    if said and f"{what}: {said}" not in _warned:
        _warned.add(f"{what}: {said}")
        print(f"warning: {what}: {said}", file=sys.stderr)
    return result


def one_line(*texts: str) -> str:
    """The lines of `texts`, stripped, without urdfdom's source locations and MuJoCo's line
    numbers (of the sanitised text, not of the user's file), each once, joined by "; "."""
    lines = []
    for text in texts:
        for line in text.splitlines():
            line = re.sub(r",? line \d+$", "", line.strip()).strip()
            if line.startswith("Error:"):
                line = line[len("Error:") :].strip()
            if line and not _SOURCE_LOCATION.match(line) and line not in lines:
                lines.append(line)
    return "; ".join(lines)
