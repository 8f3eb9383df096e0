"""The paper's dynamic anti-windup compensator, eq. (18)."""

from __future__ import annotations

import numpy as np

from dawr_mj.compensators.base import Compensator, StepSignals


class DynamicAntiWindup(Compensator):
    """Eq. (18), per output j with x_aw = (p, w):

        x_aw' = (A_p + B_p D_c) x_aw + B_p J_y M(q)^-1 (u - sat(u)),   xi = -B_c x_aw
        i.e.  p' = w,   w' = -kp p - kd w + excess_accel,   x_c' = e + p

    x_aw observes psi_bar - psi (eqs. 28, 29), so the integrator sees the error of the unsaturated
    loop. Discretised as the plant is (NOTES.md sec. 3): x_c uses p_k; w is advanced first and
    p then integrates the new w, which keeps Theorem 1's identity exact in discrete time.
    """

    name = "daw"
    needs_excess_accel = True

    def advance(self, s: StepSignals) -> np.ndarray:
        p, w = self.x_aw[:, 0], self.x_aw[:, 1]
        x_c_next = s.x_c + s.h * (s.e + p)
        w_next = w + s.h * (-self.gains.kp * p - self.gains.kd * w + s.excess_accel)
        self.x_aw[:, 1] = w_next
        self.x_aw[:, 0] = p + s.h * w_next
        return x_c_next
