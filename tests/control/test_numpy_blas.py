"""numpy's BLAS and LAPACK from numba (dawr_mj.control.numpy_blas): each call gives numpy's own
numbers, bit for bit, for the shapes and layouts the task-space kernels use, on random and on
special numbers."""

import numpy as np
import pytest

from dawr_mj.control import numpy_blas
from tests.control.numbers import same, special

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
