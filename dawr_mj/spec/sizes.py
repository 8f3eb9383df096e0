"""Per-joint and per-output values of a scenario: one number for all, or one number each.

A scenario field typed `PerJoint` (dawr_mj.spec.fields) holds either a scalar, meaning the same value
for every joint (or output), or a list with exactly one entry per joint (or output). How many that
is depends on the robot (its URDF) or on the output, so the size is checked where it is known.
"""

from __future__ import annotations

import numpy as np

from dawr_mj.errors import Problem, ScenarioError


def per_joint(value, n: int, *, file: str, field: str) -> np.ndarray:
    """A scalar (same for every joint) or a list of exactly n values -> (n,).

    A list of another length is a `ScenarioError` naming `file`, `field` and n.
    """
    array = np.array(value, dtype=float, ndmin=1)
    if array.size == 1:
        return np.full(n, float(array[0]))
    if array.size != n:
        raise ScenarioError([Problem(file, field, value, f"one value, or a list of {n} (one per joint)")])
    return array
