import numpy as np
import pytest

from dawr_mj.control.gains import PidGains, check_assumptions


def test_force_level_conversion_matches_eq_36():
    g = PidGains.from_force_level(1000.0, 500.0, 4000.0, np.array([6.67]))
    assert g.aw_matrix(0) == pytest.approx(np.array([[0, 1], [-149.925, -74.963]]), abs=1e-3)
    assert check_assumptions(g) == []


def test_force_level_conversion_matches_eq_43():
    g = PidGains.from_force_level(10.0, 5.0, 10.0, np.array([6.67 / 1000.0]))
    assert g.aw_matrix(0) == pytest.approx(np.array([[0, 1], [-1499.25, -749.625]]), abs=1e-2)


@pytest.mark.parametrize(("kp", "kd", "ki", "broken"), [(1.0, 1.0, 2.0, {2}), (1.0, -1.0, 0.5, {1, 2})])
def test_assumption_violations_are_reported_with_eigenvalues(kp, kd, ki, broken):
    violations = check_assumptions(PidGains(kp, kd, ki))
    assert {v.assumption for v in violations} == broken
    text = violations[-1].describe(["slider"])
    assert "slider" in text and "eigenvalues [" in text

@pytest.mark.parametrize(("wn", "zeta", "ratio"), [(15.0, 1.0, 1.0), (8.0, 0.5, 2.0), (30.0, 1.5, 0.2)])
def test_frequency_gains_put_the_poles_of_matrix_17_where_asked(wn, zeta, ratio):
    gains = PidGains.from_poles(np.array([wn]), np.array([zeta]), np.array([ratio]))
    poles = np.sort_complex(np.linalg.eigvals(gains.closed_loop_matrix(0)))
    pair = np.roots([1.0, 2 * zeta * wn, wn**2])
    expected = np.sort_complex(np.concatenate([pair, [-ratio * wn]]))
    np.testing.assert_allclose(poles, expected, atol=1e-4 * wn)  # a triple root is found to ~eps^(1/3)
    assert check_assumptions(gains) == []


def test_a_triple_pole():
    gains = PidGains.from_poles(np.array([10.0, 2.0]), np.ones(2), np.ones(2))
    np.testing.assert_allclose(gains.kp, [300.0, 12.0])
    np.testing.assert_allclose(gains.kd, [30.0, 6.0])
    np.testing.assert_allclose(gains.ki, [1000.0, 8.0])
