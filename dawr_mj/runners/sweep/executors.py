"""Where a sweep's chunks run: a process pool on this machine, or Ray tasks on a cluster.

An executor is a context manager whose `map_unordered(fn, job, chunks)` calls `fn(job, chunk)`
for every chunk elsewhere and yields the results as they finish (completion order, not input
order: the sweep sorts its table, so nothing downstream depends on it). `fn` must catch its own
per-run failures; an exception that escapes means the machinery itself broke (a worker process
died) and is raised as `ExecutorError`.

Workers never outlive the sweep: on any exception leaving the `with` block (Ctrl-C, SIGTERM
turned into one by the CLI, an error) the local pool kills them at once instead of waiting for
their chunks, and each worker also dies with its parent process when that is killed outright
(SIGKILL): see `_die_with`.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import select
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from dawr_mj.errors import DawrError
from dawr_mj.runners.lifetime import die_with_parent

EXECUTORS = ("local", "ray")


class ExecutorError(DawrError):
    """The executor could not start, or lost a worker; finished chunks are already on disk."""


def default_workers() -> int:
    return os.cpu_count() or 1


class LocalExecutor:
    """A `ProcessPoolExecutor` on this machine, `workers` processes.

    Workers start with `forkserver` where the platform has it (a clean process, forked from a
    server that has already imported the simulator, so each start is cheap) and `spawn`
    elsewhere; never plain `fork`, which copies a parent that may hold threads (tqdm, MuJoCo).
    """

    def __init__(self, workers: int | None = None):
        self.workers = workers or default_workers()
        self._pool: ProcessPoolExecutor | None = None

    @property
    def slots(self) -> int:
        """How many chunks run at once."""
        return self.workers

    def __enter__(self) -> LocalExecutor:
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        if context.get_start_method() == "forkserver":
            context.set_forkserver_preload(["dawr_mj.runners.sweep.runner"])
        self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=context,
                                         initializer=_die_with, initargs=(os.getpid(),))
        return self

    def __exit__(self, exc_type, exc, traceback) -> None:
        if self._pool is None:
            return
        if exc_type is not None:  # interrupted or failed: the running chunks' results would be dropped
            for process in list((self._pool._processes or {}).values()):  # no public API before 3.14
                process.kill()
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None

    def map_unordered(self, fn: Callable, job: Any, chunks: Sequence[Any]) -> Iterator[Any]:
        if self._pool is None:
            raise ExecutorError("LocalExecutor runs chunks only inside its `with` block")
        with _signals_held():  # submit starts the workers: one half-started would be missing from the pool
            pending: set[Future] = {self._pool.submit(fn, job, chunk) for chunk in chunks}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                try:
                    yield future.result()
                except Exception as exc:  # BrokenProcessPool: a worker died (e.g. killed, segfault)
                    raise ExecutorError(f"a worker process failed ({type(exc).__name__}: {exc}); the "
                                        f"finished runs are kept: rerun with --resume") from exc


@contextlib.contextmanager
def _signals_held(signals=(signal.SIGINT, signal.SIGTERM)):
    """Hold SIGINT and SIGTERM until the block ends, then act on the first as it would have been.

    Starting a worker forks it before the pool records it; an interrupt in between would leave a
    worker the pool does not know (and so does not stop). Only the main thread handles signals,
    so elsewhere this holds nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {sig: signal.signal(sig, lambda signum, frame: caught.append(signum)) for sig in signals}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)  # None: not set from Python
        if caught:
            signal.raise_signal(caught[0])


ORPHAN_POLL_SECONDS = 0.5
"""Where there is no pidfd (not Linux): how often a worker checks that its sweep still runs."""


