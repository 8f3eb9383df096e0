"""The shared rules: time windows and the divergence bound on commands."""

import numpy as np

from dawr_mj.conventions import HUGE, TWIN, control_is_huge, in_window
from dawr_mj.spec.rules import TWIN_NAME


def test_a_window_edge_on_a_step_instant_falls_on_the_step_it_names():
    t = np.arange(3000) * 1e-3  # 1.0 and 2.0 are computed as 1000 * 0.001, 2000 * 0.001
    on = in_window(t, 1.0, 2.0)
    assert np.flatnonzero(on)[[0, -1]].tolist() == [1000, 1999]
    assert in_window(0.5, 0.5, 1.0) and not in_window(1.0, 0.5, 1.0)


def test_the_divergence_bound_catches_huge_infinite_and_nan_commands():
    assert not control_is_huge(np.zeros((2, 7)))
    assert not control_is_huge(np.full(3, np.nextafter(HUGE, 0.0)))
    for bad in (HUGE, -HUGE, np.inf, -np.inf, np.nan):
        u = np.zeros((2, 3))
        u[1, 2] = bad
        assert control_is_huge(u), bad


def test_the_scenario_schema_calls_the_twin_by_the_loops_label():
    assert TWIN_NAME == TWIN == "unsaturated"
