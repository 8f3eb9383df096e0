"""The paper's dynamic anti-windup compensator, eq. (18)."""

from __future__ import annotations

import numba
import numpy as np

from dawr_mj.compensators.base import Compensator, StepSignals
from dawr_mj.compensators.declaration import BuiltIn


@numba.njit(cache=True)
def eq18_step(x_c, x_aw, e, excess_accel, kp, kd, h, x_c_next):
    """One semi-implicit Euler step of eq. (18) and eq. (8), in place on x_aw; see the class."""
    rows, m = x_c.shape
    for r in range(rows):
        for j in range(m):
            p, w = x_aw[r, 0, j], x_aw[r, 1, j]
            x_c_next[r, j] = x_c[r, j] + h * (e[r, j] + p)
            w_next = w + h * (-kp[j] * p - kd[j] * w + excess_accel[r, j])
            x_aw[r, 1, j] = w_next
            x_aw[r, 0, j] = p + h * w_next


class DynamicAntiWindup(Compensator):
    """Eq. (18), per output j with x_aw = (p, w):

        x_aw' = (A_p + B_p D_c) x_aw + B_p J_y M(q)^-1 (u - sat(u)),   xi = -B_c x_aw
        i.e.  p' = w,   w' = -kp p - kd w + excess_accel,   x_c' = e + p

    x_aw observes psi_bar - psi (eqs. 28, 29), so the integrator sees the error of the unsaturated
    loop. Discretised as the plant is (semi-implicit Euler): x_c uses p_k; w is advanced first and
    p then integrates the new w, which keeps Theorem 1's identity exact in discrete time.
    """

    name = "daw"
    needs_excess_accel = True
    uses_x_aw = True

    def advance(self, s: StepSignals) -> np.ndarray:
        x_c_next = np.empty_like(s.x_c)
        eq18_step(s.x_c, self.x_aw, s.e, s.excess_accel, self.gains.kp, self.gains.kd, s.h, x_c_next)
        return x_c_next

    def advance_in_place(self, s: StepSignals) -> None:
        """`advance` writing x_c+ over s.x_c (each entry reads only its own x_c first)."""
        eq18_step(s.x_c, self.x_aw, s.e, s.excess_accel, self.gains.kp, self.gains.kd, s.h, s.x_c)


LAW = BuiltIn(
    DynamicAntiWindup, rank=20, description="The paper's compensator, eq. (18).",
    colour=(0, 114, 178),  # blue (Okabe-Ito)
    marker="s",
)
