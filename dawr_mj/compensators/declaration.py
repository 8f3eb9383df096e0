"""What a built-in law declares of itself, and how the built-ins are found.

A built-in law is one module of this package: its `Compensator` subclass and, beside it, a
module-level `LAW = BuiltIn(...)` naming the class, its rank among the built-ins, its scenario
parameters, its one-line description and how figures draw it. Nothing else names it: the
scenario schema (`dawr_mj.spec.laws`), the palette and the sweep plots' markers, `compare`,
`dawr-mj models` and README's table of laws (`dawr-mj numbers`) read `builtin_laws()`, which
imports every module of this package and keeps the declarations it finds, ordered by rank. A law
is made by its class's `from_params(facts, rows, **params)`, with the scenario's parameters as
(m,) arrays (`dawr_mj.builders.laws`).

A law module imports what it needs from the modules of this package (`base`, `declaration`,
another law's module), not from the package itself, which is still being imported when the
declarations are collected.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
from dataclasses import dataclass
from functools import cache
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from dawr_mj.compensators.base import Compensator
from dawr_mj.conventions import TWIN

NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_]*$"
"""A law's name: it labels rows, metrics.json keys and `expect:` entries."""

RGB = tuple[int, int, int]
"""A 0-255 RGB colour."""

LINE_STYLES = ("-", "--", "-.", ":")
"""The line styles a law may be drawn with (matplotlib's names); the built-ins use - and -- (the
twin is drawn dash-dot, the reference dotted)."""

MARKERS = ("o", "s", "^", "v", "<", ">", "D", "d", "P", "X", "*", "h", "H", "p", "8")
"""The markers a law may be drawn with in sweep plots (matplotlib's names)."""

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
PerOutputPositive = Positive | list[Positive]
"""A law parameter: one positive number for every output, or a list of one per output."""


class LawParams(BaseModel):
    """A law's parameters as a scenario's `compensators:` entry gives them, beside its `name`:
    unknown keys refused, every value of its field's type, frozen (as every scenario model). A law
    without parameters declares this class itself. The docstring of a subclass, if it has one,
    describes the entry in the scenario's JSON schema (else the law's `description` does)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


@dataclass(frozen=True)
class BuiltIn:
    """A built-in law, as its module declares it (`LAW = BuiltIn(...)`).

    law: the `Compensator` subclass; its `name` is the law's name in scenarios, rows and files.
    rank: where the law comes among the built-ins (compare's rows, legends, README's table);
        unique, so that the order never hangs on module names.
    description: one line, for `dawr-mj models` and README's table.
    colour: its colour in every figure, sweep plot and recording (`dawr_mj.io.figures.palette`).
    marker: its marker in figures and sweep plots; line_style: its line in both.
    params: its parameters (`LawParams` itself: none), each None by default (the law's own default).
    """

    law: type[Compensator]
    rank: int
    description: str
    colour: RGB
    marker: str
    params: type[LawParams] = LawParams
    line_style: str = "-"

    def __post_init__(self) -> None:
        where = f"the declaration of {getattr(self.law, 'name', self.law)!r}"
        if not (isinstance(self.law, type) and issubclass(self.law, Compensator)):
            raise ValueError(f"{where}: {self.law!r} is not a Compensator subclass")
        if not re.match(NAME_PATTERN, getattr(self.law, "name", "")) or self.law.name == TWIN:
            raise ValueError(f"{where}: the name is a letter then letters, digits or '_', not {TWIN!r}")
        if not isinstance(self.description, str) or not self.description or "\n" in self.description:
            raise ValueError(f"{where}: the description is one line of text")
        if not (len(self.colour) == 3 and all(isinstance(c, int) and 0 <= c <= 255 for c in self.colour)):
            raise ValueError(f"{where}: the colour is a 0-255 RGB triple, got {self.colour!r}")
        if self.marker not in MARKERS:
            raise ValueError(f"{where}: the marker is one of {' '.join(MARKERS)}, got {self.marker!r}")
        if self.line_style not in LINE_STYLES:
            styles = " ".join(LINE_STYLES)
            raise ValueError(f"{where}: the line style is one of {styles}, got {self.line_style!r}")
        if not (isinstance(self.params, type) and issubclass(self.params, LawParams)):
            raise ValueError(f"{where}: the parameters are a LawParams subclass, got {self.params!r}")
        if "name" in self.params.model_fields:
            raise ValueError(f"{where}: 'name' is the entry's own key, not a parameter")

    @property
    def name(self) -> str:
        return self.law.name

    @property
    def parameters(self) -> list[str]:
        """The names of the law's parameters, in their declared order."""
        return list(self.params.model_fields)


DECLARATION = "LAW"
"""The module attribute a built-in law's module declares it in."""


@cache
def builtin_laws() -> dict[str, BuiltIn]:
    """Every built-in law by name, in rank order: the `LAW` of each module of this package.

    Refused with a ValueError: two declarations of one name or of one rank.
    """
    package = __name__.rpartition(".")[0]
    modules = sorted(info.name for info in pkgutil.iter_modules(importlib.import_module(package).__path__))
    declared = [getattr(importlib.import_module(f"{package}.{name}"), DECLARATION, None) for name in modules]
    found = [law for law in declared if isinstance(law, BuiltIn)]
    for key in ("name", "rank"):
        values = [getattr(law, key) for law in found]
        twice = sorted({v for v in values if values.count(v) > 1}, key=str)
        if twice:
            raise ValueError(f"built-in laws declared with the same {key}: {', '.join(map(str, twice))}")
    return {law.name: law for law in sorted(found, key=lambda law: law.rank)}
