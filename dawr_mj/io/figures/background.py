"""A run's figures saved in other processes while the run writes its other files.

Laying out and rendering a figure (matplotlib's constrained layout, Agg, the PNG encoder) is most
of a figure's cost and runs on one core. `figures_in_background` draws every figure's artists
here (`overlay.draw_figures`: the per-law figures take the overlay's y-limits), then has worker
processes lay out, render and write one figure each while the caller goes on (writing the
recording, in a run), and waits for them when its block ends. The workers are forked from this
process, so each finds the drawn figures in its memory (nothing is pickled but a file name) and
saves exactly the bytes this process would: a figure depends on its artists only.

With `workers` of 1 or less, or where processes cannot be forked, the figures are saved here
when the block ends: the same files, one after the other. Forking a process with threads it did
not start is risky (a Jupyter kernel, a user's program), so only the `dawr-mj` command asks for
workers (one per CPU); the Python API saves in its own process unless it asks.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from dawr_mj.io.figures.options import DEFAULT_FIGURES, FigureOptions
from dawr_mj.io.figures.overlay import draw_figures, save_as_chosen
from dawr_mj.sim.trace import RunResult

_DRAWN: dict = {}
"""The figures a worker saves ({file path: (figure, options)}), set before the workers are forked."""


@contextmanager
def figures_in_background(result: RunResult, out_dir: Path, *, effort_limit: np.ndarray | None = None,
                          options: FigureOptions = DEFAULT_FIGURES, workers: int | None = 1,
                          worker_start: Callable[[], None] | None = None) -> Iterator[list[Path]]:
    """overlay.FMT and one COMP.FMT per compensator in out_dir, written while the block runs (see
    the module docstring); yields their paths (in `draw_figures`' order), each written once the
    block is left, or the first worker's error is raised there. `workers`: processes to save them
    in (None: one per CPU; at most one per figure); `worker_start`: run first in each worker (e.g.
    to die with this process)."""
    figures = draw_figures(result, effort_limit=effort_limit, options=options)
    paths = {Path(out_dir) / options.file_name(stem): fig for stem, fig in figures.items()}
    workers = min(workers or os.cpu_count() or 1, len(paths))
    if workers <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        yield list(paths)
        for path, fig in paths.items():
            save_as_chosen(fig, path, options)
        return
    _DRAWN.update({path: (fig, options) for path, fig in paths.items()})
    try:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"),
                                 initializer=worker_start) as pool:
            saved: list[Future] = [pool.submit(_save_drawn, path) for path in paths]
            yield list(paths)
            for future in saved:
                future.result()  # a worker's exception, raised here
    finally:
        _DRAWN.clear()


def _save_drawn(path: Path) -> None:
    """In a worker: save the figure drawn for `path` before the fork."""
    fig, options = _DRAWN[path]
    save_as_chosen(fig, path, options)
