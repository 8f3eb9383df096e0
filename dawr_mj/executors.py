"""Where a sweep's chunks run: a process pool on this machine, or Ray tasks on a cluster.

An executor is a context manager whose `map_unordered(fn, job, chunks)` calls `fn(job, chunk)`
for every chunk elsewhere and yields the results as they finish (completion order, not input
order: the sweep sorts its table, so nothing downstream depends on it). `fn` must catch its own
per-run failures; an exception that escapes means the machinery itself broke (a worker process
died) and is raised as `ExecutorError`.
"""

from __future__ import annotations

import multiprocessing
import os
import socket
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from dawr_mj.errors import DawrError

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
            context.set_forkserver_preload(["dawr_mj.sweep"])
        self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=context)
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def map_unordered(self, fn: Callable, job: Any, chunks: Sequence[Any]) -> Iterator[Any]:
        if self._pool is None:
            raise ExecutorError("LocalExecutor runs chunks only inside its `with` block")
        pending: set[Future] = {self._pool.submit(fn, job, chunk) for chunk in chunks}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                try:
                    yield future.result()
                except Exception as exc:  # BrokenProcessPool: a worker died (e.g. killed, segfault)
                    raise ExecutorError(f"a worker process failed ({type(exc).__name__}: {exc}); the "
                                        f"finished runs are kept: rerun with --resume") from exc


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
            try:
                if self.address is not None:
                    ray.init(address=self.address, logging_level="WARNING", runtime_env=_runtime_env())
                else:
                    ray.init(num_cpus=self.workers or default_workers(), include_dashboard=False,
                             logging_level="WARNING", runtime_env=_runtime_env())
            except Exception as exc:  # ConnectionError, a version mismatch, no free port, ...
                where = f"join the Ray cluster at {self.address}" if self.address else "start a local Ray"
                raise ExecutorError(f"could not {where}: {type(exc).__name__}: {exc}") from None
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
    return {"py_modules": [os.path.dirname(os.path.abspath(__file__))]}  # this package's folder


def make_executor(kind: str, *, workers: int | None = None, address: str | None = None):
    if kind == "local":
        if address is not None:
            raise ExecutorError("--address is for --executor ray; the local executor runs here")
        return LocalExecutor(workers)
    if kind == "ray":
        return RayExecutor(workers, address)
    raise ExecutorError(f"unknown executor '{kind}'; allowed: {', '.join(EXECUTORS)}")
