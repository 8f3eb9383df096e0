"""User laws beside the built-ins: one registry that every way of naming a law goes through.

A law outside this package is a `Compensator` subclass named in one of three ways, and each ends
in `register_compensator`:

- in Python, `register_compensator("my_law", MyLaw)` (this process only: a sweep's worker
  processes start fresh and do not see it);
- in a scenario, `{name: my_law, class: "my_pkg.laws:MyLaw", ...}`: `load_class` imports the
  module (which runs its code) in whichever process validates the scenario, workers included;
- installed, as an entry point of the group `dawr_mj.compensators` (`my_law =
  "my_pkg.laws:MyLaw"`): `compensator_class` loads it the first time a scenario names it.

A law's own code runs when its module is imported, its attribute read and its object built
(`from_params`, `__init__`); each of those runs inside `plugin_code`, so that whatever it raises,
even `SystemExit`, is one `PluginFailure` naming the law, its module and the exception (a
scenario's problem, exit 2), never a traceback or the plugin's own exit. Listing every law
(`loadable_installed_laws`: `dawr-mj models`, `suite`) loads the installed ones, and leaves out
one that does not load with one warning line.
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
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

_LEFT_OUT: set[str] = set()
"""The installed laws that did not load in this process: each is said once, and not tried again."""

_NOT_THE_PLUGINS = (KeyboardInterrupt, GeneratorExit)
"""What `plugin_code` lets through although a plugin's code raised it: the user's Ctrl-C, and a
generator being closed (Python's own signal); neither is the plugin failing."""


class PluginFailure(ValueError):
    """A user law's own code raised while it was loaded or built. `str()` is one line, e.g. `law
    'mine' (module 'my_pkg.laws'): importing it raised RuntimeError: no GPU`; a ValueError, so
    that a scenario reports it as the entry's problem."""

    def __init__(self, law: str, module: str, doing: str, exc: BaseException):
        self.law = law
        self.module = module
        super().__init__(f"law {law!r} (module {module!r}): {doing} raised {_raised(exc)}")


@contextmanager
def plugin_code(law: str, module: str, doing: str, *,
                refusals: tuple[type[Exception], ...] = ()) -> Iterator[None]:
    """Run the block, a user law's own code, with whatever it raises as a `PluginFailure` saying
    `doing` (e.g. "importing it"), but `refusals`, which pass as they are (a ValueError of
    `from_params` is the law refusing a parameter, and says why)."""
    try:
        yield
    except refusals:
        raise
    # BaseException, deliberately: a plugin's SystemExit (sys.exit or exit() at import, in
    # __init__) would end dawr-mj with the plugin's exit code and nothing said or written, and a
    # BaseException subclass of its own is its failure as much; KeyboardInterrupt and
    # GeneratorExit are not the plugin failing (_NOT_THE_PLUGINS) and go on
    except BaseException as exc:
        if isinstance(exc, _NOT_THE_PLUGINS):
            raise
        raise PluginFailure(law, module, doing, exc) from None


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


def building(name: str, law: type[Compensator]) -> AbstractContextManager:
    """The guard of building the law `name` of class `law` (`from_params`, `__init__`):
    `plugin_code` for a user law, with its ValueError and TypeError passing (its refusal of a
    parameter); nothing for a built-in's class (under any name: the suite's scans rename them),
    whose failure is a bug of ours, to be seen whole."""
    if any(built_in.law is law for built_in in builtin_laws().values()):
        return nullcontext()
    return plugin_code(name, law.__module__, f"building it ({law.__qualname__}.from_params)",
                       refusals=(ValueError, TypeError))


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
    return register_compensator(name, load_class(found[0].value, name))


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
    if built_in is not None and load_class(path, name) is built_in.law:
        return built_in.law
    _check_name(name)
    return register_compensator(name, load_class(path, name))


def load_class(path: str, law: str) -> type[Compensator]:
    """Import `MODULE:ATTRIBUTE` for the law named `law` and return the class; ValueError saying
    why not otherwise (a `PluginFailure` if the module's own code raised).

    Importing runs the module's code: a scenario that names a class is code you run.
    """
    if not isinstance(path, str) or not _PATH.match(path):
        raise ValueError(f"not MODULE:ATTRIBUTE (a file path is not accepted); {CLASS_PATH}")
    module_name, _, attribute = path.partition(":")
    try:
        with plugin_code(law, module_name, "importing it", refusals=(ImportError,)):
            value = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"module {module_name!r} does not import ({exc}); {CLASS_PATH}") from None
    for part in attribute.split("."):
        with plugin_code(law, module_name, f"reading its attribute {attribute!r}"):  # a module __getattr__
            value = getattr(value, part, _MISSING)
        if value is _MISSING:
            raise ValueError(f"module {module_name!r} has no attribute {attribute!r}; {CLASS_PATH}")
    with plugin_code(law, module_name, f"reading its attribute {attribute!r}"):  # a metaclass, a __repr__
        shown = None if isinstance(value, type) and issubclass(value, Compensator) else _show(value)
    if shown is not None:
        raise ValueError(f"the attribute {attribute} is {shown}, not a Compensator subclass; {CLASS_PATH}")
    if inspect.isabstract(value):
        raise ValueError(f"{path} is abstract (implement {', '.join(sorted(value.__abstractmethods__))})")
    return value


def installed_laws() -> dict[str, str]:
    """Entry points of the group: name -> `MODULE:ATTRIBUTE`, without importing anything."""
    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}


def loadable_installed_laws() -> dict[str, str]:
    """`installed_laws()` that load: each is loaded and registered now (its module imported). One
    that does not load is left out, said in one warning line on stderr once per process: a broken
    plugin that nothing names must not stop a command that lists every law."""
    loadable = {}
    for name, path in installed_laws().items():
        if name in _LEFT_OUT:
            continue
        try:
            compensator_class(name)
        except ValueError as exc:
            _LEFT_OUT.add(name)
            print(f"warning: entry point {name} = {path} (group {ENTRY_POINT_GROUP}) is left out: {exc}",
                  file=sys.stderr)
            continue
        loadable[name] = path
    return loadable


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


_MISSING = object()


def _raised(exc: BaseException) -> str:
    """`TYPE: MESSAGE` of an exception a plugin raised, on one line and cut short."""
    try:
        text = " ".join(str(exc).split())
    except Exception:  # a message that cannot be shown must not hide the failure itself
        text = ""
    text = text if len(text) <= 200 else text[:197] + "..."
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _show(cls: object) -> str:
    if isinstance(cls, type):
        return f"{cls.__module__}.{cls.__qualname__}"
    return f"{type(cls).__name__} {cls!r}"[:60]
