"""User laws beside the built-ins: one registry that every way of naming a law goes through.

A law outside this package is a `Compensator` subclass named in one of three ways, and each ends
in `register_compensator`:

- in Python, `register_compensator("my_law", MyLaw)` (this process only: a sweep's worker
  processes start fresh and do not see it);
- in a scenario, `{name: my_law, class: "my_pkg.laws:MyLaw", ...}`: `load_class` imports the
  module (which runs its code) in whichever process validates the scenario, workers included;
- installed, as an entry point of the group `dawr_mj.compensators` (`my_law =
  "my_pkg.laws:MyLaw"`): `compensator_class` loads it the first time a scenario names it.
"""

from __future__ import annotations

import importlib
import inspect
import re
from importlib.metadata import entry_points

from dawr_mj.compensators.base import Compensator
from dawr_mj.compensators.declaration import NAME_PATTERN, builtin_laws
from dawr_mj.conventions import TWIN

ENTRY_POINT_GROUP = "dawr_mj.compensators"
"""The entry point group an installed package registers its laws in."""

CLASS_PATH = "MODULE:ATTRIBUTE naming a Compensator subclass, the module dotted and importable from sys.path"
"""What a `class:` value may be (the end of every message about one)."""

_DOTTED = r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*"
_PATH = re.compile(rf"^{_DOTTED}:{_DOTTED}$", re.ASCII)

_USER: dict[str, type[Compensator]] = {}
"""Laws registered in this process, by name."""


def register_compensator(name: str, cls: type[Compensator]) -> type[Compensator]:
    """Make `cls` the law `name` for scenarios validated in this process; returns `cls`.

    Refused with a ValueError: a name that is not an identifier, a built-in's name or the twin's,
    a class that is not a concrete `Compensator` subclass, or a name already taken by another
    class (registering the same class again is allowed).
    """
    _check_name(name)
    if not (isinstance(cls, type) and issubclass(cls, Compensator)):
        raise ValueError(f"{_show(cls)} is not a subclass of dawr_mj.Compensator")
    if inspect.isabstract(cls):
        missing = ", ".join(sorted(cls.__abstractmethods__))
        raise ValueError(f"{_show(cls)} is abstract: it does not implement {missing}")
    held = _USER.get(name)
    if held is not None and held is not cls:
        raise ValueError(f"the name {name!r} is already registered for {_show(held)}")
    _USER[name] = cls
    return cls


def compensator_class(name: str) -> type[Compensator]:
    """The law `name`: a built-in, a registered law, or an installed entry point (loaded and
    registered now). KeyError if there is none; ValueError if the entry point does not load."""
    built_in = builtin_laws().get(name)
    if built_in is not None:
        return built_in.law
    if name in _USER:
        return _USER[name]
    found = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == name]
    if not found:
        raise KeyError(name)
    return register_compensator(name, load_class(found[0].value))


def resolve_law(name: str, path: str | None = None) -> type[Compensator]:
    """The law a scenario entry names: `compensator_class(name)` without a path; with one, the
    class at `path`, registered as `name` (a built-in's name with the built-in's own class is
    that built-in). ValueError saying why not (the scenario's Problem)."""
    if path is None:
        try:
            return compensator_class(name)
        except KeyError:
            raise ValueError(f"no law named {name!r}; one of: {', '.join(known_names())}") from None
    built_in = builtin_laws().get(name) if isinstance(name, str) else None
    if built_in is not None and load_class(path) is built_in.law:
        return built_in.law
    _check_name(name)
    return register_compensator(name, load_class(path))


def load_class(path: str) -> type[Compensator]:
    """Import `MODULE:ATTRIBUTE` and return the class; ValueError saying why not otherwise.

    Importing runs the module's code: a scenario that names a class is code you run.
    """
    if not isinstance(path, str) or not _PATH.match(path):
        raise ValueError(f"not MODULE:ATTRIBUTE (a file path is not accepted); {CLASS_PATH}")
    module_name, _, attribute = path.partition(":")
    try:
        value = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"module {module_name!r} does not import ({exc}); {CLASS_PATH}") from None
    for part in attribute.split("."):
        if not hasattr(value, part):
            raise ValueError(f"module {module_name!r} has no attribute {attribute!r}; {CLASS_PATH}")
        value = getattr(value, part)
    if not (isinstance(value, type) and issubclass(value, Compensator)):
        shown = _show(value)
        raise ValueError(f"the attribute {attribute} is {shown}, not a Compensator subclass; {CLASS_PATH}")
    if inspect.isabstract(value):
        raise ValueError(f"{path} is abstract (implement {', '.join(sorted(value.__abstractmethods__))})")
    return value


def installed_laws() -> dict[str, str]:
    """Entry points of the group: name -> `MODULE:ATTRIBUTE`, without importing anything."""
    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}


def known_names() -> list[str]:
    """Every name a scenario may list without `class:`: built-ins, registered, installed."""
    names = [*builtin_laws(), *_USER]
    return names + [n for n in installed_laws() if n not in names]


def _check_name(name: str) -> None:
    if not isinstance(name, str) or not re.match(NAME_PATTERN, name):
        raise ValueError(f"a law's name is a letter then letters, digits or '_', got {name!r}")
    if name in builtin_laws() or name == TWIN:
        taken = ", ".join([*builtin_laws(), TWIN])
        raise ValueError(f"the name {name!r} is taken by a built-in ({taken}); give your law another name")


def _show(cls: object) -> str:
    if isinstance(cls, type):
        return f"{cls.__module__}.{cls.__qualname__}"
    return f"{type(cls).__name__} {cls!r}"[:60]
