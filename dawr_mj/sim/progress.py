"""Progress of the long commands on the terminal: a bar over simulated time, then a line per stage.

The loop and the writers know nothing of terminals: they call a `Progress` when given one
(`loop.run_rows(..., progress=...)`, `run.run_experiment`, `run.write_outputs`, `bench.report`)
and cost nothing without one. `terminal_progress` makes one only when stderr is a terminal and
`--quiet` was not given (`shows_progress`, the rule a sweep's bar of runs follows too), so pipes,
files and CI logs see none of it and stdout never changes.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from typing import IO, Protocol

BAR_FORMAT = "{desc}  {n:.1f}/{total:.1f} s sim |{bar}| {elapsed}<{remaining}"
"""`panda_push  3.2/7.0 s sim |#######     | 00:02<00:03`: simulated over total time, then wall time."""


class Progress(Protocol):
    """What a long computation reports as it goes."""

    def simulated(self, t: float) -> None:
        """The simulation has reached t [s] of the scenario's duration (called about
        `loop.PROGRESS_UPDATES` times per run, and once at its end)."""

    def stage(self, text: str) -> None:
        """A stage begins (computing the metrics, drawing the figures, ...); it ends when the
        next one begins or the progress is closed."""


def announce(progress: Progress | None, text: str) -> None:
    """`progress.stage(text)`, or nothing without a progress."""
    if progress is not None:
        progress.stage(text)


def _size(file: IO[str]) -> tuple[int, int]:
    """The terminal's (columns, lines); 80 x 24 where it reports 0 (a new pseudo-terminal does,
    and tqdm would then draw nothing)."""
    try:
        columns, lines = os.get_terminal_size(file.fileno())
    except (OSError, ValueError):
        columns = lines = 0
    return columns if columns > 0 else 80, lines if lines > 0 else 24


class TerminalProgress:
    """A `Progress` drawn on a terminal: tqdm's bar over simulated time (`BAR_FORMAT`), then one
    line per stage, `NAME: TEXT ... 1.2 s`, its wall time added when it ends. Use it with `with`
    (or call `close`) so that the last line is finished."""

    def __init__(
        self, name: str, duration: float | None = None, *, file: IO[str] | None = None, heading: str = ""
    ):
        """duration: the scenario's [s], the bar's total; None for stages alone (the bench).
        heading: a line written first (`check`'s "2 of 9: NAME")."""
        self.name, self.duration = name, duration
        self.file = file if file is not None else sys.stderr
        self._bar = None
        self._started: float | None = None  # of the open stage line
        if heading:
            self.file.write(heading + "\n")
            self.file.flush()

    def simulated(self, t: float) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._finish()
            columns, lines = _size(self.file)
            self._bar = tqdm(total=self.duration, desc=self.name, file=self.file, bar_format=BAR_FORMAT,
                             ncols=columns, nrows=lines)
        self._bar.update(t - self._bar.n)

    def stage(self, text: str) -> None:
        self._finish()
        self.file.write(f"{self.name}: {text} ...")
        self.file.flush()
        self._started = time.perf_counter()

    def close(self) -> None:
        self._finish()

    def _finish(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        if self._started is not None:
            self.file.write(f" {time.perf_counter() - self._started:.1f} s\n")
            self.file.flush()
            self._started = None

    def __enter__(self) -> TerminalProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def shows_progress(quiet: bool = False) -> bool:
    """Whether a command shows its progress: on a terminal (stderr) and without `--quiet`. Every
    command decides by this, the bar of simulated time here and a sweep's bar of runs alike."""
    return not quiet and sys.stderr.isatty()


def terminal_progress(
    name: str, duration: float | None = None, *, quiet: bool = False, heading: str = ""
) -> contextlib.AbstractContextManager[TerminalProgress | None]:
    """A `TerminalProgress` on stderr to use with `with`; `nullcontext()` (which gives None) when
    `quiet` or when stderr is not a terminal."""
    if not shows_progress(quiet):
        return contextlib.nullcontext()
    return TerminalProgress(name, duration, file=sys.stderr, heading=heading)
