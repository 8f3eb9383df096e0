"""Actuation: from the controller's command u to the force the joint receives.

The loop sends every row's u through one `Actuation` object each plant step and writes what it
returns to MuJoCo's `ctrl`; the saturated rows' actuators then clamp it to their `ctrlrange`
(sat of eq. 1) and the loop reads back what was applied (`actuator_force`). The saturation's
policy (`dawr_mj.control.saturation`, `plant.saturation.policy`) decides how u is cut back: `clip` is
MuJoCo's own clamp, joint by joint; `scale`, which couples the joints, is applied here to the
saturated rows' command before it goes anywhere else (before the drives' lag and rate limit
too: a drive limits its own reference), so MuJoCo's clamp then finds nothing to clamp.
`saturation_seen` says which sat(u) the compensators are fed, in their signals and in eq. (18)'s
input u - sat(u) (`withheld`). Actuator dynamics (rate limit, lag) live here, once, for the
saturated rows and the twin alike: the twin is the same arm with actuators big enough never to
clamp, not an arm with ideal ones.

`DirectActuation` (the paper's eq. 1) sends u unchanged (scaled, with `scale`). `ActuatorDynamics`
models a drive:

    target_k = sat(u_k)                      saturated rows (a drive limits its own reference)
    target_k = u_k                           twin rows
    tau_k = tau_{k-1} + clip(alpha (target_k - tau_{k-1}), -R h, R h)
    alpha = 1 - exp(-2 pi f_b h)

the exact zero-order-hold discretisation of the lag tau' = 2 pi f_b (target - tau) over one
plant step h (exact at the samples for a target held over the step, as the controller's
zero-order hold holds it), followed by the rate limit |tau_k - tau_{k-1}| <= R h. Without a lag
alpha = 1 (tau_k = target_k unless the rate limit binds); without a rate limit R = inf. sat is
the policy's: clip(u_k, -limit, limit), or u_k scaled as a vector.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Literal

import numba
import numpy as np

from dawr_mj.control.saturation import Saturation, SaturationPolicy

CompensatorInput = Literal["clamp", "applied"]
COMPENSATOR_INPUTS: tuple[CompensatorInput, ...] = ("clamp", "applied")


class Actuation(ABC):
    """The actuators between u and MuJoCo's ctrl, for all rows at once."""

    def reset(self, rows: int, nu: int, saturated_rows: int) -> None:
        """Called once before the first step with the shape (rows, nu) of every u it will see;
        the first `saturated_rows` rows have the clamping actuators, the rest are twin rows.
        Stateless steps keep nothing."""
        return None

    @abstractmethod
    def command(self, k: int, u: np.ndarray) -> np.ndarray:
        """What plant step k writes to MuJoCo's ctrl for the commands u (rows, nu) [N or N m];
        called once per plant step, in order from k = 0. The result is only read (copied into
        MuJoCo) before the next call."""

    @abstractmethod
    def saturation_seen(self, u: np.ndarray, applied: np.ndarray, out: np.ndarray) -> None:
        """sat(u) as the compensators see it, into out (rows, nu), for the saturated rows at a
        control step: u the controller's command, applied what the actuators delivered in the
        control step's first plant step."""

    def latch(
        self, u: np.ndarray, applied: np.ndarray, saturated_rows: int, seen: np.ndarray,
        withheld: np.ndarray | None = None,
    ) -> None:
        """At a control step, for every row (rows, nu): sat(u) as the compensators see it into
        `seen` (the twin rows', which clamp nothing: what was applied; the saturated rows':
        `saturation_seen`) and, with `withheld` (saturated_rows, nu), their u - sat(u) into it
        (eq. 18's input)."""
        s = saturated_rows
        seen[s:] = applied[s:]
        self.saturation_seen(u[:s], applied[:s], seen[:s])
        if withheld is not None:
            np.subtract(u[:s], seen[:s], out=withheld)


class DirectActuation(Actuation):
    """u goes to the actuators; they saturate it, and nothing else (the paper's eq. 1).

    With the `clip` policy u goes unchanged and MuJoCo's clamp is the saturation: the applied
    force is exactly clip(u, -limit, limit), so u - applied is the clamp's excess. With `scale`
    the saturated rows' u is scaled here (`effort_limit` (nu,) [N or N m] needed) and the twin
    rows' goes unchanged; the applied force is then exactly the scaled u.
    """

    def __init__(self, effort_limit: np.ndarray | None = None, *, saturation: SaturationPolicy = "clip"):
        if saturation == "scale" and effort_limit is None:
            raise ValueError("the scale saturation needs the effort limits")
        nu = 0 if effort_limit is None else np.size(effort_limit)
        limit = np.zeros(0) if effort_limit is None else _positive("effort_limit", effort_limit, nu)
        self.saturation = Saturation(saturation, limit)
        self.reset(0, nu, 0)

    def reset(self, rows, nu, saturated_rows):
        self._saturated = saturated_rows
        self._ctrl = np.zeros((rows, nu)) if self.saturation.policy == "scale" else None

    def command(self, k, u):
        if self._ctrl is None:  # clip: MuJoCo's ctrlrange clamps each joint itself
            return u
        s = self._saturated
        self._ctrl[s:] = u[s:]
        self.saturation(u[:s], self._ctrl[:s])
        return self._ctrl

    def saturation_seen(self, u, applied, out):
        np.copyto(out, applied)

    def latch(self, u, applied, saturated_rows, seen, withheld=None):
        """Every row sees what was applied: one compiled pass (the loop calls it every control step)."""
        _latch_applied(u, applied, saturated_rows, seen, _NOTHING_WITHHELD if withheld is None else withheld,
                       withheld is not None)


