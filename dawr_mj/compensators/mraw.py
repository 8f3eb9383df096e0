"""Model-recovery anti-windup (MRAW) for Euler-Lagrange systems, in this harness's normal form.

Sources: F. Morabito, A. R. Teel, L. Zaccarian, "Nonlinear antiwindup applied to Euler-Lagrange
systems", IEEE Trans. Robotics and Automation 20(3), 2004 (ref. [15] of the paper); the MRAW
construction in L. Zaccarian and A. R. Teel, "Modern Anti-windup Synthesis" (Princeton, 2011)
and in S. Galeani, S. Tarbouriech, M. Turner, L. Zaccarian, "A tutorial on modern anti-windup
design", European J. Control 15(3-4), 2009. (The 2004 paper's own equations were not at hand;
what follows is the MRAW structure these works share, derived here for this normal form.) The
compensator is a copy of the plant, x_aw = (q_aw, qd_aw), driven by what the saturation withheld
plus a stabilising input v,

    M(q) q_aw'' + (C, G terms of the copy) = sat(u_c + v) - u_c,      (MRAW state equation)
    controller input  y - q_aw,   plant input  sat(u_c + v),           (MRAW interconnection)

so that y - q_aw is the response the unconstrained loop would have had ("the model is
recovered") and v brings q_aw back to zero once the actuators leave saturation.

Which form, and why. The controller here is feedback-linearising (eqs. 5-9): u = M J_y^-1 (a_y -
J_y' qd) + C qd + G + F_hat, so with the model equal to the plant and d = 0 every output is a
double integrator y'' = a_y - J_y M^-1 (u - sat(u)) = a_y - excess_accel. In these coordinates
the copy of M(q) q'' + C qd + G = sat(u) is exact and linear: the compensator needs the robot's
M, C, G only through J_y M(q)^-1 (u - sat(u)) (`StepSignals.excess_accel`, one Pinocchio solve
per row), and the stabiliser is a PD of the copy, v = M J_y^-1 (-k1 q_aw - k2 qd_aw) with
k1 = omega^2, k2 = 2 zeta omega per output. With u = u_c + v the copy reads, per output j,

    q_aw'' = J_y M^-1 (sat(u) - u_c) = -excess_accel - k1 q_aw - k2 qd_aw.

The controller fed y - q_aw: e_c = e - q_aw, x_c' = e - q_aw, and a_y(e_c) = y_d'' - kp (e -
q_aw) - kd (e' - qd_aw) - ki x_c; adding v, the acceleration the arm is commanded is

    a_y(e) + (kp - k1) q_aw + (kd - k2) qd_aw                            (the command correction)

which the law adds to the controller's a_y (`Compensator.correct_accel`, the seam by which a law
changes the plant input: the controller maps a_y to u affinely, so adding delta adds M J_y^-1
delta to u).

Recorded state. x_aw is kept in the paper's sign, x_aw = -(q_aw, qd_aw) (the twin's error minus
the run's), so that x_c' = e + x_aw,pos holds for every law and the recordings read alike; with
(p, w) = x_aw per output:

    p' = w,   w' = -k1 p - k2 w + excess_accel,   x_c' = e + p,   a_y += (k1 - kp) p + (k2 - kd) w.

Relation to DAW (eq. 18: p' = w, w' = -kp p - kd w + excess_accel, x_c' = e + p, no correction).
The state equation and the integrator's correction are the same; MRAW's stabiliser gains
(k1, k2) are its own, where DAW's are the controller's (kp, kd). DAW corrects only the
integrator, the proportional and derivative terms act on the true error; MRAW corrects all three
terms of the controller's input and adds v to the plant input, and the two cancel exactly when
k1 = kp and k2 = kd: MRAW with the controller's PD gains *is* DAW in these coordinates. With other
gains MRAW reshapes how fast (omega) and how damped (zeta) the run returns to the unconstrained
response once the actuators leave saturation, independently of the controller's tuning.

Exactness (as Theorem 1 for DAW): with model = plant, d = 0 and no contact,
y - q_aw = y + p equals the twin's output at every step, to round-off, in discrete time too,
and ||y - y_twin|| = |p| decays like exp(-zeta omega t) once nothing is withheld.
The form is local in the sense of the book: the stabiliser's v itself saturates, so nothing
here guarantees recovery from every state (the book's global results use a bounded v).

Defaults: omega = sqrt(kp) (the controller's own PD frequency: recovery as fast as its
transient) and zeta = 1 (critically damped: the recovery does not overshoot).

Discretised as DAW (`daw.py`): the correction at step k and x_c+ = x_c + h (e_k + p_k)
use p_k, w_k; w is advanced first, then p integrates the new w. The discrete copy's matrix on
(w, p) is [[1 - h k2, -h k1], [h (1 - h k2), 1 - h^2 k1]] (trace 2 - h k2 - h^2 k1, determinant
1 - h k2); by Jury's test it is stable iff h k2 < 2 and 2 h k2 + h^2 k1 < 4, which
`from_params` requires of the control period h.
"""

