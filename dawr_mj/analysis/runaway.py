"""Runaway flags: the joints of a row that ran away, in words, beside the row's numbers.

A row's metrics are judged on its outputs; a joint that spins on (a UR5's elbow pushed with more
than its limit) can leave them all small, or undefined. So every row's trace is also looked at
joint by joint, and a joint is flagged when, at some sample k of the run:

- it is revolute and its net displacement from the initial pose exceeds a full turn,
  max over k of |q_k - q0| > `TURN` (2 pi rad). Net displacement, not the path: a joint that
  swings to and fro keeps adding to its path without running anywhere, and one that has turned
  twice around is where it started only for a continuous joint's geometry, not for its cable.
  The flag reads "travelled N turns", N = max |q_k - q0| / 2 pi. A prismatic joint is not judged
  by turns: its range says it.
- it has a URDF range and leaves it by more than `RANGE_TOLERANCE` (0.1 rad or 1 cm), max over k
  of max(lower - q_k, q_k - upper) > tolerance. MuJoCo's joint stops (`plant.joint_limits`) have
  no tolerance of their own (their margin is 0), but their soft constraint lets a joint that
  strikes one sink in: 0.071 rad at 10.8 rad/s in `panda_push_stops` (solref time constant
  0.02 s: about v tau / e). The tolerance lies above what a working stop lets through, so a joint
  held at its stop is not flagged; with the stops off, a joint that swings where its stop would
  have held it is. The flag reads "left its range by X rad".

`ScenarioOutcome.flags` holds them per row, metrics.json writes them under each row's "flags":
{JOINT: [FLAG, ...]} (empty: no joint ran away), and the terminal table's status column shows
them. They change no metric.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TURN = 2.0 * math.pi
"""[rad] A revolute joint whose net displacement from q0 exceeds this has run away."""
RANGE_TOLERANCE = {"rad": 0.1, "m": 0.01}
"""[rad or m] How far past its URDF range a joint may go before it is flagged, by unit."""


DEFINITION = (
    f"a joint whose net displacement from its initial position exceeds a turn (2 pi rad) at some "
    f"sample, max |q - q0| > 2 pi (revolute joints), or that goes past its URDF range by more than "
    f"{RANGE_TOLERANCE['rad']:g} rad or {100 * RANGE_TOLERANCE['m']:g} cm (more than a joint stop lets "
    f"it sink in): \"travelled N turns\", \"left its range by X rad\"; a row's status `ran away` in "
    f"the table, its \"flags\": {{JOINT: [FLAG, ...]}} in metrics.json; no metric changes"
)
"""The flags in words, for `dawr-mj metrics` (the module's docstring says why these)."""


@dataclass(frozen=True)
class Runaway:
    """One joint's runaway in one row: turns, its largest net displacement from q0 in turns (0
    for a prismatic joint); beyond, how far it went past its range at most [rad or m] (0 inside,
    or without a range); unit, the joint's ("rad" or "m")."""

    joint: str
    turns: float
    beyond: float
    unit: str

    @property
    def flags(self) -> list[str]:
        """The flags in words, "travelled 23.5 turns", "left its range by 141 rad"; [] if none."""
        words = []
        if self.turns > 1.0:
            words.append(f"travelled {self.turns:.3g} turns")
        if self.beyond > RANGE_TOLERANCE[self.unit]:
            words.append(f"left its range by {self.beyond:.3g} {self.unit}")
        return words


def runaways(q: np.ndarray, q0: np.ndarray, joint_range: np.ndarray, joint_names: list[str],
             joint_units: list[str]) -> list[Runaway]:
    """The flagged joints of one row, in joint order: q (n, nv) its samples, q0 (nv,) the initial
    pose, joint_range (nv, 2) (lower, upper), -inf / inf where a joint has none (`Judging`)."""
    if q.shape[0] == 0:
        return []
    moved = np.max(np.abs(q - np.asarray(q0, dtype=float)), axis=0)
    past = np.maximum(joint_range[:, 0] - q, q - joint_range[:, 1]).max(axis=0)  # -inf: no range
    found = []
    for j, (name, unit) in enumerate(zip(joint_names, joint_units, strict=True)):
        turns = float(moved[j]) / TURN if unit == "rad" else 0.0
        beyond = max(float(past[j]), 0.0) if np.isfinite(past[j]) else 0.0
        runaway = Runaway(name, turns, beyond, unit)
        if runaway.flags:
            found.append(runaway)
    return found
