"""The control period: a controller that acts every N plant steps and holds u in between."""

import numpy as np
import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate
from dawr_mj.errors import ScenarioError
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import paper_document
from tests.oracle_loop import simulate_oracle

EVERY = 4


def _slider(period=None, compensators=("none", "daw")):
    doc = paper_document()
    doc["duration"] = 2.0
    doc["disturbances"][0]["end"] = 1.5
    doc["compensators"] = list(compensators)
    if period is not None:
        doc["controller"]["period"] = period
    return build(validate_scenario(doc, file="slider.yaml"))


def _rows(result):
    return [*result.traces.values(), result.twin]


def test_a_period_equal_to_the_step_is_the_loop_without_one():
    default, explicit = _slider(), _slider(period=0.001)
    assert explicit.control_every == 1
    for a, b in zip(_rows(simulate(default)), _rows(simulate(explicit)), strict=True):
        for field in ("q", "u", "sat_u", "x_c", "x_aw"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), (a.label, field)


@pytest.fixture(scope="module")
def held():
    exp = _slider(period=EVERY * 0.001)
    return exp, simulate(exp)


def test_a_longer_period_gives_the_oracles_numbers(held):
    exp, result = held
    assert exp.control_every == EVERY and exp.control_period == pytest.approx(0.004)
    reference = simulate_oracle(exp)
    for a, b in zip(_rows(result), _rows(reference), strict=True):
        assert np.array_equal(a.u, b.u) and np.array_equal(a.x_c, b.x_c)


def test_u_and_the_controller_state_are_held_between_control_steps(held):
    _, result = held
    for trace in _rows(result):
        n = trace.t.size // EVERY * EVERY
        for field in ("u", "x_c"):
            blocks = getattr(trace, field)[:n].reshape(n // EVERY, EVERY, -1)
            assert np.array_equal(blocks, np.repeat(blocks[:, :1], EVERY, axis=1)), (trace.label, field)
        # the plant is stepped every plant step: q moves inside a hold
        assert np.any(np.diff(trace.q[:EVERY * 50, 0]) != 0)


def test_the_integrator_advances_by_the_control_period(held):
    """Without compensation x_c' = e: one control step adds period x e at the control instant."""
    _, result = held
    for trace in (result.traces["none"], result.twin):
        ticks = np.arange(0, trace.t.size - EVERY, EVERY)
        e = (trace.y - trace.y_d)[ticks]
        np.testing.assert_allclose(trace.x_c[ticks + EVERY], trace.x_c[ticks] + 0.004 * e, rtol=1e-13, atol=0)


def test_a_4_ms_hold_stays_close_to_acting_every_1_ms_step(held):
    """The loop's poles are far below the 125 Hz Nyquist rate of a 4 ms hold: the peaks of x_c
    and of the tracking error move by under 2 %."""
    _, result = held
    every_step = simulate(_slider())
    for a, b in zip(_rows(result), _rows(every_step), strict=True):
        for values in (lambda t: t.x_c, lambda t: t.y - t.y_d):
            assert np.abs(values(a)).max() == pytest.approx(np.abs(values(b)).max(), rel=0.02), a.label


def test_laws_check_their_parameters_against_the_control_period():
    # back-calculation needs T_t > h / 2 with h the step it is advanced by: here the period
    _slider(period=0.001, compensators=[{"name": "backcalc", "tracking_time": 0.0015}])
    with pytest.raises(ScenarioError) as info:
        exp = _slider(period=0.004, compensators=[{"name": "backcalc", "tracking_time": 0.0015}])
        simulate(exp)
    (p,) = info.value.problems
    assert p.field == "compensators.0" and "h / 2 = 0.002 s" in p.allowed
