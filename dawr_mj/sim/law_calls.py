"""The loop's calls into the laws, guarded in one place: a law that raises, or gives back what is
not x_c, ends its own rows and no other.

Each law (`Compensator`) of a batch works on a slice of its rows. Per step the loop calls
`correct_accel` (a law that `corrects_command`, at a control step), reads `x_aw` (a law that
`uses_x_aw`) and, at the end of a hold, `advance_in_place`. A call that raises (any exception,
`SystemExit` too; KeyboardInterrupt still interrupts), an `advance` that returns anything but a
real array of shape (rows, m) (None, a complex, a bool or object array, the wrong shape: refused,
never coerced), a `correct_accel` that returns anything but None, or a NaN or infinity the law
left in its live rows of x_c (or, from `correct_accel`, of a_y) is the law's failure: `LawCalls`
stops calling the law, zeroes its rows' x_c and a_y (they go on being computed, unused, as a
diverged row's do) and hands the loop the rows, the step and the reason, e.g. `law 'my_law'
raised ZeroDivisionError('division by zero') in advance at step 1234 (t = 1.234 s)`; the loop
ends those rows at that step with status `failed` (`Record.end`). The other laws' rows run on as
if the failed law had never been there.

The checks cost the built-in laws (trusted: their own fast in-place steps run as they are)
nothing per step beyond the calls themselves: a non-finite x_c or a_y makes the command u
non-finite, which the loop's divergence rule checks every control step anyway; only then does
`blame` look at x_c and a_y, to tell a law's NaN from a closed loop that gave up. Another class
(a plugin) that keeps the generic `advance_in_place` has its `advance` called here and the
returned value checked before it is written into x_c; one with an `advance_in_place` of its own
writes x_c itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dawr_mj.compensators import Compensator, StepSignals
from dawr_mj.compensators.declaration import builtin_laws

SHOWN_CHARS = 200
"""The longest an exception or a returned value is shown in a reason (one line)."""

Failure = tuple[slice, int, str]
"""A failed law's rows, the step at which they end and the reason."""


def shown(value: object) -> str:
    """`repr(value)` on one line, at most `SHOWN_CHARS` long (a repr that raises: the type's name)."""
    try:
        text = repr(value)
    except Exception:  # noqa: BLE001 - a plugin's repr is its own code too
        text = f"<{type(value).__name__}>"
    text = " ".join(text.split())
    return text if len(text) <= SHOWN_CHARS else text[: SHOWN_CHARS - 3] + "..."


def refusal(value: object, shape: tuple[int, ...]) -> str | None:
    """Why `value` is not an x_c of `shape` (a real float or integer array of exactly that shape,
    nothing converted), or None."""
    if not isinstance(value, np.ndarray):
        what = "None" if value is None else f"{type(value).__name__} {shown(value)}"
        return f"returned {what}, expected an array of shape {shape}"
    if value.dtype.kind not in "fiu":
        return f"returned an array of {value.dtype}, expected real numbers (float or int) of shape {shape}"
    if value.shape != shape:
        return f"returned an array of shape {value.shape}, expected {shape}"
    return None


def is_built_in(law: Compensator) -> bool:
    """Whether `law` is exactly a built-in law's class (a subclass of one is a plugin)."""
    return any(type(law) is declared.law for declared in builtin_laws().values())


@dataclass(eq=False)
class _Call:
    """One law object of the batch and what it is called with (views of the loop's buffers)."""

    law: Compensator
    rows: slice
    name: str
    signals: StepSignals
    a_y: np.ndarray
    checked: bool
    """Its `advance` is called here and its value checked (a plugin with the generic in-place step)."""


