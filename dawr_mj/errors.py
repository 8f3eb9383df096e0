"""The project's exceptions: one base class, one subclass per kind of failure."""

from __future__ import annotations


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
    """One invalid field: where it is, what it holds and what would be accepted."""

    __slots__ = ("file", "field", "value", "allowed")

    def __init__(self, file: str, field: str, value: object, allowed: str):
        self.file = file
        self.field = field
        self.value = value
        self.allowed = allowed

    def __str__(self) -> str:
        where = f"{self.file}: " if self.file else ""
        field = self.field or "(document)"
        return f"{where}field '{field}': got {_show(self.value)}; {self.allowed}"

    def __repr__(self) -> str:
        return f"Problem({self.file!r}, {self.field!r}, {self.value!r}, {self.allowed!r})"


class ModelParityError(DawrError):
    """Pinocchio's M, C qd or G disagree with MuJoCo's beyond the tolerance."""


class OutputError(DawrError):
    """A result cannot be written: the output folder is a file, not writable, or the disk is full."""


class SimulationDiverged(DawrError):
    """A run produced non-finite numbers or MuJoCo reported instability."""


def _show(value: object, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
