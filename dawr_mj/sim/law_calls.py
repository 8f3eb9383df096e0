"""The loop's calls into the laws, guarded in one place: a law that raises, or gives back what is
not x_c, ends its own rows and no other.

Each law (`Compensator`) of a batch works on a slice of its rows. Per step the loop calls
`correct_accel` (a law that `corrects_command`, at a control step), reads `x_aw` (a law that
`uses_x_aw`) and, at the end of a hold, `advance_in_place`. A call that raises (any exception,
`SystemExit` too; KeyboardInterrupt still interrupts), an `advance` that returns anything but a
real array of shape (rows, m) (None, a complex, a bool or object array, the wrong shape: refused,
never coerced), a `correct_accel` that returns anything but None, or a call that leaves a
non-finite number in the law's live rows of x_c (or of a_y) is the law's failure: `LawCalls`
stops calling the law, zeroes its rows' x_c and a_y (they go on being computed, unused, as a
diverged row's do) and hands the loop the rows and the reason, e.g. `law 'my_law' raised
ZeroDivisionError('division by zero') in advance at step 1234 (t = 1.234 s)`; the loop ends those
rows at that step with status `failed` (`Record.end`). The other laws' rows run on as if the
failed law had never been there.

The checks cost the built-in laws (trusted: their own fast in-place steps run as they are)
one pass over x_c per hold, for finiteness. Another class (a plugin) that keeps the generic
`advance_in_place` has its `advance` called here and the returned value checked before it is
written into x_c; one with an `advance_in_place` of its own writes x_c itself, and the finiteness
check judges it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from dawr_mj.compensators import Compensator, StepSignals
from dawr_mj.compensators.declaration import builtin_laws

SHOWN_CHARS = 200
"""The longest an exception or a returned value is shown in a reason (one line)."""


@numba.njit(cache=True)
def _first_bad_row(values, live):
    """The first row r with live[r] whose values[r] (rows, m) are not all finite, else -1."""
    for r in range(values.shape[0]):
        if live[r]:
            for j in range(values.shape[1]):
                if not np.isfinite(values[r, j]):
                    return r
    return -1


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


@dataclass
class _Call:
    """One law object of the batch and what it is called with (views of the loop's buffers)."""

    law: Compensator
    rows: slice
    name: str
    signals: StepSignals
    a_y: np.ndarray
    live: np.ndarray
    checked: bool
    """Its `advance` is called here and its value checked (a plugin with the generic in-place step)."""


class LawCalls:
    """The laws of a batch, called through one guard (see the module docstring).

    laws: (law, rows) as `RowBatch.laws`; signals: the batch's `StepSignals` (each law gets views
    of its rows); names: each law's name in reasons; a_y: (rows, m) the loop's output acceleration
    command; live: (rows,) bool, the rows still running (the loop's `Record.live`).
    `correct_accel` and `advance` return the failures of the step: (rows, reason) per failed law.
    """

    def __init__(self, laws: list[tuple[Compensator, slice]], signals: StepSignals, names: list[str],
                 a_y: np.ndarray, live: np.ndarray):
        self._x_c, self._a_y, self._live = signals.x_c, a_y, live
        self._calls = [
            _Call(law, rows, name, _rows_of(signals, rows), a_y[rows], live[rows],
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

    def correct_accel(self, k: int, t: float) -> list[tuple[slice, str]]:
        """Each commanding law's correction of its rows of a_y, in place (a control step k at t [s])."""
        failed = []
        for call in self._commanding:
            try:
                returned = call.law.correct_accel(call.a_y)
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # noqa: BLE001 - SystemExit too: a law never ends the run
                failed.append((call, f"raised {shown(exc)}"))
                continue
            if returned is not None:  # a correction returned instead of made in place would be lost
                failed.append((call, f"returned {shown(returned)}, expected None (it corrects a_y in place)"))
                continue
            bad = _first_bad_row(call.a_y, call.live)
            if bad >= 0:
                failed.append((call, f"made a_y non-finite ({shown(call.a_y[bad].tolist())})"))
        return self._failures(failed, "correct_accel", k, t)

    def record_x_aw(self, x_aw: np.ndarray, k: int, t: float) -> list[tuple[slice, str]]:
        """Copy each recording law's x_aw into x_aw (rows, 2, m), the record of step k at t [s]."""
        failed = []
        for call in self._recording:
            try:
                x_aw[call.rows] = call.law.x_aw
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # noqa: BLE001
                failed.append((call, f"raised {shown(exc)}"))
        return self._failures(failed, "reading x_aw", k, t)

    def advance(self, k: int, t: float) -> list[tuple[slice, str]]:
        """Advance every law: x_c of step k + 1 over the loop's x_c (the end of a hold at step k, t [s])."""
        failed = []
        for call in self._calls:
            try:
                if call.checked:
                    value = call.law.advance(call.signals)
                    why = refusal(value, call.signals.x_c.shape)
                    if why is not None:
                        failed.append((call, why))
                        continue
                    call.signals.x_c[:] = value
                else:
                    call.law.advance_in_place(call.signals)
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # noqa: BLE001
                failed.append((call, f"raised {shown(exc)}"))
        for call, _ in failed:
            self._x_c[call.rows] = 0.0  # out of the finiteness check below, and finite from now on
        bad = _first_bad_row(self._x_c, self._live)
        while bad >= 0:
            call = self._owner[bad]
            failed.append((call, f"produced a non-finite x_c ({shown(self._x_c[bad].tolist())})"))
            self._x_c[call.rows] = 0.0
            bad = _first_bad_row(self._x_c, self._live)
        return self._failures(failed, "advance", k, t)

    def _failures(self, failed: list[tuple[_Call, str]], where: str, k: int,
                  t: float) -> list[tuple[slice, str]]:
        """Stop calling the failed laws, zero their rows; their rows and reasons."""
        ended = []
        for call, why in failed:
            self._calls.remove(call)
            for calls in (self._commanding, self._recording):
                if call in calls:
                    calls.remove(call)
            self._x_c[call.rows] = 0.0
            self._a_y[call.rows] = 0.0
            ended.append((call.rows, f"law '{call.name}' {why} in {where} at step {k} (t = {t:.6g} s)"))
        return ended


def _rows_of(signals: StepSignals, rows: slice) -> StepSignals:
    """The signals of some rows only: views of the batch's buffers, so made once per run."""
    views = {name: getattr(signals, name)[rows] for name in ("e", "de", "x_c", "excess_accel", "u", "sat_u")}
    return StepSignals(**views, h=signals.h)
