"""The shape every anti-windup compensator shares.

The controller state obeys eq. (8) with the section-5 PID (A_c = 0, B_c = [1 0]):

    x_c' = e - xi

and a compensator chooses the correction `xi` (and may keep a state of its own); a law may also
correct the plant input, through the output acceleration the controller turns into u
(`Compensator.correct_accel`). All arrays carry
a leading batch axis: `(rows, m)` for `rows` runs of one robot with `m` outputs. States are
advanced with the plant's semi-implicit Euler rule, the order that keeps Theorem 1 exact in
discrete time (`dawr_mj.sim.loop`): `x_c` with the values of step k, any velocity-like state before
the position-like state that integrates it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from dawr_mj.control.gains import PidGains


@dataclass(frozen=True)
class StepSignals:
    """What a compensator may read at step k. Shapes (rows, m) unless said.

    e, de: tracking error and its rate (eq. 6). x_c: controller state. excess_accel: the output
    acceleration the saturation withheld, B_p-part of eq. (18): J_y M(q)^-1 (u - sat(u)).
    u, sat_u: (rows, nu) the commanded actuator forces and sat(u) as the law sees it (the applied
    forces; with drive dynamics, `actuation.compensator_input` decides). h: step [s].
    """

    e: np.ndarray
    de: np.ndarray
    x_c: np.ndarray
    excess_accel: np.ndarray
    u: np.ndarray
    sat_u: np.ndarray
    h: float


@dataclass(frozen=True)
class LoopFacts:
    """What a law may know of the loop besides the gains, fixed when the run is built.

    effort_limit: (nu,) actuator limits [N or N m]; sat clamps u_i to [-limit_i, limit_i].
    accel_to_force: (m, nu), row j = M(q0) J_y^-1 e_j: the actuator forces that a unit output
    acceleration of output j demands at the initial configuration (eq. 9's M J_y^-1 factor).
    timestep: h [s], the step the laws are advanced with.
    """

    gains: PidGains
    effort_limit: np.ndarray
    accel_to_force: np.ndarray
    timestep: float

    def __post_init__(self) -> None:
        for name in ("effort_limit", "accel_to_force"):
            value = np.array(getattr(self, name), dtype=float, ndmin=1)
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        if self.accel_to_force.shape != (self.gains.kp.size, self.effort_limit.size):
            raise ValueError(
                f"accel_to_force must be (outputs, actuators) = ({self.gains.kp.size}, "
                f"{self.effort_limit.size}), got {self.accel_to_force.shape}"
            )


def per_output(value: np.ndarray | float, gains: PidGains, what: str) -> np.ndarray:
    """A law's parameter as a read-only (m,) array of positive finite numbers."""
    array = np.broadcast_to(np.asarray(value, dtype=float), gains.ki.shape).copy()
    if not np.all(np.isfinite(array) & (array > 0.0)):
        raise ValueError(f"{what} must be positive and finite per output, got {array.tolist()}")
    array.flags.writeable = False
    return array


class Compensator(ABC):
    """One anti-windup law. `advance` returns x_c at step k+1 and updates the law's own state."""

    name: ClassVar[str]
    needs_excess_accel: ClassVar[bool] = False
    """Whether `excess_accel` must be computed for this law (it costs one M^-1 solve per row)."""
    uses_x_aw: ClassVar[bool] = False
    """Whether the law keeps a state in `x_aw` (otherwise it stays zero and is not recorded)."""
    corrects_command: ClassVar[bool] = False
    """Whether the law changes the plant input through `correct_accel` (the loop calls it only then)."""

    def __init_subclass__(cls, **kwargs) -> None:
        # A law that redefines `advance` but inherits a parent's fast `advance_in_place` (none and
        # daw have one) would run the parent's update: its own `advance` is the law, so it gets
        # the generic in-place step that calls it.
        super().__init_subclass__(**kwargs)
        if "advance" in cls.__dict__ and "advance_in_place" not in cls.__dict__:
            cls.advance_in_place = Compensator.advance_in_place

    def __init__(self, gains: PidGains, rows: int):
        self.gains = gains
        self.rows = rows
        m = gains.kp.size
        self.x_aw = np.zeros((rows, 2, m))
        """(rows, 2, m): position part [:, 0] and velocity part [:, 1] of x_aw (zero if unused)."""

    @classmethod
    def from_params(cls, facts: LoopFacts, rows: int, **params: np.ndarray) -> Compensator:
        """The law for a scenario entry: `params` are its parameters given, each (m,)."""
        return cls(facts.gains, rows, **params)

    @abstractmethod
    def advance(self, s: StepSignals) -> np.ndarray:
        """x_c at step k+1, shape (rows, m)."""

    def correct_accel(self, a_y: np.ndarray) -> None:
        """Add the law's correction to the output acceleration command a_y (rows, m), in place, at
        a control step before u is formed from it: the controller maps a_y to u affinely (eq. 9),
        so a correction delta adds M(q) J_y^-1 delta to the plant input. Called only when
        `corrects_command`; the law reads its state of step k (before `advance`). By default no
        correction: most laws change only the integrator's input."""
        return None

    def advance_in_place(self, s: StepSignals) -> None:
        """`advance`, with x_c at step k+1 written over s.x_c (the loop's own buffer); a law whose
        update is elementwise may do it without the intermediate array."""
        s.x_c[:] = self.advance(s)
