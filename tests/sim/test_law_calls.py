"""The loop's guard on every call into a law (`dawr_mj.sim.law_calls`): whatever a law raises,
returns or writes, at whatever step, its own row ends `failed` with a reason naming the law, the
call and the step, and every other row is the same to the bit as in a run without that law."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate
from dawr_mj.compensators import Compensator
from dawr_mj.compensators.registry import register_compensator
from dawr_mj.sim.trace import Trace
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import paper_document

STEPS = 150
FIELDS = ("t", "q", "qd", "y", "dy", "y_d", "x_c", "x_aw", "u", "sat_u", "f_wall", "d")


class Odd(BaseException):
    """Neither an Exception nor an interrupt."""


class BadRepr(Exception):
    def __repr__(self):
        raise RuntimeError("no repr")


EXCEPTIONS = [ZeroDivisionError("division by zero"), ValueError("two\nlines"), SystemExit(2), SystemExit(0),
              MemoryError(), RecursionError(), KeyError("k"), Odd(), BadRepr(), GeneratorExit()]


class Hostile(Compensator):
    """none's update (x_c+ = x_c + h e) until the planned call: then `plan`'s action."""

    name = "hostile"
    corrects_command = True
    plan: tuple = ("advance", -1, "raise", None)
    """(call, step, action, value): at `call`'s step `step`, raise `value`, return it, or write it."""

    def __init__(self, gains, rows):
        super().__init__(gains, rows)
        self.calls = {"advance": 0, "correct_accel": 0}

    def _act(self, call: str, written: np.ndarray, returned):
        """What `call` returns this time: `returned`, or at the planned step the plan's act (raise
        the value, write it over `written`, or return it)."""
        step = self.calls[call]
        self.calls[call] += 1
        if self.plan[:2] != (call, step):
            return returned
        _, _, action, value = self.plan
        if action == "raise":
            raise value
        if action == "write":
            written[:] = value
            return returned
        return value

    def correct_accel(self, a_y):
        return self._act("correct_accel", a_y, None)

    def advance(self, s):
        x_c = s.x_c + s.h * s.e
        return self._act("advance", x_c, x_c)


class HostileInPlace(Hostile):
    """Its own in-place step (x_c written over the loop's buffer, nothing returned to check)."""

    name = "hostile_in_place"

    def advance_in_place(self, s):
        np.add(s.x_c, s.h * s.e, out=s.x_c)
        self._act("advance", s.x_c, None)


def _array(dtype, shape, fill):
    with np.errstate(invalid="ignore"):
        return np.full(shape, fill).astype(dtype)


RETURNED = st.one_of(
    st.sampled_from([None, 1.0 + 2.0j, "x", 0.5, [[0.0]], np.float64(0.0), np.zeros((1, 1))]),
    st.builds(_array, st.sampled_from([float, np.float32, int, bool, complex, object, str]),
              st.sampled_from([(), (1,), (1, 1), (2, 1), (1, 2), (0, 1)]),
              st.sampled_from([0.0, 1.0, math.nan, math.inf, -math.inf])),
)
WRITTEN = st.sampled_from([math.nan, math.inf, -math.inf])


def _plans():
    advance = st.one_of(
        st.tuples(st.just("raise"), st.sampled_from(EXCEPTIONS)),
        st.tuples(st.just("return"), RETURNED),
        st.tuples(st.just("write"), WRITTEN),
    )
    in_place = st.one_of(st.tuples(st.just("raise"), st.sampled_from(EXCEPTIONS)),
                         st.tuples(st.just("write"), WRITTEN))
    correct = st.one_of(
        st.tuples(st.just("raise"), st.sampled_from(EXCEPTIONS)),
        st.tuples(st.just("write"), WRITTEN),
        st.tuples(st.just("return"), st.sampled_from([0.0, np.zeros((1, 1)), "x"])),
    )
    step = st.integers(0, STEPS - 1)
    return st.one_of(
        st.tuples(st.just(Hostile), st.just("advance"), step, advance),
        st.tuples(st.just(HostileInPlace), st.just("advance"), step, in_place),
        st.tuples(st.sampled_from([Hostile, HostileInPlace]), st.just("correct_accel"), step, correct),
    )


