"""The task-space kernels (dawr_mj.control.task_space_kernels): each elementwise step against the
numpy expression it names, bit for bit, on random and special numbers (their products and solves
are `numpy_blas`'s, tested there; the fused kernels against the one-row formulas in test_task_space)."""

import numpy as np
import pinocchio as pin
import pytest

from dawr_mj.control import task_space_kernels as kernels
from dawr_mj.control.task_space import rotation_error
from tests.control.numbers import same, special


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning", "ignore:overflow:RuntimeWarning")
def test_each_kernel_does_what_its_numpy_expression_does_bit_for_bit():
    """The numba steps between the products (dawr_mj.control.task_space_kernels) against the numpy expressions
    of the one-row formulas, on random and special numbers."""
    for seed in range(50):
        A, w = special((5, 3, 3), seed), special((5, 3), seed + 100)
        A[0] = [[-0.0, 1.0, 0.0], [-0.0, -0.0, 2.0], [0.0, -0.0, -0.0]]  # a trace of -0.0s
        for r in range(5):
            out, y, W = np.empty((3, 3)), np.zeros(6), np.empty((3, 3))
            kernels.half_trace(A[r], out)
            kernels.rotation_error(A[r], y)
            kernels.skew(w[r], W)
            assert same(out, 0.5 * (np.trace(A[r]) * np.eye(3) - A[r]))
            assert same(y[3:], rotation_error(A[r])) and same(W, pin.skew(w[r]))
        crba = special((3, 7, 7), seed + 200)
        M = np.empty_like(crba)
        kernels.mirror_upper(crba, M)
        assert all(same(M[r], np.triu(crba[r]) + np.triu(crba[r], 1).T) for r in range(3))
        q, qd = special((4, 7), seed + 300), special((4, 7), seed + 400)
        kp, kd, q_n = special(7, seed + 500), special(7, seed + 600), special(7, seed + 700)
        for r in range(4):
            posture = np.empty(7)
            kernels.posture(q[r], qd[r], kp, kd, q_n, posture)
            assert same(posture, -kp * (q[r] - q_n) - kd * qd[r])
        y, jac = special((4, 6), seed + 800), special((4, 6, 7), seed + 900)
        y_np, jac_np = y.copy(), jac.copy()
        kernels.wall_force_rows(y, jac, 5000.0, 0.02)
        for r in range(4):
            y_np[r, 0] = 5000.0 * (0.02 - y_np[r, 0])
            jac_np[r, 0] *= -5000.0
        assert same(y, y_np) and same(jac, jac_np)


def test_equal_rows_keeps_the_rows_equal_in_every_bit():
    first = np.array([0, 0, 0, 3, 3])
    x = np.array([[1.0, 2.0], [1.0, 2.0], [1.0, -0.0], [np.nan, 0.0], [np.nan, 0.0]])
    x[2, 1] = 0.0
    x[0, 1] = x[1, 1] = -0.0  # -0.0 and 0.0 are not the same bits
    assert kernels.equal_rows(first, x.view(np.int64)).tolist() == [0, 0, 2, 3, 3]
