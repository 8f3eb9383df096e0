"""The commands' exit codes, and SIGTERM taken as Ctrl-C by the commands that run long (sweep, study,
replay)."""

from __future__ import annotations

import contextlib
import signal

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_ROW_FAILED = 3
"""`run`, `compare`: a row's law failed mid-run (it raised or gave back what is not x_c); every
other row, and the files, were written as usual."""
EXIT_INTERRUPTED = 130  # the shell's code for SIGINT
EXIT_TERMINATED = 143  # the shell's code for SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM during a sweep or a replay: raised where the command is, so that it stops as on
    Ctrl-C (workers ended and finished runs kept, the viewer stopped) rather than dying with what
    it started still running."""


@contextlib.contextmanager
def terminate_as_interrupt():
    def stop(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # once: a second one must not cut the clean-up short
        raise Terminated

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def stopped(stop: KeyboardInterrupt) -> tuple[str, int]:
    """What stopped a sweep, as its message begins, and the exit code."""
    if isinstance(stop, Terminated):
        return "terminated (SIGTERM)", EXIT_TERMINATED
    return "interrupted", EXIT_INTERRUPTED
