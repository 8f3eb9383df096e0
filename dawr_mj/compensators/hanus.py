"""Hanus's conditioning technique (the realisable reference), in this harness's normal form.

Source: R. Hanus, M. Kinnaert, J.-L. Henrotte, "Conditioning technique, a general anti-windup and
bumpless transfer method", Automatica 23(6), 729-739, 1987. For a controller
x_c' = f(x_c, r - y), u = g(x_c) + D (r - y) with a nonsingular direct feedthrough D, the
realisable reference r^r is the reference that would have produced the saturated command at
once, sat(u) = g(x_c) + D (r^r - y), i.e. r^r = r + D^-1 (sat(u) - u); the controller's state is
then driven by r^r instead of r, x_c' = f(x_c, r^r - y), and its output is left as it is.

Which form. Here the controller's input is the error e = y - y_d (eq. 6) and it commands an
output acceleration (eq. 9), a_y = y_d'' - kp e - kd e' - ki x_c with x_c' = e, which u follows
affinely through M(q) J_y^-1. The direct feedthrough of e is -kp: the derivative term reads the
measured rate e' (a signal of its own, not a difference of e), and the reference enters through
its prefilter, whose state the technique leaves alone, so what is conditioned is the error the
controller sees (the "realisable error"). The acceleration that reached the arm is
a_y - excess_accel (`StepSignals.excess_accel` = J_y M^-1 (u - sat(u))), so the realisable error
e^r solves -kp (e^r - e) = -excess_accel:

    e^r = e + excess_accel / kp,        x_c' = e^r = e + excess_accel / kp.

That is back-calculation (`backcalc.py`, x_c' = e + excess_accel / (ki T_t)) with ki T_t = kp:
the tracking time T_t = kp / ki = T_i, the PID's integral time. The conditioning technique fits
the normal form, and in it it *is* the tracking law at T_t = T_i; this class is that law with
nothing to tune. Its known weakness shows in the same number: a small kp makes T_t short, and
the integrator is pulled onto the limit at once (the short-sightedness that the generalised
conditioning technique of Walgama, Ronnback and Sternby, IEE Proc. D 139(2), 1992, addresses;
not implemented here).

On the paper's 5.1 gains T_i = 1000 / 4000 = 0.25 s (backcalc's default sqrt(kd / ki) is 0.354 s).

Discretised as back-calculation, with the step-k values: x_c+ = x_c + h (e_k + excess_k / kp);
its tracking multiplier per step is 1 - h / T_i, so `from_params` requires T_i > h / 2.

A built-in law, declared below (`LAW`): a scenario names it `hanus` (the older
`{name: hanus, class: "dawr_mj.compensators.hanus:ConditioningTechnique"}` names the same law).
"""

from __future__ import annotations

import numpy as np

from dawr_mj.compensators.backcalc import BackCalculation
from dawr_mj.compensators.base import LoopFacts
from dawr_mj.compensators.declaration import BuiltIn
from dawr_mj.control.gains import PidGains

CLASS_PATH = "dawr_mj.compensators.hanus:ConditioningTechnique"
"""The law's class as a `class:` of a compensator entry names it (its name alone does too)."""


class ConditioningTechnique(BackCalculation):
    """Hanus's realisable reference, per output j: x_c,j' = e_j + excess_accel_j / kp_j, i.e.
    back-calculation at T_t = T_i = kp / ki (see the module docstring). No parameters."""

    name = "hanus"

    def __init__(self, gains: PidGains, rows: int):
        super().__init__(gains, rows, tracking_time=gains.kp / gains.ki)

    @classmethod
    def from_params(cls, facts: LoopFacts, rows: int, **params: np.ndarray) -> ConditioningTechnique:
        """The law for a scenario entry, which takes no parameters; back-calculation's check of
        T_t (here T_i = kp / ki) against the step applies."""
        if params:
            raise ValueError(f"hanus has no parameters (T_t is kp / ki), got {', '.join(sorted(params))}")
        return super().from_params(facts, rows)


LAW = BuiltIn(
    ConditioningTechnique, rank=70,
    description="Hanus's conditioning technique: back-calculation at T_t = T_i = kp / ki, nothing to tune.",
    colour=(136, 34, 85),  # wine (Tol muted): the darkest law, dashed as backcalc is
    line_style="--",
    marker="X",
)