class LawCalls:
    """The laws of a batch, called through one guard (see the module docstring).

    laws: (law, rows) as `RowBatch.laws`; signals: the batch's `StepSignals` (each law gets views
    of its rows); names: each law's name in reasons; a_y: (rows, m) the loop's output acceleration
    command; h: the plant's step [s]. Each call at step k returns the failures it found, as
    `Failure`s (none: an empty list).
    """

    def __init__(self, laws: list[tuple[Compensator, slice]], signals: StepSignals, names: list[str],
                 a_y: np.ndarray, h: float):
        self._x_c, self._a_y, self._h = signals.x_c, a_y, h
        self._calls = [
            _Call(law, rows, name, _rows_of(signals, rows), a_y[rows],
                  checked=not is_built_in(law) and type(law).advance_in_place is Compensator.advance_in_place)
            for (law, rows), name in zip(laws, names, strict=True)
        ]
        every_row = range(signals.x_c.shape[0])
        self._owner: list[_Call | None] = [None] * len(every_row)  # the law of each row
        for call in self._calls:
            for r in every_row[call.rows]:
                self._owner[r] = call
        self._commanding = [call for call in self._calls if call.law.corrects_command]
        self._recording = [call for call in self._calls if call.law.uses_x_aw]

    @property
    def commanding(self) -> bool:
        """Whether a law still to be called corrects a_y (`correct_accel`)."""
        return bool(self._commanding)

    @property
    def recording(self) -> bool:
        """Whether a law still to be called keeps an x_aw to record."""
        return bool(self._recording)

    def correct_accel(self, k: int) -> list[Failure]:
        """Each commanding law's correction of its rows of a_y, in place (a control step k)."""
        failed = []
        for call in self._commanding:
            try:
                returned = call.law.correct_accel(call.a_y)
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # noqa: BLE001 - SystemExit too: a law never ends the run
                failed.append((call, f"raised {shown(exc)}", "correct_accel", k))
                continue
            if returned is not None:  # a correction returned instead of made in place would be lost
                why = f"returned {shown(returned)}, expected None (it corrects a_y in place)"
                failed.append((call, why, "correct_accel", k))
        return self._failures(failed) if failed else []

    def record_x_aw(self, x_aw: np.ndarray, k: int) -> list[Failure]:
        """Copy each recording law's x_aw into x_aw (rows, 2, m), the record of step k."""
        failed = []
        for call in self._recording:
            try:
                x_aw[call.rows] = call.law.x_aw
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # noqa: BLE001
                failed.append((call, f"raised {shown(exc)}", "reading x_aw", k))
        return self._failures(failed) if failed else []

    def advance(self, k: int) -> list[Failure]:
        """Advance every law: x_c of step k + 1 over the loop's x_c (the end of a hold at step k)."""
        failed = []
        for call in self._calls:
            try:
                if call.checked:
                    value = call.law.advance(call.signals)
                    why = refusal(value, call.signals.x_c.shape)
                    if why is not None:
                        failed.append((call, why, "advance", k))
                        continue
                    call.signals.x_c[:] = value
                else:
                    call.law.advance_in_place(call.signals)
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # noqa: BLE001
                failed.append((call, f"raised {shown(exc)}", "advance", k))
        return self._failures(failed) if failed else []

    def blame(self, rows: list[int], k: int) -> list[Failure]:
        """Of `rows`, whose command u is non-finite or huge at control step k, those whose law left
        x_c non-finite (its last advance, at step k - 1) or a_y (its correct_accel, at step k):
        their laws' failures. The rest diverged. (At the run's end, k is the control step that
        would follow the last advance.)"""
        failed = []
        for r in rows:
            call = self._owner[r]
            if call not in self._calls or any(failure[0] is call for failure in failed):
                continue
            x_c, a_y = self._x_c[r], self._a_y[r]
            if not np.all(np.isfinite(x_c)):
                failed.append((call, f"produced a non-finite x_c ({shown(x_c.tolist())})", "advance", k - 1))
            elif call.law.corrects_command and not np.all(np.isfinite(a_y)):
                failed.append((call, f"made a_y non-finite ({shown(a_y.tolist())})", "correct_accel", k))
        return self._failures(failed) if failed else []

    def _failures(self, failed: list[tuple[_Call, str, str, int]]) -> list[Failure]:
        """Stop calling the failed laws and zero their rows; their `Failure`s."""
        ended = []
        for call, why, where, k in failed:
            for calls in (self._calls, self._commanding, self._recording):
                if call in calls:
                    calls.remove(call)
            self._x_c[call.rows] = 0.0
            self._a_y[call.rows] = 0.0
            reason = f"law '{call.name}' {why} in {where} at step {k} (t = {k * self._h:.6g} s)"
            ended.append((call.rows, k, reason))
        return ended


def _rows_of(signals: StepSignals, rows: slice) -> StepSignals:
    """The signals of some rows only: views of the batch's buffers, so made once per run."""
    views = {name: getattr(signals, name)[rows] for name in ("e", "de", "x_c", "excess_accel", "u", "sat_u")}
    return StepSignals(**views, h=signals.h)
