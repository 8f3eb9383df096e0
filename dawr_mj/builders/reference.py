"""The reference y_d from `reference:`, starting at the output's initial value y0."""

from __future__ import annotations

import numpy as np

from dawr_mj.control.reference import MinimumJerk, PrefilteredStep, Sinusoid
from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.spec.schema import Scenario
from dawr_mj.spec.signals import MinimumJerkSpec, SinusoidSpec
from dawr_mj.spec.sizes import per_joint

Reference = PrefilteredStep | MinimumJerk | Sinusoid

PROBE_POINTS = 257
"""Times over the run at which a reference is checked to be finite (plus each move's inside)."""


def build_reference(scenario: Scenario, y0: np.ndarray, *, outputs: int) -> Reference:
    """The scenario's reference for `outputs` outputs starting at y0 (sizes checked), refused
    if y_d, y_d' or y_d'' is not finite where it is probed."""
    reference = _reference(scenario, y0, outputs)
    _require_finite(scenario, reference)
    return reference


def _reference(scenario: Scenario, y0: np.ndarray, outputs: int) -> Reference:
    """A prefiltered step (eq. 37), minimum-jerk moves or a sinusoid, each value per output."""
    ref = scenario.reference

    def po(value, field):
        return per_joint(value, outputs, file=scenario.source, field=field)

    if isinstance(ref, MinimumJerkSpec):
        offsets = np.array([po(move.to, f"reference.moves.{i}.to") for i, move in enumerate(ref.moves)])
        return MinimumJerk(
            initial=y0,
            offsets=offsets,
            starts=np.array([mv.start for mv in ref.moves]),
            durations=np.array([mv.duration for mv in ref.moves]),
        )
    if isinstance(ref, SinusoidSpec):
        return Sinusoid(
            initial=y0,
            amplitude=po(ref.amplitude, "reference.amplitude"),
            frequency=po(ref.frequency, "reference.frequency"),
            phase=po(ref.phase, "reference.phase"),
            offset=po(ref.offset, "reference.offset"),
        )
    step = po(ref.step, "reference.step")
    return PrefilteredStep(initial=y0, step=step, a1=ref.prefilter.a1, a0=ref.prefilter.a0)


def _require_finite(scenario: Scenario, reference: Reference) -> None:
    """Finite parameters can still overflow (a move of 1e-300 s: 1 / duration^2); a spot check
    here, so that such a run is refused rather than reported as an unstable loop."""
    probe = np.linspace(0.0, scenario.duration, PROBE_POINTS)
    if isinstance(scenario.reference, MinimumJerkSpec):
        probe = np.concatenate(
            [
                probe,
                [mv.start + f * mv.duration for mv in scenario.reference.moves for f in (0.25, 0.5, 0.75)],
            ]
        )
    with np.errstate(all="ignore"):
        samples = reference.sample(probe)
    if not all(np.all(np.isfinite(s)) for s in samples):
        raise ScenarioError(
            [
                Problem(
                    scenario.source,
                    "reference",
                    scenario.reference.model_dump(),
                    "a reference whose y_d, y_d' and y_d'' are finite: these parameters overflow",
                )
            ]
        )
