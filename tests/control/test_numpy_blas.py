"""numpy's BLAS and LAPACK from numba (dawr_mj.control.numpy_blas): each call gives numpy's own
numbers, bit for bit, for the shapes and layouts the task-space kernels use, on random and on
special numbers, with the backend this process found and, in a subprocess, with numpy calls
(DAWR_MJ_NUMPY_BLAS=numpy); a task-space scenario writes the same bytes with both."""

import filecmp
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dawr_mj.control import numpy_blas, task_space_kernels
from tests.control.numbers import same, special

ROOT = Path(__file__).resolve().parents[2]
NUMPY_CALLS = {**os.environ, numpy_blas.FORCE_NUMPY_CALLS: "numpy"}

SHAPES = [(3, 3, 3), (3, 3, 7), (6, 7, 6), (7, 6, 6)]  # (m, n, p) of the kernels' products


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning", "ignore:overflow:RuntimeWarning")
@pytest.mark.parametrize("m, n, p", SHAPES)
def test_products_are_numpys_matmul_bit_for_bit(m, n, p):
    rng = np.random.default_rng(m * 100 + n * 10 + p)
    for seed in range(200):
        a, b = (rng.normal(size=(m, n)), rng.normal(size=(n, p))) if seed % 2 else (
            special((m, n), seed), special((n, p), seed + 1))
        out = np.empty((m, p))
        numpy_blas.matmul(a, b, out, False)
        assert same(out, a @ b)
        bt = b.T.copy()
        numpy_blas.matmul(a, bt, out, True)
        assert same(out, a @ bt.T)
        x, y = b[:, 0].copy(), np.empty(m)
        numpy_blas.matvec(a, x, y)
        assert same(y, np.matmul(a[None], x[None, :, None])[0, :, 0])


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
def test_solves_are_numpys_linalg_bit_for_bit():
    rng = np.random.default_rng(3)
    for _ in range(300):
        a = rng.normal(size=(7, 7)) + 3.0 * np.eye(7)
        b = rng.normal(size=(7, 6))
        xt = np.empty((6, 7))
        assert numpy_blas.solve_transposed(a, b.T.copy(), xt) == 0
        assert same(xt.T, np.linalg.solve(a, b))
        g, g_inverse = a[:6, :6], np.empty((6, 6))
        assert numpy_blas.inverse(g, g_inverse) == 0
        assert same(g_inverse, np.linalg.inv(g))


def test_a_singular_matrix_is_reported_as_numpy_raises_for_it():
    singular = np.ones((6, 6))
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.inv(singular)
    assert numpy_blas.inverse(singular, np.empty((6, 6))) > 0


def test_the_backend_is_numpys_openblas_where_the_wheel_has_it_unless_numpy_calls_are_forced():
    forced = os.environ.get(numpy_blas.FORCE_NUMPY_CALLS) == "numpy"
    library = numpy_blas.numpy_openblas()
    assert numpy_blas.LIBRARY == (None if forced else library)
    assert numpy_blas.BACKEND == ("numpy's OpenBLAS" if numpy_blas.LIBRARY else "numpy calls")


def test_the_functions_calling_the_backend_and_only_they_are_cached_in_its_folder():
    cached_per_backend = [numpy_blas.inverse, task_space_kernels.poses, task_space_kernels.biases,
                          task_space_kernels.matvecs, task_space_kernels.dynamic_inverses,
                          task_space_kernels.commands]
    for kernel in cached_per_backend:
        assert Path(kernel.stats.cache_path).name == numpy_blas.CACHE_FOLDER, kernel
    for kernel in (task_space_kernels.skew, task_space_kernels.mirror_upper, numpy_blas.matmul):
        assert Path(kernel.stats.cache_path).name == "__pycache__", kernel


def test_numpy_calls_give_the_same_bits_in_a_process_that_forces_them():
    here = Path(__file__).relative_to(ROOT)
    run = subprocess.run(
        [sys.executable, "-m", "pytest", str(here), "-q", "-n", "0", "-p", "no:cacheprovider",
         "-k", "not forces_them and not both_backends"],
        cwd=ROOT, env=NUMPY_CALLS, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "8 passed" in run.stdout, run.stdout
    backend = subprocess.run(
        [sys.executable, "-c", "from dawr_mj.control import numpy_blas; print(numpy_blas.BACKEND)"],
        cwd=ROOT, env=NUMPY_CALLS, capture_output=True, text=True, check=True)
    assert backend.stdout.strip() == "numpy calls"


@pytest.mark.slow
def test_a_task_space_scenario_writes_the_same_bytes_with_both_backends(tmp_path):
    def run(env, out):
        subprocess.run(
            [sys.executable, "-m", "dawr_mj.runners.cli", "run", "scenarios/panda_force_wall.yaml",
             "--set", "duration=1.8", "--set", "disturbances.0.end=1.7",  # the pull saturates joint 6
             "--no-rerun", "--no-sensitivity", "-q", "--out", str(out)],
            cwd=ROOT, env=env, check=True)
        return out

    unforced = {k: v for k, v in os.environ.items() if k != numpy_blas.FORCE_NUMPY_CALLS}
    found = run(unforced, tmp_path / "found")
    forced = run(NUMPY_CALLS, tmp_path / "numpy_calls")
    for name in ("traces.parquet", "metrics.json"):
        assert filecmp.cmp(found / name, forced / name, shallow=False), name
