"""The project's exceptions: one base class, one subclass per kind of failure."""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Iterator
from pathlib import Path


class DawrError(Exception):
    """Base class of every error the harness raises on purpose."""


class ScenarioError(DawrError):
    """A scenario (or sweep spec) is invalid.

    Each problem is one `Problem`: the file, the dotted field path, the offending value and what
    is allowed. `str(error)` renders one line per problem.
    """

    def __init__(self, problems: list[Problem]):
        if not problems:
            raise ValueError("ScenarioError needs at least one problem")
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class Problem:
    """One invalid field: where it is, what it holds and what would be accepted.

    It reads `FILE: field 'FIELD': got VALUE; ALLOWED`. A problem with the file as a whole (no
    field, and the value is the file itself: missing, a folder, unreadable) reads `FILE: ALLOWED`.
    """

    __slots__ = ("file", "field", "value", "allowed")

    def __init__(self, file: str, field: str, value: object, allowed: str):
        self.file = file
        self.field = field
        self.value = value
        self.allowed = allowed

    def __str__(self) -> str:
        where = f"{self.file}: " if self.file else ""
        if self.file and not self.field and self.value == self.file:
            return f"{where}{self.allowed}"
        field = self.field or "(document)"
        return f"{where}field '{field}': got {_show(self.value)}; {self.allowed}"

    def __repr__(self) -> str:
        return f"Problem({self.file!r}, {self.field!r}, {_show(self.value, 200)}, {self.allowed!r})"


class ModelParityError(DawrError):
    """Pinocchio's M, C qd or G disagree with MuJoCo's beyond the tolerance."""


class OutputError(DawrError):
    """A result cannot be written: the output folder is a file, not writable, or the disk is full."""


class NotRegularFile(ScenarioError):
    """A path the harness reads, or replaces with a file, is something else: a folder, a FIFO, a
    socket or a device (reading a FIFO waits for a writer for ever, a device may never end). It
    reads `FILE: a FIFO, not a regular file`; a `ScenarioError`, so that it joins the problems of
    the other files checked with it."""

    def __init__(self, path: str | Path, kind: str):
        self.path = str(path)
        self.kind = kind
        super().__init__([Problem(self.path, "", self.path, f"{kind}, not a regular file")])


class SimulationDiverged(DawrError):
    """A run produced non-finite numbers or MuJoCo reported instability."""


def _show(value: object, limit: int = 80) -> str:
    """repr(value), cut to `limit` characters ("..." at the end); a large value is walked only as
    far as the cut (a shared list nested ten levels deep may stand for billions of items)."""
    text = bounded_repr(value, limit + 1)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def bounded_repr(value: object, budget: int) -> str:
    """repr(value) when it is shorter than `budget` characters, else a prefix of it at least that
    long. Lists, tuples and dicts are written item by item and abandoned past the budget; a list
    inside itself reads `[...]` as in repr; an integer too long for str() is described."""
    pieces: list[str] = []
    written = 0
    for piece in _repr_pieces(value):
        pieces.append(piece)
        written += len(piece)
        if written >= budget:
            break
    return "".join(pieces)


_CONTAINERS = {list: ("[", "]"), tuple: ("(", ")"), dict: ("{", "}")}


def _repr_pieces(value: object) -> Iterator[str]:
    """repr(value) in pieces, depth first with a stack of its own (no recursion limit)."""
    stack: list[tuple[Iterator, int | None]] = [(iter([value]), None)]
    inside: set[int] = set()  # the containers being written, to spot one inside itself
    while stack:
        items, owner = stack[-1]
        item = next(items, _END)
        if item is _END:
            stack.pop()
            inside.discard(owner)
        elif isinstance(item, _Text):
            yield item.text
        elif type(item) in _CONTAINERS and id(item) in inside:
            yield _CONTAINERS[type(item)][0] + "..." + _CONTAINERS[type(item)][1]
        elif type(item) in _CONTAINERS:
            inside.add(id(item))
            stack.append((_container_parts(item), id(item)))
        else:
            yield _leaf_repr(item)


class _Text:
    """Punctuation between a container's items (a plain str would be an item)."""

    __slots__ = ("text",)

    def __init__(self, text: str):
        self.text = text


_END = object()


def _container_parts(value: list | tuple | dict) -> Iterator[object]:
    opening, closing = _CONTAINERS[type(value)]
    yield _Text(opening)
    for i, item in enumerate(value):
        if i:
            yield _Text(", ")
        if isinstance(value, dict):
            yield item
            yield _Text(": ")
            yield value[item]
        else:
            yield item
    yield _Text("," + closing if isinstance(value, tuple) and len(value) == 1 else closing)


def _leaf_repr(value: object) -> str:
    try:
        return repr(value)
    except ValueError:  # an int past sys.get_int_max_str_digits
        if isinstance(value, int):
            return f"<an integer of about {int(value.bit_length() * 0.30103) + 1} digits>"
        raise


def did_you_mean(value: object, choices: Iterable[str]) -> str:
    """` (did you mean 'X'?)` with X the choice closest to `value`, or "" if none is close.

    Close is difflib's: a similarity ratio of at least 0.6 (one or two typos in a name).
    """
    close = _closest(value, choices)
    return _SUGGESTION.format(close) if close is not None else ""


def did_you_mean_file(path: str | Path, *, folders: bool = False, written: str | Path | None = None) -> str:
    """`did_you_mean` for a missing `path`, over the YAML files beside it (and the folders, with
    `folders`); the suggestion is spelt with the folder of `written` (how the user wrote `path`,
    e.g. relative to a spec file), by default `path`'s own."""
    path = Path(path)
    try:
        entries = [p for p in path.parent.iterdir() if not p.name.startswith(".")]
    except OSError:  # the folder is missing too, or unreadable: nothing to suggest
        return ""
    names = [p.name for p in entries if p.suffix in (".yaml", ".yml") or (folders and p.is_dir())]
    close = _closest(path.name, names)  # names, not paths: a long shared folder makes any two alike
    folder = Path(written if written is not None else path).parent
    return _SUGGESTION.format(folder / close) if close is not None else ""


_SUGGESTION = " (did you mean '{}'?)"


def _closest(value: object, choices: Iterable[str]) -> str | None:
    close = difflib.get_close_matches(value, list(choices), n=1) if isinstance(value, str) else []
    return close[0] if close else None
