"""A scenario's `expect:` block: bounds on the metrics of its compensators."""

from __future__ import annotations

from typing import Literal

from pydantic import model_validator

from dawr_mj.conventions import METRICS
from dawr_mj.spec.fields import Finite, NonNegative, Strict

MetricName = Literal[*METRICS]
"""The metrics an `expect:` block may bound (the metrics module's METRICS)."""


class JointBound(Strict):
    """Bounds on one metric of one compensator; see `Bound`."""

    max: Finite | None = None
    min: Finite | None = None
    relative_to: str | None = None
    """Another compensator of the scenario, or `unsaturated` (the twin)."""
    max_ratio: NonNegative | None = None
    min_ratio: NonNegative | None = None

    @model_validator(mode="after")
    def _consistent(self) -> JointBound:
        ratios = self.max_ratio is not None or self.min_ratio is not None
        if ratios != (self.relative_to is not None):
            raise ValueError("'relative_to' and 'max_ratio'/'min_ratio' go together")
        for low, high in (("min", "max"), ("min_ratio", "max_ratio")):
            lo, hi = getattr(self, low), getattr(self, high)
            if lo is not None and hi is not None and lo > hi:
                raise ValueError(f"{low} ({lo}) must not exceed {high} ({hi})")
        if not self._has_bounds():
            raise ValueError(self._empty_message())
        return self

    def _has_bounds(self) -> bool:
        return any(getattr(self, k) is not None for k in ("max", "min", "max_ratio", "min_ratio"))

    def _empty_message(self) -> str:
        return "give at least one of max, min, max_ratio, min_ratio (with relative_to)"


class Bound(JointBound):
    """What a metric must satisfy (expectations module).

    `max`/`min` bound the value; `relative_to: OTHER` with `max_ratio`/`min_ratio` bound
    value / OTHER's value. With several outputs the bounds hold for every output (the worst one
    is reported); `joints: {NAME: {...}}` adds bounds for single outputs.
    """

    joints: dict[str, JointBound] = {}

    def _has_bounds(self) -> bool:
        return bool(self.joints) or super()._has_bounds()

    def _empty_message(self) -> str:
        return super()._empty_message()[:-1] + ", or joints: {NAME: {...}})"


Expectations = dict[str, dict[MetricName, Bound]]
"""`expect:` compensator -> metric -> bound."""
