"""The paper's section-5 claims, as measured on the MuJoCo runs."""

import numpy as np
import pytest

from tests.conftest import paper_outcome

WINDOWS = {"paper_position": (1.0, 4.0), "paper_force": (1.0, 6.0)}
PAPERS = ["paper_position", pytest.param("paper_force", marks=pytest.mark.slow)]
"""Sec. 5.2 takes seconds to run at 0.1 ms (the fast lane checks the claims on 5.1)."""


@pytest.mark.parametrize("name", PAPERS)
def test_without_compensator_x_c_grows_about_linearly_while_saturated(name):
    outcome = paper_outcome(name)
    trace = outcome.result.traces["none"]
    start, end = WINDOWS[name]
    saturated = np.abs(trace.u[:, 0] - trace.sat_u[:, 0]) > 1e-9
    window = (trace.t >= start + 0.5) & (trace.t < end) & saturated
    assert window.mean() > 0.3 * (end - start - 0.5) / trace.t[-1]
    t, x = trace.t[window], trace.x_c[window, 0]
    slope, intercept = np.polyfit(t, x, 1)
    residual = x - (slope * t + intercept)
    r2 = 1 - residual.var() / x.var()
    assert r2 > 0.99, r2
    # the integrator runs on: over the window it gains most of its peak
    assert abs(x[-1] - x[0]) > 0.5 * outcome.metrics["none"]["peak_abs_xc"][0]


@pytest.mark.parametrize("name", PAPERS)
def test_daw_overshoot_is_at_least_five_times_smaller(name):
    m = paper_outcome(name).metrics
    assert m["none"]["overshoot"][0] > 0
    assert m["daw"]["overshoot"][0] * 5 <= m["none"]["overshoot"][0]


@pytest.mark.parametrize("name", PAPERS)
def test_daw_x_c_stays_near_the_twins(name):
    outcome = paper_outcome(name)
    twin = outcome.result.twin.x_c[:, 0]
    gap_daw = np.max(np.abs(outcome.result.traces["daw"].x_c[:, 0] - twin))
    gap_none = np.max(np.abs(outcome.result.traces["none"].x_c[:, 0] - twin))
    assert gap_daw < 0.1 * gap_none
    assert outcome.metrics["daw"]["peak_abs_xc"][0] < 0.25 * outcome.metrics["none"]["peak_abs_xc"][0]
