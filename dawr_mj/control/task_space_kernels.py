"""The task-space output's arithmetic for rows of a batch, fused into a few numba kernels.

`dawr_mj.control.task_space` gets Pinocchio's numbers for each distinct configuration (the point
frame's Jacobian and placement, its classical acceleration, crba) and hands them here: each kernel
runs over all rows at once what the module's formulas (its eqs. i, ii and 'Outputs') do for one.
Every product and solve is numpy's own BLAS or LAPACK call with numpy's arguments
(`dawr_mj.control.numpy_blas`), and every elementwise step is done operation for operation as the
numpy expression it names does it: numba without fastmath neither reorders nor fuses (FMA)
floating-point operations. So each row gets, bit for bit, the numbers of the one-row numpy
formulas (tests/control/test_task_space.py keeps a plain copy of them as the reference: the
chaotic closed loop would amplify any rounding change). Of a product of two NaNs, which NaN comes
out may differ.

A row equal to an earlier one (`first[r] < r`: the twin and the saturated rows before anything
saturates, or rows of one law) copies that row's numbers instead of recomputing them.
"""

from __future__ import annotations

import numba
import numpy as np

from dawr_mj.control.numpy_blas import inverse, matmul, matvec, solve_transposed

SINGULAR_INERTIA = -1
"""What `commands` and `dynamic_inverses` return when a row's M cannot be solved with (numpy's
`np.linalg.solve` raises LinAlgError there)."""


# ---- elementwise steps, one row ---------------------------------------------------------------


@numba.njit(cache=True)
def half_trace(A, out):
    """out = 0.5 * (np.trace(A) * np.eye(3) - A) for A, out (3, 3): L(E) of E, or
    1/2 (tr(W E) I - W E) of W E. numpy's trace adds the diagonal to 0.0 in order."""
    trace = ((0.0 + A[0, 0]) + A[1, 1]) + A[2, 2]
    for i in range(3):
        for j in range(3):
            out[i, j] = 0.5 * (trace * (1.0 if i == j else 0.0) - A[i, j])


@numba.njit(cache=True)
def rotation_error(E, y):
    """y[3:6] = `task_space.rotation_error(E)` for E (3, 3), y (6,)."""
    y[3] = 0.5 * (E[2, 1] - E[1, 2])
    y[4] = 0.5 * (E[0, 2] - E[2, 0])
    y[5] = 0.5 * (E[1, 0] - E[0, 1])


@numba.njit(cache=True)
def skew(w, W):
    """W = pin.skew(w) = [[0, -w2, w1], [w2, 0, -w0], [-w1, w0, 0]] for w (3,)."""
    W[0, 0], W[0, 1], W[0, 2] = 0.0, -w[2], w[1]
    W[1, 0], W[1, 1], W[1, 2] = w[2], 0.0, -w[0]
    W[2, 0], W[2, 1], W[2, 2] = -w[1], w[0], 0.0