from __future__ import annotations

import numpy as np

from dawr_mj.compensators.base import Compensator, LoopFacts, StepSignals, per_output
from dawr_mj.compensators.daw import eq18_step
from dawr_mj.compensators.declaration import BuiltIn, LawParams, PerOutputPositive
from dawr_mj.control.gains import PidGains


class ModelRecoveryAntiWindup(Compensator):
    """MRAW per output j with x_aw = (p, w) in the paper's sign; see the module docstring:

        p' = w,   w' = -k1 p - k2 w + excess_accel,   x_c' = e + p,
        a_y += (k1 - kp) p + (k2 - kd) w,          k1 = omega^2,  k2 = 2 zeta omega.
    """

    name = "mraw"
    needs_excess_accel = True
    uses_x_aw = True
    corrects_command = True

    def __init__(
        self,
        gains: PidGains,
        rows: int,
        *,
        natural_frequency: np.ndarray | float | None = None,
        damping: np.ndarray | float = 1.0,
    ):
        super().__init__(gains, rows)
        if natural_frequency is None:
            natural_frequency = np.sqrt(gains.kp)
        self.natural_frequency = per_output(natural_frequency, gains, "natural_frequency")
        """omega per output [rad/s], (m,): how fast the run returns to the unconstrained response."""
        self.damping = per_output(damping, gains, "damping")
        """zeta per output, (m,): 1 is critically damped."""
        self.k1 = self.natural_frequency**2
        """The stabiliser's position gain omega^2 [1/s^2], (m,)."""
        self.k2 = 2.0 * self.damping * self.natural_frequency
        """The stabiliser's rate gain 2 zeta omega [1/s], (m,)."""

    @classmethod
    def from_params(cls, facts: LoopFacts, rows: int, **params: np.ndarray) -> ModelRecoveryAntiWindup:
        law = cls(facts.gains, rows, **params)
        h = facts.timestep
        if np.any(h * law.k2 >= 2.0) or np.any(2.0 * h * law.k2 + h**2 * law.k1 >= 4.0):
            raise ValueError(
                f"natural_frequency {law.natural_frequency.tolist()} [rad/s] with damping "
                f"{law.damping.tolist()} is too fast for the control period h = {h:g} s: the discrete "
                "copy diverges unless h 2 zeta omega < 2 and 4 h zeta omega + (h omega)^2 < 4"
            )
        return law

    def correct_accel(self, a_y: np.ndarray) -> None:
        p, w = self.x_aw[:, 0], self.x_aw[:, 1]
        a_y += (self.k1 - self.gains.kp) * p + (self.k2 - self.gains.kd) * w

    def advance(self, s: StepSignals) -> np.ndarray:
        # eq. (18)'s step with the stabiliser's gains in place of kp, kd: DAW's own update
        x_c_next = np.empty_like(s.x_c)
        eq18_step(s.x_c, self.x_aw, s.e, s.excess_accel, self.k1, self.k2, s.h, x_c_next)
        return x_c_next

    def advance_in_place(self, s: StepSignals) -> None:
        """`advance` writing x_c+ over s.x_c, as DAW's: no array per control step (each entry of
        the compiled step reads only its own x_c before writing it)."""
        eq18_step(s.x_c, self.x_aw, s.e, s.excess_accel, self.k1, self.k2, s.h, s.x_c)


class MrawParams(LawParams):
    """Model-recovery anti-windup: a copy of the arm driven by the withheld force, with a PD
    stabiliser of its own (compensators.mraw)."""

    natural_frequency: PerOutputPositive | None = None
    """The stabiliser's omega [rad/s] per output; default sqrt(kp) (the controller's own)."""
    damping: PerOutputPositive | None = None
    """The stabiliser's zeta per output; default 1 (critically damped)."""


LAW = BuiltIn(
    ModelRecoveryAntiWindup, rank=60,
    description="Model-recovery anti-windup: a copy of the arm driven by the withheld force, with a PD "
                "stabiliser of its own.",
    params=MrawParams,
    colour=(136, 204, 238),  # light cyan (Tol muted): far from daw's blue in grey
    line_style="--",
    marker="P",
)