def _fails(call: str, action: str, value) -> bool:
    """Whether the planned act is the law's failure: anything but a finite real (1, 1) array from
    advance, and anything but None from correct_accel."""
    if action != "return":
        return True
    if call == "correct_accel":
        return value is not None
    x_c = isinstance(value, np.ndarray) and value.dtype.kind in "fiu" and value.shape == (1, 1)
    return not (x_c and np.all(np.isfinite(value)))


@pytest.fixture(scope="module")
def experiment():
    doc = paper_document()
    doc["duration"] = STEPS * 1e-3
    doc["disturbances"][0].update(start=0.02, end=0.1)
    return build(validate_scenario(doc, file="short.yaml"))


@pytest.fixture(scope="module")
def without(experiment):
    """The rows of a run without the hostile law."""
    result = simulate(experiment, ["none", "daw"])
    return {**result.traces, "unsaturated": result.twin}


def _assert_same(trace: Trace, other: Trace) -> None:
    assert trace.status == other.status and trace.reason == other.reason
    for name in FIELDS:
        assert np.array_equal(getattr(trace, name), getattr(other, name)), name


@pytest.mark.slow
@settings(max_examples=40)
@given(plan=_plans())
@example(plan=(HostileInPlace, "advance", STEPS - 1, ("write", math.nan)))  # no control step follows it
@example(plan=(Hostile, "advance", 0, ("raise", SystemExit(0))))
def test_a_hostile_law_ends_its_own_row_and_no_other(experiment, without, plan):
    cls, call, step, (action, value) = plan
    register_compensator(cls.name, cls)
    cls.plan = (call, step, action, value)
    result = simulate(experiment, ["none", "daw", cls.name])
    for label in ("none", "daw"):
        _assert_same(result.traces[label], without[label])
    _assert_same(result.twin, without["unsaturated"])
    hostile = result.traces[cls.name]
    if not _fails(call, action, value):
        assert hostile.status in ("ok", "diverged")
        return
    assert hostile.status == "failed", hostile.reason
    assert hostile.reason.startswith(f"law '{cls.name}' ") and "\n" not in hostile.reason
    assert hostile.reason.endswith(f" in {call} at step {step} (t = {step * 1e-3:.6g} s)"), hostile.reason
    assert hostile.t.size == step and hostile.diverged_at == pytest.approx(step * 1e-3)
    assert np.all(np.isfinite(hostile.x_c))


@pytest.mark.slow
def test_a_law_s_sys_exit_ends_its_row_but_an_interrupt_still_interrupts(experiment):
    register_compensator(Hostile.name, Hostile)
    Hostile.plan = ("advance", 10, "raise", SystemExit(0))
    result = simulate(experiment, ["none", Hostile.name])
    assert result.traces[Hostile.name].status == "failed" and result.traces["none"].status == "ok"
    Hostile.plan = ("advance", 10, "raise", KeyboardInterrupt())
    with pytest.raises(KeyboardInterrupt):
        simulate(experiment, ["none", Hostile.name])


def test_a_refused_value_is_named_with_what_was_expected():
    from dawr_mj.sim.law_calls import refusal, shown

    assert refusal(np.zeros((2, 3)), (1, 1)) == "returned an array of shape (2, 3), expected (1, 1)"
    assert refusal(None, (1, 1)) == "returned None, expected an array of shape (1, 1)"
    assert refusal(1j, (1, 1)) == "returned complex 1j, expected an array of shape (1, 1)"
    assert refusal(np.zeros((1, 1), dtype=bool), (1, 1)).startswith("returned an array of bool, expected")
    assert refusal(np.zeros((1, 1), dtype=int), (1, 1)) is None
    assert shown(BadRepr()) == "<BadRepr>" and len(shown("x" * 1000)) == 200
