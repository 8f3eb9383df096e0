"""Reference trajectories y_d(t) with their first two derivatives (beta of eq. 6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PrefilteredStep:
    """Eqs. (37), (44): y_d = a0 / (s^2 + a1 s + a0) applied to a step of size `step` at t = 0.

    Sampled in closed form (no integration error), so both loops of a run see identical samples.
    With the poles p1, p2 of the filter (p1 != p2, possibly complex):
        y_d(t)  = y0 + r (1 + (p2 e^{p1 t} - p1 e^{p2 t}) / (p1 - p2))
        y_d'(t) = r p1 p2 (e^{p1 t} - e^{p2 t}) / (p1 - p2)
        y_d''(t)= r p1 p2 (p1 e^{p1 t} - p2 e^{p2 t}) / (p1 - p2)
    and the limit of these for a double pole.

    initial: (m,) y0; step: (m,) r; a1 [1/s], a0 [1/s^2].
    """

    initial: np.ndarray
    step: np.ndarray
    a1: float
    a0: float

    def __post_init__(self) -> None:
        if not (self.a1 > 0 and self.a0 > 0):
            raise ValueError(f"prefilter needs a1 > 0 and a0 > 0 (stable), got {self.a1}, {self.a0}")

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """t: (n,) [s] -> y_d, y_d', y_d'': each (n, m)."""
        t = np.asarray(t, dtype=float)[:, None]
        disc = complex(self.a1 * self.a1 - 4.0 * self.a0)
        root = np.sqrt(disc)
        p1, p2 = (-self.a1 + root) / 2.0, (-self.a1 - root) / 2.0
        r = np.asarray(self.step, dtype=float)
        if abs(p1 - p2) < 1e-9 * max(1.0, abs(p1)):
            p = -self.a1 / 2.0
            ept = np.exp(p * t)
            shape = 1.0 - ept * (1.0 - p * t)
            rate = p * p * t * ept
            accel = p * p * ept * (1.0 + p * t)
        else:
            e1, e2 = np.exp(p1 * t), np.exp(p2 * t)
            shape = (1.0 + (p2 * e1 - p1 * e2) / (p1 - p2)).real
            rate = (p1 * p2 * (e1 - e2) / (p1 - p2)).real
            accel = (p1 * p2 * (p1 * e1 - p2 * e2) / (p1 - p2)).real
        return self.initial + r * shape, r * rate, r * accel


def _frozen(obj, name: str) -> np.ndarray:
    value = np.array(getattr(obj, name), dtype=float, ndmin=1)
    value.flags.writeable = False
    object.__setattr__(obj, name, value)
    return value


@dataclass(frozen=True)
class MinimumJerk:
    """Rest-to-rest minimum-jerk moves, one after another, holding still in between.

    Move i goes by `offsets[i] - offsets[i-1]` (offsets[-1] = 0) over [starts[i], starts[i] + durations[i]]:
        y_d = y0 + sum_i D_i s(tau_i),   tau_i = clip((t - starts_i) / durations_i, 0, 1)
        s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5    (zero velocity and acceleration at both ends)
    with y_d', y_d'' from s' = 30 tau^2 (1 - tau)^2 / T and s'' = 60 tau (1 - tau)(1 - 2 tau) / T^2.

    initial: (m,) y0; offsets: (n_moves, m) targets relative to y0; starts, durations: (n_moves,) [s].
    """

    initial: np.ndarray
    offsets: np.ndarray
    starts: np.ndarray
    durations: np.ndarray

    def __post_init__(self) -> None:
        for name in ("initial", "offsets", "starts", "durations"):
            _frozen(self, name)
        moves = self.starts.size
        if self.offsets.ndim != 2 or self.offsets.shape[0] != moves or self.durations.size != moves:
            raise ValueError("offsets must be (n_moves, m) with one start and one duration per move")
        if np.any(self.durations <= 0):
            raise ValueError(f"move durations must be > 0, got {self.durations}")
        ends = self.starts + self.durations
        if np.any(self.starts[1:] < ends[:-1] - 1e-12):
            raise ValueError("moves must not overlap")

    @property
    def step(self) -> np.ndarray:
        """Largest |offset| per output over the moves: (m,) (sets the default settling band)."""
        return np.max(np.abs(self.offsets), axis=0)

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """t: (n,) [s] -> y_d, y_d', y_d'': each (n, m)."""
        t = np.asarray(t, dtype=float)[:, None]
        m = self.initial.size
        y = np.tile(self.initial, (t.shape[0], 1))
        dy, ddy = np.zeros_like(y), np.zeros_like(y)
        previous = np.zeros(m)
        for offset, start, duration in zip(self.offsets, self.starts, self.durations, strict=True):
            delta = offset - previous
            tau = np.clip((t - start) / duration, 0.0, 1.0)
            inside = (tau > 0.0) & (tau < 1.0)
            y += delta * tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
            dy += inside * delta * 30.0 * tau**2 * (1.0 - tau) ** 2 / duration
            ddy += inside * delta * 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / duration**2
            previous = offset
        return y, dy, ddy


@dataclass(frozen=True)
class Sinusoid:
    """y_d = y0 + offset + amplitude sin(2 pi frequency t + phase), per output.

    initial, offset, amplitude [m, rad or N], frequency [Hz] (> 0), phase [rad]: each (m,).
    """

    initial: np.ndarray
    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray
    offset: np.ndarray

    def __post_init__(self) -> None:
        for name in ("initial", "amplitude", "frequency", "phase", "offset"):
            _frozen(self, name)
        if np.any(self.frequency <= 0):
            raise ValueError(f"frequency must be > 0, got {self.frequency}")

    @property
    def step(self) -> np.ndarray:
        """|amplitude|: (m,) (sets the default settling band)."""
        return np.abs(self.amplitude)

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """t: (n,) [s] -> y_d, y_d', y_d'': each (n, m)."""
        w = 2.0 * np.pi * self.frequency
        angle = w * np.asarray(t, dtype=float)[:, None] + self.phase
        y = self.initial + self.offset + self.amplitude * np.sin(angle)
        return y, self.amplitude * w * np.cos(angle), -self.amplitude * w**2 * np.sin(angle)