@numba.njit(cache=True)
def mirror(A, M):
    """M = np.triu(A) + np.triu(A, 1).T (`RobotModel.inertia` of crba's A): the upper triangle
    mirrored, each entry formed as that sum forms it (x + 0.0 turns -0.0 into 0.0)."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            M[i, j] = A[i, j] + 0.0 if i <= j else 0.0 + A[j, i]


@numba.njit(cache=True)
def posture(q, qd, kp, kd, q_n, out):
    """out = -kp * (q - q_n) - kd * qd (eq. ii's qdd_0), all (nv,)."""
    for j in range(q.shape[0]):
        out[j] = -kp[j] * (q[j] - q_n[j]) - kd[j] * qd[j]


# ---- steps over rows (rows, ...) ----------------------------------------------------------------


@numba.njit(cache=True)
def mirror_upper(A, M):
    """`mirror` of every row: A, M (rows, nv, nv)."""
    for r in range(A.shape[0]):
        mirror(A[r], M[r])


@numba.njit(cache=True)
def wall_force_rows(y, jac, stiffness, radius):
    """y[r, 0] = k_e * (r_s - y[r, 0]) and jac[r, 0] *= -k_e: the pose's n^T (c - p_w) made the
    wall force k_e pen, pen = r_s - n^T (c - p_w) (`TaskSpaceWallForce`)."""
    for r in range(y.shape[0]):
        y[r, 0] = stiffness * (radius - y[r, 0])
        for j in range(jac.shape[2]):
            jac[r, 0, j] *= -stiffness


@numba.njit(cache=True)
def equal_rows(first, bits):
    """first[r] where row r's bits (rows, n) (a float array's int64 view) equal those of row
    first[r], else r: of rows equal in one quantity (first), those equal in another too."""
    same = first.copy()
    for r in range(first.shape[0]):
        e = first[r]
        for j in range(bits.shape[1]):
            if bits[r, j] != bits[e, j]:
                same[r] = r
                break
    return same


@numba.njit(cache=True)
def state_and_command_rows(first, qd_bits, a_y_bits):
    """`equal_rows` twice: of rows with equal q (first), those with equal qd too, and of those,
    the ones with equal a_y too."""
    same_state = equal_rows(first, qd_bits)
    return same_state, equal_rows(same_state, a_y_bits)


@numba.njit(cache=True)
def wall_feedforwards(jac, y, stiffness, out):
    """out = jac[:, 0] * (y[:, 0] / k_e)[:, None] for jac (rows, m, nv), y (rows, m), out (rows,
    nv): J_y[0]^T f_e / k_e of `TaskSpaceWallForce.feedforward_rows`."""
    for r in range(jac.shape[0]):
        scale = y[r, 0] / stiffness
        for j in range(jac.shape[2]):
            out[r, j] = jac[r, 0, j] * scale


@numba.njit(cache=True)
def matvecs(a, x, out):
    """out[r] = a[r] @ x[r] (numpy's `np.matmul(a, x[..., None], False)[..., 0]`) for a (rows, m, n), x
    (rows, n) and out (rows, m), rows contiguous."""
    for r in range(a.shape[0]):
        matvec(a[r], x[r], out[r])


# ---- the fused kernels --------------------------------------------------------------------------


@numba.njit(cache=True)
def poses(first, jac6, placement, R0, axes, origin, E, L, y, jac):
    """y and J_y of the pose output ('Outputs' of `dawr_mj.control.task_space`) at every row:
    y = [A (c - o), 1/2 vee(E - E^T)], E = R R_0^T, L = L(E), J_y = [A J_c; L J_w].

    first (rows,): each row's first equal row; jac6 (rows, 6, nv): the point frame's Jacobian
    [J_c; J_w]; placement (rows, 4, 4): its homogeneous placement [R c; 0 1]; R0 (3, 3), axes
    (3, 3) (A), origin (3,) (o); jac6 and placement are read at the first rows only, and jac6's
    other rows are filled with them. Out: E, L (rows, 3, 3), y (rows, 6), jac (rows, 6, nv)."""
    R = np.empty((3, 3))
    offset = np.empty(3)
    for r in range(first.shape[0]):
        e = first[r]
        if e != r:
            jac6[r], E[r], L[r], y[r], jac[r] = jac6[e], E[e], L[e], y[e], jac[e]
            continue
        R[:, :] = placement[r, :3, :3]
        matmul(R, R0, E[r], True)  # R @ R0.T
        half_trace(E[r], L[r])
        for i in range(3):
            offset[i] = placement[r, i, 3] - origin[i]
        matvec(axes, offset, y[r, :3])
        rotation_error(E[r], y[r])
        matmul(axes, jac6[r, :3], jac[r, :3], False)
        matmul(L[r], jac6[r, 3:], jac[r, 3:], False)


@numba.njit(cache=True)
def biases(first, jac6, E, L, acc, qd, axes, bias):
    """b_y = Jdot_y qd of the pose output at every row: [A a_c, L(E) w' + 1/2 (tr(W E) I - W E) w]
    with w = J_w qd, W = [w]x and acc (rows, 6) the point's classical acceleration [a_c; w'] at
    qdd = 0. first (rows,): each row's first row with equal q and qd. Out: bias (rows, 6)."""
    w = np.empty(3)
    W = np.empty((3, 3))
    WE = np.empty((3, 3))
    Ldot = np.empty((3, 3))
    angular, rate = np.empty(3), np.empty(3)
    for r in range(first.shape[0]):
        e = first[r]
        if e != r:
            bias[r] = bias[e]
            continue
        matvec(jac6[r, 3:], qd[r], w)
        skew(w, W)
        matmul(W, E[r], WE, False)
        half_trace(WE, Ldot)
        matvec(axes, acc[r, :3], bias[r, :3])
        matvec(L[r], acc[r, 3:], angular)
        matvec(Ldot, w, rate)
        for i in range(3):
            bias[r, 3 + i] = angular[i] + rate[i]


@numba.njit(cache=True)
def _dynamic_inverse(M, jac, out):
    """out = J^# = M^-1 J_y^T (J_y M^-1 J_y^T)^-1 (nv, m) of M (nv, nv), J_y (m, nv), as
    `np.linalg.solve`, `@` and `np.linalg.inv` compute it; NaN where the Gram matrix is singular
    (a singular pose, or a rotation error of 90 degrees, where L(E) is: the command is undefined,
    and NaN lets the loop report the row as diverged). Returns `SINGULAR_INERTIA` if M is."""
    m, nv = jac.shape
    minv_jt_t = np.empty((m, nv))
    if solve_transposed(M, jac, minv_jt_t) > 0:
        return SINGULAR_INERTIA
    minv_jt = minv_jt_t.T.copy()
    gram = np.empty((m, m))
    matmul(jac, minv_jt, gram, False)
    gram_inverse = np.empty((m, m))
    if inverse(gram, gram_inverse) > 0:
        out[:, :] = np.nan
        return 0
    matmul(minv_jt, gram_inverse, out, False)
    return 0


@numba.njit(cache=True)
def dynamic_inverses(M, jac, out):
    """`_dynamic_inverse` of every row: M (rows, nv, nv), jac (rows, m, nv), out (rows, nv, m)."""
    for r in range(M.shape[0]):
        if _dynamic_inverse(M[r], jac[r], out[r]) == SINGULAR_INERTIA:
            return SINGULAR_INERTIA
    return 0


@numba.njit(cache=True)
def commands(first, same, crba, jac, bias, q, qd, a_y, kp, kd, q_n, M, inv, qdd):
    """Eq. (ii) at every row: qdd = J^# (a_y - b_y) + N qdd_0, formed as
    (J^# (a_y - b_y) + qdd_0) - J^# (J_y qdd_0), with M from crba's upper triangle.

    first (rows,): each row's first row with equal q; same (rows,): with equal q, qd and a_y
    (its qdd is copied); crba (rows, nv, nv); jac (rows, m, nv); bias, a_y (rows, m); q, qd
    (rows, nv); kp, kd, q_n (nv,) the posture task. Out: M (rows, nv, nv), inv (rows, nv, m) J^#,
    qdd (rows, nv). Returns `SINGULAR_INERTIA` if some M is singular."""
    rows, m, nv = jac.shape
    qdd_0 = np.empty(nv)
    error = np.empty(m)
    task, nulled, back = np.empty(nv), np.empty(m), np.empty(nv)
    for r in range(rows):
        e = first[r]
        if e != r:
            M[r], inv[r] = M[e], inv[e]
        else:
            mirror(crba[r], M[r])
            if _dynamic_inverse(M[r], jac[r], inv[r]) == SINGULAR_INERTIA:
                return SINGULAR_INERTIA
        if same[r] != r:
            qdd[r] = qdd[same[r]]
            continue
        posture(q[r], qd[r], kp, kd, q_n, qdd_0)
        for i in range(m):
            error[i] = a_y[r, i] - bias[r, i]
        matvec(inv[r], error, task)
        matvec(jac[r], qdd_0, nulled)
        matvec(inv[r], nulled, back)
        for j in range(nv):
            qdd[r, j] = (task[j] + qdd_0[j]) - back[j]
    return 0
