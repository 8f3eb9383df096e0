"""Gravity's extremes over the joint ranges: max_q G_j(q) and min_q G_j(q) of every joint j.

Eq. (10)'s margins subtract them, and the hold check of `dawr_mj.analysis.margins` adds them, so an
estimate that falls short of the true extreme makes a margin look larger than it is. They are found
by bounded multistart local optimisation on the box of the joint ranges (+-pi where a joint has
none): `SAMPLES` seeded configurations are evaluated, and from the `STARTS` best of them for each
joint and sense a projected Newton ascent climbs, with Pinocchio's analytic slope dG/dq
(`computeGeneralizedGravityDerivatives`) and its curvature by finite differences of that slope.
Each climb only raises what the samples found; a local extreme that no start reaches can still be
missed, but G is a sum of products of sines and cosines of q with a few humps per joint, and the
best samples sit near them (on the Panda and the UR5, 8 starts find what all 256 find, to 1e-13).

Our own ascent rather than scipy's L-BFGS-B: the constraints are a box and G is smooth and cheap
(a few microseconds), so a projected Newton step converges in about ten steps, about 0.14 s of
CPU for every joint of a 7-joint arm, and it costs no new dependency nor scipy.optimize's import
on every run. The model is the plant's unperturbed one (payload included: MuJoCo's bias force
carries it), which the build checked against MuJoCo's G (`model.parity`). The result depends on
the model and the box only, and is cached on them (a sweep's points, `check`'s scenarios).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from dawr_mj.robot.model import RobotModel, inertial_signature

SAMPLES = 256
"""Configurations (seeded, uniform in the box) evaluated first; the climbs start from the best."""
STARTS = 8
"""Climbs per joint and sense, from that many of the best samples."""
MAX_STEPS = 50
"""Newton steps per climb at most; a climb on an arm converges in about ten."""
TOLERANCE = 1e-10
"""[rad or m] A climb ends when its projected gradient step moves q by less than this."""
MAX_MOVE = 0.5
"""[rad or m] The largest change of a joint in one step of a climb."""
_ARMIJO = 1e-4
_NUDGE = 1e-7
"""[rad or m] The finite difference of the curvature."""
_FLATTEST = 1e-6
"""[N m / rad^2] The smallest curvature a Newton step divides by."""
_SEED = 11
_CACHE: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}


def joint_box(joint_range) -> tuple[np.ndarray, np.ndarray]:
    """(low, high), each (nv,): the joint ranges, +-pi where a joint has none."""
    ranges = np.array(joint_range, dtype=float).reshape(-1, 2)
    low = np.where(np.isfinite(ranges[:, 0]), ranges[:, 0], -np.pi)
    high = np.where(np.isfinite(ranges[:, 1]), ranges[:, 1], np.pi)
    return low, high


def gravity_extremes(model: RobotModel, joint_range) -> tuple[np.ndarray, np.ndarray]:
    """(min_q G, max_q G), each (nv,) [N or N m], over the box of `joint_range` ((nv, 2), an
    infinite bound taken as +-pi), of the Pinocchio `model`."""
    low, high = joint_box(joint_range)
    key = b"".join([inertial_signature(model), low.tobytes(), high.tobytes()])
    if key not in _CACHE:
        _CACHE[key] = _optimise(model.model, low, high)
    g_min, g_max = _CACHE[key]
    return g_min.copy(), g_max.copy()


def _optimise(model: pin.Model, low: np.ndarray, high: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = model.createData()
    samples = np.random.default_rng(_SEED).uniform(low, high, size=(SAMPLES, len(low)))
    sampled = np.array([pin.computeGeneralizedGravity(model, data, q) for q in samples])
    extremes = np.stack([-sampled.min(axis=0), sampled.max(axis=0)])  # max of sense G_j, each sense
    for j in range(len(low)):
        for row, sense in enumerate((-1.0, 1.0)):  # min G_j as minus the max of -G_j
            best = np.argsort(-sense * sampled[:, j], kind="stable")[:STARTS]
            climbed = [_climb(model, data, j, sense, samples[s], low, high) for s in best]
            extremes[row, j] = max(extremes[row, j], *climbed)
    return -extremes[0], extremes[1]


def _climb(model: pin.Model, data: pin.Data, j: int, sense: float, q: np.ndarray,
           low: np.ndarray, high: np.ndarray) -> float:
    """max of sense G_j(q) from q within [low, high]: projected Newton ascent. The joints at a
    bound their slope pushes against are held there; on the others a Newton step with the
    curvatures made negative (|eigenvalue|, so that it climbs where G_j is not concave too), at
    most `MAX_MOVE` per joint, halved until it gains at least `_ARMIJO` of its first-order gain."""

    def value(x):
        return sense * pin.computeGeneralizedGravity(model, data, x)[j]

    def slope_and_curvature(x):
        slope = pin.computeGeneralizedGravityDerivatives(model, data, x)[j] * sense
        nudged = [pin.computeGeneralizedGravityDerivatives(model, data, x + _NUDGE * e)[j]
                  for e in np.eye(len(x))]
        hessian = (np.array(nudged) * sense - slope) / _NUDGE  # finite differences of the exact slope
        return slope, 0.5 * (hessian + hessian.T)

    x, height = q.copy(), value(q)
    for _ in range(MAX_STEPS):
        slope, hessian = slope_and_curvature(x)
        free = ~(((x <= low) & (slope < 0)) | ((x >= high) & (slope > 0)))
        if not free.any():
            return height  # a corner of the box the slope points out of
        w, v = np.linalg.eigh(hessian[np.ix_(free, free)])
        direction = np.zeros_like(x)
        direction[free] = v @ ((v.T @ slope[free]) / np.maximum(np.abs(w), _FLATTEST))
        direction *= min(1.0, MAX_MOVE / max(np.abs(direction).max(), 1e-300))
        step = 1.0
        while True:
            trial = np.clip(x + step * direction, low, high)
            move = trial - x
            if np.abs(move).max() < TOLERANCE:
                return height  # converged: no step gains any more
            trial_height = value(trial)
            if trial_height >= height + _ARMIJO * (slope @ move):
                break
            step *= 0.5
        x, height = trial, trial_height
    return height
