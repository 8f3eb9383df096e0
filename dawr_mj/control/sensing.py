"""Sensing: what the controller measures of the plant, between the plant and the controller.

The loop hands the true joint positions, velocities and wall force of all rows to one `Sensing`
object at every control sample and gives the controller (and the compensators' M(q)^-1) only
what it returns; the controller holds that measurement until its next sample. A real arm's
effects live here, once, so that the saturated rows and the twin see the same realisation of
them.

`JointSensors`, per control sample j (period T, the controller's), in this order:

1. noise: q + n_q, with n_q ~ N(0, sigma_q^2) per joint;
2. encoder: rounded to the nearest count, Delta round((q + n_q) / Delta), with Delta = 2 pi /
   counts [rad] for a revolute joint and 1 / counts [m] for a prismatic one (a linear encoder);
3. velocity: either the plant's qd + n_qd (a velocity sensor), or the backward difference of
   the measured q through a first-order low-pass filter of cut-off f_c, discretised exactly for
   an input held over the sample (zero-order hold):
       v_j = v_j-1 + alpha ((q_j - q_j-1) / T - v_j-1),   alpha = 1 - exp(-2 pi f_c T),
   alpha = 1 (the raw difference) without a cut-off; v_0 = 0 and q_-1 = q_0 (the arm starts at
   rest);
4. wall force: f + n_f;
5. delay: the controller at sample j gets what the sensors produced at sample j - delay (the
   joints' and the force sensor's delays apart); before the first `delay` samples exist it holds
   sample 0.

The noises are drawn per sample from a generator seeded by `seed`, one stream per signal (so
switching on one noise leaves the others' realisations as they were), and are the same for
every row: rows differ by their plants, not by their sensors' luck.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class Sensing(ABC):
    """Turns the plant's state into the controller's measurements, for all rows at once."""

    records: bool = False
    """Whether the loop records the measurements beside the true state (they differ from it)."""

    def reset(self, rows: int, nv: int) -> None:
        """Called once before the first sample: (rows, nv) is the shape of every q it will see.
        Stateless steps keep nothing."""
        return None

    @abstractmethod
    def measure(
        self, j: int, q: np.ndarray, qd: np.ndarray, wall_force: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Control sample j's measurements of q, qd (rows, nv) [rad or m, per s] and wall_force
        (rows,) [N]: the same shapes, valid until the next call. The inputs must not be modified;
        they are the recorded plant state. Called once per sample, j = 0, 1, 2, ... in order."""


class PerfectSensing(Sensing):
    """The controller measures the plant's state exactly (the paper's assumption)."""

    def measure(self, j, q, qd, wall_force):
        return q, qd, wall_force


class _Delay:
    """The last `delay` + 1 samples of one signal (rows, ...): push sample j, read sample j - delay
    (sample 0 while fewer exist)."""

    def __init__(self, delay: int, shape: tuple[int, ...]):
        self.delay = delay
        self.ring = np.zeros((delay + 1, *shape))

    def push_and_read(self, j: int, value: np.ndarray) -> np.ndarray:
        slots = self.delay + 1
        self.ring[j % slots] = value
        return self.ring[max(j - self.delay, 0) % slots]


class JointSensors(Sensing):
    """Encoders, noise, a velocity estimate and delays (see the module docstring).

    quantum: (nv,) the encoder's count [rad or m], inf for an exact reading. position_noise,
    velocity_noise: (nv,) standard deviations [rad or m; per s]. velocity: "measured" (qd +
    noise) or "filtered_difference". cutoff_hz: (nv,) the filter's cut-off, inf for the raw
    difference. delay, force_delay: control samples. force_noise: [N]. period: T [s].
    """

    records = True

    def __init__(
        self,
        *,
        quantum: np.ndarray,
        position_noise: np.ndarray,
        velocity: str,
        velocity_noise: np.ndarray,
        cutoff_hz: np.ndarray,
        delay: int,
        force_noise: float,
        force_delay: int,
        period: float,
        seed: int,
    ):
        if velocity not in ("measured", "filtered_difference"):
            raise ValueError(f"velocity is 'measured' or 'filtered_difference', not {velocity!r}")
        self.quantum = np.asarray(quantum, dtype=float)
        self.position_noise = np.asarray(position_noise, dtype=float)
        self.velocity = velocity
        self.velocity_noise = np.asarray(velocity_noise, dtype=float)
        self.alpha = 1.0 - np.exp(-2.0 * np.pi * np.asarray(cutoff_hz, dtype=float) * period)
        self.delay, self.force_delay = int(delay), int(force_delay)
        self.force_noise, self.period, self.seed = float(force_noise), float(period), int(seed)
        self.reset(1, self.quantum.size)

    def reset(self, rows, nv):
        streams = np.random.SeedSequence(self.seed).spawn(3)
        self._rng_q, self._rng_qd, self._rng_f = (np.random.default_rng(s) for s in streams)
        self._q, self._qd, self._f = np.zeros((rows, nv)), np.zeros((rows, nv)), np.zeros(rows)
        self._q_before, self._v = np.zeros((rows, nv)), np.zeros((rows, nv))
        self._joints = (_Delay(self.delay, (rows, nv)), _Delay(self.delay, (rows, nv)))
        self._force = _Delay(self.force_delay, (rows,))

    def measure(self, j, q, qd, wall_force):
        q_m, qd_m, f_m = self._q, self._qd, self._f
        np.copyto(q_m, q)
        if self.position_noise.any():
            q_m += self.position_noise * self._rng_q.standard_normal(self.position_noise.size)
        counted = np.isfinite(self.quantum)
        if counted.any():
            q_m[:, counted] = self.quantum[counted] * np.round(q_m[:, counted] / self.quantum[counted])
        if self.velocity == "measured":
            np.copyto(qd_m, qd)
            if self.velocity_noise.any():
                qd_m += self.velocity_noise * self._rng_qd.standard_normal(self.velocity_noise.size)
        else:
            if j == 0:
                self._q_before[:] = q_m
            self._v += self.alpha * ((q_m - self._q_before) / self.period - self._v)
            self._q_before[:] = q_m
            np.copyto(qd_m, self._v)
        np.copyto(f_m, wall_force)
        if self.force_noise > 0.0:
            f_m += self.force_noise * self._rng_f.standard_normal()
        position, velocity = self._joints
        return (
            position.push_and_read(j, q_m),
            velocity.push_and_read(j, qd_m),
            self._force.push_and_read(j, f_m),
        )
