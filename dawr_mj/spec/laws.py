"""A scenario's `compensators:` entries: a built-in law by name with its parameters, or a plugin."""

from __future__ import annotations

from typing import Annotated, Any, Literal, get_args

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    TypeAdapter,
    ValidationInfo,
    field_validator,
    model_validator,
)

from dawr_mj.errors import _show
from dawr_mj.spec.fields import PerJoint, PerJointPositive, Strict

CompensatorName = Literal["none", "daw", "conditional", "backcalc", "clamp", "mraw"]


def _named(value: Any) -> Any:
    """A bare name in the `compensators` list stands for a mapping with no parameters."""
    if isinstance(value, str):
        return {"name": value}
    if isinstance(value, dict):
        return value
    raise ValueError(
        "a compensator name or a mapping such as {name: backcalc, tracking_time: 0.1}"
    )


class NoneSpec(Strict):
    """No anti-windup: the integrator runs on."""

    name: Literal["none"]


class DawSpec(Strict):
    """The paper's compensator, eq. (18)."""

    name: Literal["daw"]


class ConditionalSpec(Strict):
    """Conditional integration: hold x_c while integrating e would deepen the saturation."""

    name: Literal["conditional"]


class BackcalcSpec(Strict):
    """Back-calculation (tracking) anti-windup."""

    name: Literal["backcalc"]
    tracking_time: PerJointPositive | None = None
    """T_t [s] per output; default sqrt(kd / ki) (= sqrt(T_i T_d))."""


class ClampSpec(Strict):
    """The integrator state clamped to [-limit, limit] per output."""

    name: Literal["clamp"]
    limit: PerJointPositive | None = None
    """[output units x s]; default: the x_c whose integral term alone demands the actuator limit."""


class MrawSpec(Strict):
    """Model-recovery anti-windup: a copy of the arm driven by the withheld force, with a PD
    stabiliser of its own (compensators.mraw)."""

    name: Literal["mraw"]
    natural_frequency: PerJointPositive | None = None
    """The stabiliser's omega [rad/s] per output; default sqrt(kp) (the controller's own)."""
    damping: PerJointPositive | None = None
    """The stabiliser's zeta per output; default 1 (critically damped)."""


class PluginSpec(BaseModel):
    """A law from outside the package (compensators.registry): a registered or installed name, or
    `class: MODULE:ATTRIBUTE`; every other key is one of the law's parameters, a number or one per
    output, which its `from_params` checks when the run is built (as the built-ins' are).

    Validating the entry imports the class (a `class:` module runs its code) and registers it.
    """

    model_config = ConfigDict(extra="allow", frozen=True, populate_by_name=True, strict=True)
    __pydantic_extra__: dict[str, PerJoint] = Field(init=False)

    name: Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$")]
    law_class: Annotated[str | None, Field(alias="class")] = None
    """`MODULE:ATTRIBUTE` of a `Compensator` subclass; None: the name is registered or installed."""

    @field_validator("law_class")
    @classmethod
    def _importable(cls, path: str | None, info: ValidationInfo) -> str | None:
        name = info.data.get("name")
        if path is not None and name is not None:
            from dawr_mj.compensators.registry import resolve_law

            resolve_law(name, path)
        return path

    @model_validator(mode="after")
    def _installed(self) -> PluginSpec:
        if self.law_class is None:
            from dawr_mj.compensators.registry import resolve_law

            resolve_law(self.name)
        return self


BUILTIN_NAMES = get_args(CompensatorName)
PLUGIN = "plugin"
"""The tag of `PluginSpec` among the compensators' specs."""


def _law_tag(value: Any) -> str | None:
    """Which spec an entry is: a built-in's by name; `PluginSpec` for a `class:` entry or a
    registered or installed name; any other name is returned as is (an unknown tag, reported as
    such)."""
    if isinstance(value, PluginSpec) or (isinstance(value, dict) and "class" in value):
        return PLUGIN
    name = value.get("name") if isinstance(value, dict) else getattr(value, "name", None)
    if name is None or name in BUILTIN_NAMES:
        return name
    if not isinstance(name, str):
        return _show(name)
    return PLUGIN if name in law_names() else name


def law_names() -> list[str]:
    """Built-in, registered and installed names; compensators.registry is imported only when a
    scenario names a law that is not built in."""
    from dawr_mj.compensators.registry import known_names

    return known_names()


CompensatorSpec = Annotated[
    Annotated[
        Annotated[NoneSpec, Tag("none")]
        | Annotated[DawSpec, Tag("daw")]
        | Annotated[ConditionalSpec, Tag("conditional")]
        | Annotated[BackcalcSpec, Tag("backcalc")]
        | Annotated[ClampSpec, Tag("clamp")]
        | Annotated[MrawSpec, Tag("mraw")]
        | Annotated[PluginSpec, Tag(PLUGIN)],
        Discriminator(_law_tag),
    ],
    BeforeValidator(_named),
]
SPEC_ADAPTER: TypeAdapter = TypeAdapter(CompensatorSpec)
SPEC_MODELS = {
    cls.model_fields["name"].annotation.__args__[0]: cls
    for cls in (NoneSpec, DawSpec, ConditionalSpec, BackcalcSpec, ClampSpec, MrawSpec)
}
