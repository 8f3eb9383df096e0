"""Acceleration-level PID gains per output and the paper's Assumptions 1 and 2."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PidGains:
    """Per-output gains at acceleration level: kp [1/s^2], kd [1/s], ki [1/s^3], each (m,).

    In the paper's matrices (eqs. 7-9, the PID of section 5 at acceleration level), per output j:
    A_c = 0, B_c = [1 0], C_c = -ki_j, D_c = [-kp_j, -kd_j].
    """

    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "ki"):
            value = np.array(getattr(self, name), dtype=float, ndmin=1)
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        if not (self.kp.shape == self.kd.shape == self.ki.shape):
            raise ValueError("kp, kd and ki must have one entry per output")

    @classmethod
    def from_force_level(
        cls, kp: np.ndarray, kd: np.ndarray, ki: np.ndarray, inertia: np.ndarray
    ) -> PidGains:
        """Eqs. (35), (42): K / inertia, where inertia is M (position) or M / k_e (force)."""
        inertia = np.asarray(inertia, dtype=float)
        return cls(np.asarray(kp) / inertia, np.asarray(kd) / inertia, np.asarray(ki) / inertia)

    @classmethod
    def from_poles(cls, wn: np.ndarray, zeta: np.ndarray, integral_pole: np.ndarray) -> PidGains:
        """Gains placing the poles of matrix (17) per output, each argument (m,):

            s^3 + kd s^2 + kp s + ki = (s^2 + 2 zeta wn s + wn^2)(s + p),   p = integral_pole wn
            kd = 2 zeta wn + p,   kp = wn^2 + 2 zeta wn p,   ki = wn^2 p

        wn [rad/s] > 0, zeta > 0, integral_pole > 0: every pole is in the open left half plane, so
        Assumption 2 holds, and kp, kd > 0 makes Assumption 1 hold. zeta = integral_pole = 1 is a
        triple pole at -wn (kp = 3 wn^2, kd = 3 wn, ki = wn^3).
        """
        wn, zeta, ratio = (np.asarray(v, dtype=float) for v in (wn, zeta, integral_pole))
        p = ratio * wn
        with np.errstate(over="ignore"):  # huge poles give infinite gains, which `build` refuses
            return cls(wn**2 + 2.0 * zeta * wn * p, 2.0 * zeta * wn + p, wn**2 * p)

    def aw_matrix(self, j: int) -> np.ndarray:
        """A_p + B_p D_c for output j: [[0, 1], [-kp, -kd]] (Assumption 1; A_aw of eq. 36)."""
        return np.array([[0.0, 1.0], [-self.kp[j], -self.kd[j]]])

    def closed_loop_matrix(self, j: int) -> np.ndarray:
        """Matrix (17) for output j, state (x_c, e, de): [[A_c, B_c], [B_p C_c, A_p + B_p D_c]]."""
        return np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-self.ki[j], -self.kp[j], -self.kd[j]]])


@dataclass(frozen=True)
class AssumptionViolation:
    """One output whose gains break Assumption 1 or 2, with the offending eigenvalues."""

    output: int
    assumption: int
    eigenvalues: np.ndarray

    def describe(self, names: list[str]) -> str:
        eig = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in self.eigenvalues)
        matrix = "A_p + B_p D_c" if self.assumption == 1 else "matrix (17)"
        return (
            f"output '{names[self.output]}' breaks Assumption {self.assumption}: {matrix} has "
            f"eigenvalues [{eig}] (all must have negative real part; for the PID this needs "
            f"kp, kd, ki > 0 and kd kp > ki)"
        )


def check_assumptions(gains: PidGains) -> list[AssumptionViolation]:
    """Assumptions 1 and 2 of section 3, per output; an empty list means both hold."""
    violations = []
    for j in range(gains.kp.size):
        for number, matrix in ((1, gains.aw_matrix(j)), (2, gains.closed_loop_matrix(j))):
            eig = np.linalg.eigvals(matrix)
            if np.any(eig.real >= 0.0):
                violations.append(AssumptionViolation(j, number, eig))
    return violations
