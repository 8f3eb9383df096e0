"""Sensitivity: how far each row's metrics move when its initial state moves by a hair.

Some rows are chaotic (an uncompensated 7-joint arm crashing into a wall, or running away): two
runs that differ by round-off, as two MuJoCo releases do, end far apart, and so do their metrics.
To say which numbers are robust, every row of a run (each compensator's saturated row and the
unsaturated twin) is run a second time from a perturbed initial state, everything else equal
(reference, gains, laws, disturbances, the sensors' noise):

    q0'_i = q0_i + s_i PERTURBATION r_i

with r_i joint i's position range (upper - lower, from the URDF: `RobotDescription.joint_range`),
or for a joint without a finite range (a continuous joint, a `<limit>` without both bounds)
`UNBOUNDED_RANGE` of its unit: a full turn, 2 pi rad, for a revolute joint (the range a
continuous joint covers), 1 m for a prismatic one; s_i = +1, or -1 where q0_i + r_i PERTURBATION
would leave the range (a pose held at its upper stop is perturbed inwards). The perturbed copy of
the experiment (`perturbed_point`) is one more point of the run's batch
(`row_batch.stack_points`): it costs rows, not runs, and the unperturbed rows' traces are the
same to the bit as without it. Its rows are judged by the unperturbed run's `Judging` (the same
release, overshoot side and settling band), each compared with the perturbed twin.

The relative change of metric m of one row, output by output, with m' the perturbed row's:

    c = |m' - m| / max(|m|, |m'|, FLOOR_FRACTION * S)

where S is the largest finite |value| of that metric on that output over all the run's rows,
perturbed ones included: the metric's scale in this run. The floor keeps values that are
round-off from reading as large changes (DAW's J is ~1e-30 by Theorem 1, the twin's deviation
from itself 0): a change below FLOOR_FRACTION * SENSITIVE_CHANGE = 1e-5 of the metric's scale
is never sensitive. Two NaNs ("never", or undefined) are no change (0); NaN against a number is
an infinite change (a row that settles in one run and never in the other). So c lies in [0, 2]
or is infinite; 0.01 reads "moves by 1 %".

A row is sensitive when any `HEADLINE` metric moves by more than `SENSITIVE_CHANGE` (1 %) on any
output. The headline metrics are what the metrics table shows and what `expect:` gates read:
overshoot, peak_error_after_release, peak_abs_xc, iae, settling_time, unwinding_time, J and
tracking_deviation. Left out, though their changes are measured too (`Sensitivity.change` holds
every metric, and `check` judges a gate by its own metric): saturated_fraction and
time_at_joint_limit, counts of steps, where one step that crosses a limit in one run and not the
other is a jump of 1 / steps whatever the dynamics; peak_torque_rate, a clamp's jump of one step
that is set by the limits, not by the response; xc_at_release and error_at_release, samples at
one instant that the headline peaks and integrals already judge; l2_gain, tracking_deviation
divided by the disturbance's size.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from dawr_mj.conventions import METRICS
from dawr_mj.sim.experiment import Experiment

PERTURBATION = 1e-9
"""The initial state's perturbation, as a fraction of each joint's position range."""
PERTURBATION_TEXT = f"{PERTURBATION:.0e}".replace("e-0", "e-")
"""`PERTURBATION` as messages and tables write it: "1e-9"."""
UNBOUNDED_RANGE = {"rad": 2.0 * math.pi, "m": 1.0}
"""The range [rad or m] a joint without a finite one is perturbed by a fraction of, by unit."""
FLOOR_FRACTION = 1e-3
"""The change's denominator is at least this fraction of the metric's largest value in the run."""
SENSITIVE_CHANGE = 0.01
"""A row whose headline metric moves by more than this (1 %) is sensitive."""
HEADLINE = ("overshoot", "peak_error_after_release", "peak_abs_xc", "iae", "settling_time",
            "unwinding_time", "J", "tracking_deviation")
"""The metrics that make a row sensitive (the module's docstring says why these)."""


def perturbation(experiment: Experiment) -> np.ndarray:
    """(nv,) q0' - q0 [rad or m]: `PERTURBATION` of each joint's range, inwards at an upper stop."""
    q0 = np.asarray(experiment.q0, dtype=float)
    joint_range = np.array(experiment.plant.robot_description().joint_range, dtype=float).reshape(-1, 2)
    lower, upper = joint_range[:, 0], joint_range[:, 1]
    unbounded = np.array([UNBOUNDED_RANGE[unit] for unit in experiment.model.joint_units])
    span = np.where(np.isfinite(upper - lower), upper - lower, unbounded)
    delta = PERTURBATION * span
    return np.where(q0 + delta > upper, -delta, delta)


def perturbed_point(experiment: Experiment) -> Experiment:
    """The experiment with its initial state moved by `perturbation`: a shallow copy (it shares
    the compiled plant, the model and the laws' parameters), so that it may share a batch."""
    point = copy.copy(experiment)
    point.q0 = np.asarray(experiment.q0, dtype=float) + perturbation(experiment)
    return point


def relative_change(value: np.ndarray, perturbed: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """(m,) |m' - m| / max(|m|, |m'|, floor) per output; NaN and NaN: 0, NaN and a number: inf."""
    value, perturbed = np.asarray(value, dtype=float), np.asarray(perturbed, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.maximum(np.maximum(np.abs(value), np.abs(perturbed)), floor)
        change = np.abs(perturbed - value) / scale
    same = (value == perturbed) | (np.isnan(value) & np.isnan(perturbed))
    one_nan = np.isnan(value) != np.isnan(perturbed)
    return np.where(same, 0.0, np.where(one_nan, np.inf, change))


@dataclass(frozen=True)
class Sensitivity:
    """Every row's relative changes under the perturbation (see the module's docstring).

    delta: (nv,) q0' - q0 [rad or m]. perturbed[label][metric]: (m,) the perturbed row's metrics
    (as `ScenarioOutcome.metrics`, the twin under "unsaturated"). change[label][metric]: (m,) the
    relative change of every metric of `METRICS`, output by output.
    """

    delta: np.ndarray
    perturbed: dict[str, dict[str, np.ndarray]]
    change: dict[str, dict[str, np.ndarray]]

    def moved(self, label: str, metric: str, outputs: list[int] | None = None) -> float:
        """The largest relative change of `metric` of row `label` over `outputs` (default all)."""
        change = self.change[label][metric]
        return float(np.max(change if outputs is None else change[outputs]))

    def sensitive(self, label: str) -> bool:
        """Whether a headline metric of row `label` moves by more than `SENSITIVE_CHANGE`."""
        return any(self.moved(label, metric) > SENSITIVE_CHANGE for metric in HEADLINE)

    def worst(self, label: str) -> tuple[str, int, float]:
        """(metric, output index, change): the headline metric of row `label` that moves most."""
        best = ("", 0, -1.0)
        for metric in HEADLINE:
            change = self.change[label][metric]
            j = int(np.argmax(change))
            if change[j] > best[2]:
                best = (metric, j, float(change[j]))
        return best

    def sensitive_rows(self) -> list[str]:
        """The labels of the sensitive rows, in row order."""
        return [label for label in self.change if self.sensitive(label)]


def measure_sensitivity(metrics: dict[str, dict[str, np.ndarray]],
                        perturbed: dict[str, dict[str, np.ndarray]], delta: np.ndarray) -> Sensitivity:
    """The `Sensitivity` of a run's rows: `metrics` and `perturbed` map the same labels to their
    metrics ((m,) per metric) from the run and from its perturbed copy; delta (nv,) q0' - q0."""
    change: dict[str, dict[str, np.ndarray]] = {label: {} for label in metrics}
    for metric in METRICS:
        runs = (*metrics.values(), *perturbed.values())
        values = np.stack([np.abs(np.asarray(run[metric], dtype=float)) for run in runs])  # (2 rows, m)
        floor = FLOOR_FRACTION * np.where(np.isfinite(values), values, 0.0).max(axis=0)  # (m,)
        for label in metrics:
            change[label][metric] = relative_change(metrics[label][metric], perturbed[label][metric], floor)
    return Sensitivity(delta=np.asarray(delta, dtype=float), perturbed=perturbed, change=change)
