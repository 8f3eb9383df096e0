"""The processes dawr-mj starts end with it, however it ends.

Ctrl-C and SIGTERM are handled where the processes are started (a sweep kills its workers,
replay stops its viewer). SIGKILL runs no handler, so the kernel does it: Linux's
PR_SET_PDEATHSIG sends a process a signal when its parent ends (precisely, when the thread that
started it ends: dawr-mj starts them from its main thread). The request outlives exec, so it also
holds for a program dawr-mj runs (the rerun viewer), made between fork and exec.

- `die_with_parent()`: from inside the child, e.g. a sweep worker as it starts.
- `dying_with_this_process()`: a `preexec_fn` for `subprocess.Popen`.

Elsewhere than on Linux neither can do anything: a sweep worker also watches its sweep itself
(runners/sweep/executors.py).

And how the `dawr-mj` process itself starts (`prepare_process()`) and ends once its work is done
(`exit_skipping_teardown(code)`).
"""

from __future__ import annotations

import atexit
import ctypes
import os
import signal
import sys
from collections.abc import Callable
from typing import NoReturn

PR_SET_PDEATHSIG = 1
"""Linux prctl(2) option: the signal a process receives when its parent ends."""


def _prctl() -> Callable | None:
    """libc's prctl(2), or None where there is none (not Linux, a libc without it)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None


def die_with_parent(sig: int = signal.SIGKILL) -> bool:
    """Have this process receive `sig` once its parent ends; False where that cannot be asked."""
    prctl = _prctl()
    return prctl is not None and prctl(PR_SET_PDEATHSIG, sig, 0, 0, 0) == 0


def dying_with_this_process() -> Callable[[], None] | None:
    """A `preexec_fn` for `subprocess.Popen` called from the main thread: the program it starts
    is SIGKILLed once this process ends (SIGKILL included). None where the kernel cannot do that."""
    prctl = _prctl()  # looked up here: the forked child, a copy of a process with threads, only calls it
    if prctl is None:
        return None
    parent = os.getpid()

    def preexec() -> None:
        prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:  # the parent ended before the request was made: no signal will come
            os._exit(1)

    return preexec


COMMAND_ENVIRONMENT = {"MUJOCO_GL": "disable"}
"""Set in the `dawr-mj` process unless the user's environment sets them: no command renders with
MuJoCo (the viewer is rerun's), and MuJoCo's default OpenGL backend, GLFW, took 0.1 s of every
import of MuJoCo to load. Not set by importing dawr_mj: a Python caller's process is its own."""


def prepare_process() -> None:
    """What the `dawr-mj` process sets before a command: `COMMAND_ENVIRONMENT`."""
    for name, value in COMMAND_ENVIRONMENT.items():
        os.environ.setdefault(name, value)


def exit_skipping_teardown(code: int) -> NoReturn:
    """End this process with exit status `code`: the exit handlers run (rerun's flush, Ray's
    shutdown, multiprocessing's joins, coverage's save) and stdout and stderr are flushed, but the
    interpreter's teardown is skipped. Freeing a run's objects one by one (matplotlib's figures,
    MuJoCo's and Pinocchio's models, numba's compiled code) took 0.7 to 1.9 s after the work was
    done, and nothing of it is seen: every file is written and closed (atomically) before."""
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe or stream: nobody reads it any more
            pass
    os._exit(code)
