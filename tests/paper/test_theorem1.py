"""Theorem 1 is an exact identity (README: "Discretised so that Theorem 1 stays exact"): with DAW,
x_c equals the twin's x_c."""

import numpy as np

from tests.conftest import paper_outcome


def test_daw_makes_J_zero_to_round_off_on_the_position_experiment():
    outcome = paper_outcome("paper_position")
    j_none = outcome.metrics["none"]["J"][0]
    j_daw = outcome.metrics["daw"]["J"][0]
    assert j_none > 1e-3  # the saturation really happened
    assert j_daw / j_none < 1e-12


def test_daw_controller_state_equals_the_twins_at_every_step():
    outcome = paper_outcome("paper_position")
    daw, twin = outcome.result.traces["daw"], outcome.result.twin
    scale = np.max(np.abs(twin.x_c))
    assert np.max(np.abs(daw.x_c - twin.x_c)) < 1e-12 * scale
    # and psi + x_aw replays the twin's error (eq. 31 with d = 0 or constant M)
    assert np.max(np.abs(daw.e[:, 0] + daw.x_aw[:, 0, 0] - twin.e[:, 0])) < 1e-12


def test_without_compensation_the_states_part():
    outcome = paper_outcome("paper_position")
    none, twin = outcome.result.traces["none"], outcome.result.twin
    assert np.max(np.abs(none.x_c - twin.x_c)) > 0.05