def _die_with(owner: int) -> None:
    """Worker initializer: end when the sweep process `owner` ends, however it ends; leave Ctrl-C
    to the sweep (it stops its workers itself, without a traceback from each).

    Without this a SIGKILLed sweep leaves its workers waiting for chunks forever, holding the
    sweep's stdout open, so that a pipe or a CI log never ends. The parent of a worker is the
    fork server, not the sweep, and the fork server lives as long as any worker does: so a
    thread watches the sweep itself (a pidfd, readable once it has ended, zombie or not) and
    exits. PR_SET_PDEATHSIG covers a worker whose own parent ends (the fork server, or the sweep
    under `spawn`).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()  # where it cannot (no prctl), the watch below still works
    try:
        watch = os.pidfd_open(owner)
    except ProcessLookupError:  # the sweep ended while this worker started
        os._exit(1)
    except (AttributeError, OSError):  # no pidfd here (not Linux, or an old kernel): poll instead
        watch = None
    threading.Thread(target=_exit_when_ended, args=(owner, watch), name="sweep-watch", daemon=True).start()


def _exit_when_ended(owner: int, watch: int | None) -> None:
    if watch is not None:
        select.select([watch], [], [])
    else:
        while _running(owner):
            time.sleep(ORPHAN_POLL_SECONDS)
    os._exit(1)


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, PermissionError):  # gone, or its pid reused by another user's process
        return False
    return True


class RayExecutor:
    """Ray tasks, one per chunk, on the cluster at `address` or on a local Ray started here.

    A Ray already initialised in this process is used as it is (and left running). Otherwise,
    with an address, `ray.init(address=...)` joins that cluster (every node needs the scenario
    files at the same paths; this package's source is shipped with the job), and without one a
    local Ray with `workers` CPUs is started for the sweep; either is shut down after it.
    `workers` also caps the chunks in flight on a cluster, so a sweep can be kept from taking
    all of it.
    """

    def __init__(self, workers: int | None = None, address: str | None = None):
        self.workers = workers
        self.address = address
        # here, not on entry: a missing Ray or a wrong address fails before any work or file
        self._module = import_ray(local=address is None)
        if address is not None and not self._module.is_initialized():
            _require_listening(address)
        self._ray: Any = None
        self._owns = False

    def __enter__(self) -> RayExecutor:
        ray = self._module
        if not ray.is_initialized():
            ours = signal.getsignal(signal.SIGTERM)
            try:
                if self.address is not None:
                    ray.init(address=self.address, logging_level="WARNING", runtime_env=_runtime_env())
                else:
                    ray.init(num_cpus=self.workers or default_workers(), include_dashboard=False,
                             logging_level="WARNING", runtime_env=_runtime_env())
            except Exception as exc:  # ConnectionError, a version mismatch, no free port, ...
                where = f"join the Ray cluster at {self.address}" if self.address else "start a local Ray"
                raise ExecutorError(f"could not {where}: {type(exc).__name__}: {exc}") from None
            finally:
                _keep_sigterm_handler(ours)
            self._owns = True
        self._ray = ray
        return self

    @property
    def slots(self) -> int:
        """How many chunks run at once: `workers`, or the cluster's CPUs."""
        if self.workers:
            return self.workers
        if self._ray is None:
            return default_workers()
        return max(1, int(self._ray.cluster_resources().get("CPU", 1)))

    def __exit__(self, *exc) -> None:
        if self._owns:
            self._ray.shutdown()
        self._ray, self._owns = None, False

    def map_unordered(self, fn: Callable, job: Any, chunks: Sequence[Any]) -> Iterator[Any]:
        ray = self._ray
        if ray is None:
            raise ExecutorError("RayExecutor runs chunks only inside its `with` block")
        task = ray.remote(num_cpus=1)(fn)
        job_ref = ray.put(job)  # shipped once, not once per chunk
        limit = self.workers or len(chunks)
        queue = list(reversed(chunks))
        pending: list = []
        while queue or pending:
            while queue and len(pending) < limit:
                pending.append(task.remote(job_ref, queue.pop()))
            done, pending = ray.wait(pending, num_returns=1)
            try:
                yield ray.get(done[0])
            except Exception as exc:  # RayTaskError, WorkerCrashedError: the task itself broke
                raise ExecutorError(f"a Ray task failed ({type(exc).__name__}: {exc}); the finished "
                                    f"runs are kept: rerun with --resume") from exc


def _keep_sigterm_handler(handler) -> None:
    """`ray.init` makes SIGTERM a bare sys.exit; a handler this process set itself (the CLI's,
    which stops a sweep as Ctrl-C does) is put back."""
    if callable(handler) and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, handler)


LOOPBACK_ONLY = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
"""Ray reads this when imported: "0" keeps a local Ray on 127.0.0.1 instead of this machine's
network address (Ray otherwise swaps a loopback node address for a reachable one)."""


def import_ray(*, local: bool = True):
    """Ray, or a clear error saying how to install it (it is an optional extra).

    With `local`, a Ray that this process will start keeps to loopback (see LOOPBACK_ONLY); it
    takes effect only if Ray has not been imported yet.
    """
    if local:
        os.environ.setdefault(LOOPBACK_ONLY, "0")
    try:
        import ray
    except ImportError:
        raise ExecutorError(
            "the 'ray' executor needs Ray, which is not installed; install it with "
            "pip install 'dawr_mj[ray]' (or use --executor local)"
        ) from None
    return ray


def _require_listening(address: str, timeout: float = 5.0) -> None:
    """Fail fast on a `host:port` nothing listens on: Ray itself retries for minutes."""
    host, sep, port = address.rpartition(":")
    if not sep or "://" in address or not port.isdigit():
        return  # "auto", "ray://...": Ray resolves those itself
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise ExecutorError(f"no Ray cluster answers at {address} ({exc.strerror or exc}); "
                            "give the head node's host:port (as `ray start --head` prints it)") from None


def _runtime_env() -> dict:
    """Ship this package's source to the workers so they run the driver's code, not an install."""
    package = Path(__file__).resolve().parents[2]  # dawr_mj/, three folders up from runners/sweep/
    return {"py_modules": [str(package)]}


def make_executor(kind: str, *, workers: int | None = None, address: str | None = None):
    if kind == "local":
        if address is not None:
            raise ExecutorError("--address is for --executor ray; the local executor runs here")
        return LocalExecutor(workers)
    if kind == "ray":
        return RayExecutor(workers, address)
    raise ExecutorError(f"unknown executor '{kind}'; allowed: {', '.join(EXECUTORS)}")
