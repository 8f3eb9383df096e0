"""Figures saved in forked workers (io/figures/background.py): the same bytes as in this process,
a worker's error raised here, each worker started as asked."""

from __future__ import annotations

import os

import numpy as np
import pytest

from dawr_mj.io.figures.background import figures_in_background
from dawr_mj.io.figures.options import FigureOptions
from dawr_mj.io.figures.overlay import write_figures
from tests.io.figures.test_layout import LIMIT, _result

LAWS = ["none", "daw", "clamp"]


def _write(out, workers, **kwargs):
    out.mkdir()
    with figures_in_background(_result(LAWS, [3.0, 2.0]), out, effort_limit=np.full(2, LIMIT),
                               workers=workers, **kwargs) as files:
        listed = list(files)
    return listed, files


@pytest.mark.parametrize("fmt", ["png", "svg"])
def test_workers_write_the_bytes_this_process_writes(tmp_path, fmt):
    options = FigureOptions(fmt=fmt)
    here = write_figures(_result(LAWS, [3.0, 2.0]), tmp_path, effort_limit=np.full(2, LIMIT), options=options)
    listed, files = _write(tmp_path / "workers", 2, options=options)
    assert [p.name for p in listed] == [p.name for p in files] == [p.name for p in here] == \
        [f"{stem}.{fmt}" for stem in ("overlay", *LAWS)]
    for a, b in zip(here, files, strict=True):
        assert a.read_bytes() == b.read_bytes()


def test_a_workers_error_is_raised_here(tmp_path):
    a_file = tmp_path / "not a folder"
    a_file.write_text("kept")
    with pytest.raises(OSError) as caught, figures_in_background(
            _result(LAWS, [3.0, 2.0]), a_file, effort_limit=np.full(2, LIMIT), workers=2):
        pass
    assert str(a_file) in str(caught.value)
    assert a_file.read_text() == "kept"


def _mark_worker(folder=None):
    (folder / str(os.getpid())).write_text("started")


def test_each_worker_runs_worker_start_and_none_is_this_process(tmp_path):
    starts = tmp_path / "starts"
    starts.mkdir()
    _write(tmp_path / "out", 2, worker_start=lambda: _mark_worker(starts))
    pids = {int(p.name) for p in starts.iterdir()}
    assert 1 <= len(pids) <= 2 and os.getpid() not in pids
