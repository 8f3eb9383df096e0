"""A scenario's `compensators:` entries: a built-in law by name with its parameters, or a plugin.

Each built-in's entry model is made from the law's own declaration (`LAW` of its module,
`dawr_mj.compensators.declaration`): its `name` first, then the parameters it declares, so that
a law added to the compensators package is a scenario entry with nothing here edited.
"""

from __future__ import annotations

import functools
import operator
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    TypeAdapter,
    ValidationInfo,
    create_model,
    field_validator,
    model_validator,
)

from dawr_mj.compensators.declaration import BuiltIn, LawParams, builtin_laws
from dawr_mj.compensators.registry import known_names, resolve_law
from dawr_mj.errors import _show
from dawr_mj.spec.fields import PerJoint, Strict

BUILTIN_LAWS = builtin_laws()
"""The built-in laws' declarations, by name in their rank order."""
BUILTIN_NAMES = tuple(BUILTIN_LAWS)
CompensatorName = Literal[*BUILTIN_NAMES]


def _named(value: Any) -> Any:
    """A bare name in the `compensators` list stands for a mapping with no parameters."""
    if isinstance(value, str):
        return {"name": value}
    if isinstance(value, dict):
        return value
    raise ValueError(
        "a compensator name or a mapping such as {name: backcalc, tracking_time: 0.1}"
    )


class _Entry(Strict):
    """What every built-in's entry holds first: the law's name."""

    name: str


def entry_model(law: BuiltIn) -> type[BaseModel]:
    """The model of `law`'s entry (`BackcalcSpec` for `backcalc`): `name` (a literal), then the law's
    parameters (its `params` model is a base, so its validators hold too). Described by the
    params model's own docstring if it has one, else by the law's description."""
    own = law.params is not LawParams and vars(law.params).get("__doc__")
    return create_model(
        f"{law.name[:1].upper()}{law.name[1:]}Spec", __base__=(law.params, _Entry), __module__=__name__,
        __doc__=own or law.description, name=(Literal[law.name], ...),
    )


SPEC_MODELS: dict[str, type[BaseModel]] = {name: entry_model(law) for name, law in BUILTIN_LAWS.items()}
"""Each built-in's entry model, by name."""
globals().update({model.__name__: model for model in SPEC_MODELS.values()})  # importable, picklable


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
            resolve_law(name, path)
        return path

    @model_validator(mode="after")
    def _installed(self) -> PluginSpec:
        if self.law_class is None:
            resolve_law(self.name)
        return self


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
    return PLUGIN if name in known_names() else name


_MEMBERS = [Annotated[model, Tag(name)] for name, model in SPEC_MODELS.items()]
CompensatorSpec = Annotated[
    Annotated[
        functools.reduce(operator.or_, [*_MEMBERS, Annotated[PluginSpec, Tag(PLUGIN)]]),
        Discriminator(_law_tag),
    ],
    BeforeValidator(_named),
]
SPEC_ADAPTER: TypeAdapter = TypeAdapter(CompensatorSpec)
