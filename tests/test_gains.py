import numpy as np
import pytest

from dawr_mj.gains import PidGains, check_assumptions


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
