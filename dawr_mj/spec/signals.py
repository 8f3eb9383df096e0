"""What drives the loop from outside: the reference it tracks and the disturbances it meets."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag, ValidationInfo, field_validator

from dawr_mj.spec.fields import Finite, NonNegative, PerJoint, PerJointPositive, Positive, Strict, Vector3


class PrefilterSpec(Strict):
    """Eq. (37): a0 / (s^2 + a1 s + a0), unit DC gain."""

    a1: Positive = 11.4
    a0: Positive = 130.0


class ReferenceSpec(Strict):
    """The paper's step through the prefilter of eq. (37)."""

    kind: Literal["prefiltered_step"] = "prefiltered_step"
    step: PerJoint
    """r: the step's size per output, from the output's initial value [m, rad or N]."""
    prefilter: PrefilterSpec = PrefilterSpec()


class MoveSpec(Strict):
    """One rest-to-rest minimum-jerk move over [start, start + duration]."""

    to: PerJoint
    """Target per output, as an offset from the initial value [m, rad or N]."""
    start: NonNegative
    duration: Positive


class MinimumJerkSpec(Strict):
    """Minimum-jerk moves, one after the other; the output holds still between them."""

    kind: Literal["minimum_jerk"]
    moves: Annotated[list[MoveSpec], Field(min_length=1)]

    @field_validator("moves")
    @classmethod
    def _sequential(cls, moves: list[MoveSpec]) -> list[MoveSpec]:
        for i in range(1, len(moves)):
            before, move = moves[i - 1], moves[i]
            if move.start < before.start + before.duration - 1e-12:
                raise ValueError(
                    f"move {i} starts at {move.start} s, before move {i - 1} ends at "
                    f"{before.start + before.duration} s"
                )
        return moves


class SinusoidSpec(Strict):
    """y_d = y0 + offset + amplitude sin(2 pi frequency t + phase), per output."""

    kind: Literal["sinusoid"]
    amplitude: PerJoint
    """[m, rad or N]"""
    frequency: PerJointPositive
    """[Hz]"""
    phase: PerJoint = 0.0
    """[rad]"""
    offset: PerJoint = 0.0
    """[m, rad or N]"""


def _kind(default: str):
    def kind(value: Any) -> str | None:
        if isinstance(value, dict):
            return value.get("kind", default)
        return getattr(value, "kind", default)

    return kind


AnyReference = Annotated[
    Annotated[ReferenceSpec, Tag("prefiltered_step")]
    | Annotated[MinimumJerkSpec, Tag("minimum_jerk")]
    | Annotated[SinusoidSpec, Tag("sinusoid")],
    Discriminator(_kind("prefiltered_step")),
]


class _Window(Strict):
    """A time window [start, end) [s]."""

    start: NonNegative
    end: Positive

    @field_validator("end")
    @classmethod
    def _ordered(cls, end: float, info: ValidationInfo) -> float:
        # a field validator (not a model one) so that the error names `end`
        start = info.data.get("start")
        if start is not None and end <= start:
            raise ValueError(f"end ({end}) must be after start ({start})")
        return end


class DisturbanceSpec(_Window):
    """A generalised force d of eq. (1) on one joint over [start, end).

    Eq. (1) puts d on the left, `M qdd + ... + d = sat(u) - F`: a positive value pushes the joint
    towards negative q (against the paper's positive step).
    """

    kind: Literal["joint_force"] = "joint_force"
    joint: str
    value: Finite
    """[N or N m]"""


class EndEffectorWrenchSpec(_Window):
    """A push on the arm: a wrench in the world frame at a point of a link, over [start, end).

    Unlike `joint_force` (which gives d itself), this is the force the person exerts on the robot;
    MuJoCo applies J(q)^T [force; torque] at the point, so eq. (1)'s d = -J^T [force; torque].
    """

    kind: Literal["ee_wrench"]
    body: str | None = None
    """The link pushed; default: the registered robot's end effector."""
    point: Vector3 = [0.0, 0.0, 0.0]
    """Where the force acts, in the link's frame [m]."""
    force: Vector3
    """[N], world frame."""
    torque: Vector3 = [0.0, 0.0, 0.0]
    """[N m], world frame."""


AnyDisturbance = Annotated[
    Annotated[DisturbanceSpec, Tag("joint_force")] | Annotated[EndEffectorWrenchSpec, Tag("ee_wrench")],
    Discriminator(_kind("joint_force")),
]

KIND_MODELS = {
    "prefiltered_step": ReferenceSpec,
    "minimum_jerk": MinimumJerkSpec,
    "sinusoid": SinusoidSpec,
    "joint_force": DisturbanceSpec,
    "ee_wrench": EndEffectorWrenchSpec,
}