_NOTHING_WITHHELD = np.zeros((0, 0))  # `_latch_applied`'s withheld when it is not asked for


@numba.njit(cache=True)
def _latch_applied(u, applied, saturated_rows, seen, withheld, subtract):
    """`Actuation.latch` where sat(u) as seen is what was applied, for every row: seen = applied,
    and with `subtract` withheld = u - seen over the first saturated_rows rows."""
    rows, nu = seen.shape
    for r in range(rows):
        for i in range(nu):
            seen[r, i] = applied[r, i]
            if subtract and r < saturated_rows:
                withheld[r, i] = u[r, i] - seen[r, i]


class ActuatorDynamics(Actuation):
    """A drive with a first-order lag and a rate limit per joint; see the module docstring.

    effort_limit: (nu,) [N or N m], the limits the saturated rows' references are clamped to
    (the experiment's plant's; rows given plants of their own, `rows_of(plant_models=)`,
    share them). timestep: the plant step h [s]. rate_limit: (nu,) or one for all, R [N/s or
    N m/s], or None. bandwidth_hz: (nu,) or one for all, f_b [Hz], or None. compensator_input:
    what `saturation_seen` returns, `clamp` (sat(u), the policy's) or `applied`; see
    `scenario.ActuationSpec.compensator_input`. saturation: the policy of sat (`clip` or `scale`,
    `dawr_mj.control.saturation`), applied to the saturated rows' reference before the lag.

    Initial state: tau_{-1} = target_0, the drive at steady state holding the first command, so
    an arm that starts holding a pose against gravity does not sag at t = 0.
    """

    def __init__(
        self,
        effort_limit: np.ndarray,
        timestep: float,
        *,
        rate_limit: np.ndarray | None = None,
        bandwidth_hz: np.ndarray | None = None,
        compensator_input: CompensatorInput = "clamp",
        saturation: SaturationPolicy = "clip",
    ):
        nu = np.size(effort_limit)
        self.effort_limit = _positive("effort_limit", effort_limit, nu)
        self.saturation = Saturation(saturation, self.effort_limit)
        if not (np.isfinite(timestep) and timestep > 0.0):
            raise ValueError(f"timestep must be a positive number of seconds, got {timestep}")
        if compensator_input not in COMPENSATOR_INPUTS:
            raise ValueError(
                f"compensator_input must be one of {', '.join(COMPENSATOR_INPUTS)}, got {compensator_input!r}"
            )
        self.timestep = float(timestep)
        self.rate_limit = None if rate_limit is None else _positive("rate_limit", rate_limit, nu)
        self.bandwidth_hz = None if bandwidth_hz is None else _positive("bandwidth_hz", bandwidth_hz, nu)
        self.compensator_input = compensator_input
        self.alpha = None if self.bandwidth_hz is None else _frozen(
            -np.expm1(-2.0 * np.pi * self.bandwidth_hz * self.timestep)
        )
        """(nu,) the lag's gain per step, 1 - exp(-2 pi f_b h); None without a lag (alpha = 1)."""
        self.max_step = None if self.rate_limit is None else _frozen(self.rate_limit * self.timestep)
        """(nu,) R h [N or N m], the most tau may change in one step; None without a rate limit."""
        self.reset(0, nu, 0)

    def reset(self, rows, nu, saturated_rows):
        if nu != self.effort_limit.size:
            raise ValueError(f"{self.effort_limit.size} actuators, got commands for {nu}")
        if not 0 <= saturated_rows <= rows:
            raise ValueError(f"saturated_rows must be in [0, {rows}], got {saturated_rows}")
        self.tau = np.zeros((rows, nu))
        """(rows, nu) the force each drive delivers [N or N m]: tau_k after `command(k, u)`."""
        self._saturated = saturated_rows
        self._target, self._work = np.zeros((rows, nu)), np.zeros((rows, nu))
        self._low, self._high = np.zeros((rows, nu)), np.zeros((rows, nu))
        self._started = False

    def command(self, k, u):
        target, tau, work, s = self._target, self.tau, self._work, self._saturated
        target[s:] = u[s:]
        self.saturation(u[:s], target[:s])
        if not self._started:  # tau_{-1} = target_0: at rest holding the first command
            tau[:] = target
            self._started = True
        if self.alpha is None:
            candidate = target  # alpha = 1: tau_k = target_k exactly, not tau + (target - tau)
        else:
            np.subtract(target, tau, out=work)
            work *= self.alpha
            work += tau
            candidate = work
        if self.max_step is None:
            tau[:] = candidate
        else:
            np.subtract(tau, self.max_step, out=self._low)
            np.add(tau, self.max_step, out=self._high)
            np.clip(candidate, self._low, self._high, out=tau)
        return tau

    def saturation_seen(self, u, applied, out):
        if self.compensator_input == "applied":
            np.copyto(out, applied)
        else:
            self.saturation(u, out)


def _positive(name: str, value, size: int) -> np.ndarray:
    """`value` (one number for all, or one per actuator) as a read-only (size,) array of positive
    finite numbers; else a ValueError."""
    array = np.array(value, dtype=float, ndmin=1)
    if array.shape == (1,):
        array = np.full(size, array[0])
    if array.shape != (size,):
        raise ValueError(f"{name} must have one value per actuator ({size}), got shape {array.shape}")
    if not np.all(np.isfinite(array) & (array > 0.0)):
        raise ValueError(f"{name} must be positive and finite per actuator, got {array.tolist()}")
    return _frozen(array)


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array
