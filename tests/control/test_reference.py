import numpy as np
import pytest

from dawr_mj.control.reference import MinimumJerk, PrefilteredStep, Sinusoid


@pytest.mark.parametrize(("a1", "a0"), [(11.4, 130.0), (20.0, 100.0), (30.0, 100.0)])
def test_closed_form_matches_integrating_the_filter(a1, a0):
    ref = PrefilteredStep(initial=np.array([0.2]), step=np.array([0.1]), a1=a1, a0=a0)
    h, n = 1e-5, 200000
    y, dy = 0.0, 0.0
    t_check = {50000: None, 100000: None, 199999: None}
    for k in range(n):
        if k in t_check:
            t_check[k] = (y, dy)
        ddy = a0 * (0.1 - y) - a1 * dy
        dy += h * ddy
        y += h * dy
    for k, (y_num, dy_num) in t_check.items():
        yd, dyd, _ = ref.sample(np.array([k * h]))
        assert yd[0, 0] - 0.2 == pytest.approx(y_num, abs=2e-5)
        assert dyd[0, 0] == pytest.approx(dy_num, abs=2e-4)


def test_derivatives_are_consistent():
    ref = PrefilteredStep(initial=np.zeros(2), step=np.array([0.1, -2.0]), a1=11.4, a0=130.0)
    t = np.linspace(0, 2, 2001)
    y, dy, ddy = ref.sample(t)
    assert np.allclose(np.gradient(y, t, axis=0)[1:-1], dy[1:-1], atol=1e-3 * 2)
    assert np.allclose(np.gradient(dy, t, axis=0)[1:-1], ddy[1:-1], atol=0.05 * 2)
    assert y[0] == pytest.approx([0, 0]) and ddy[0] == pytest.approx([13.0, -260.0])

def _derivatives_match(ref, t):
    """y_d' and y_d'' against central differences of the sampled y_d and y_d'."""
    h = 1e-6
    y_m, dy_m, _ = ref.sample(t - h)
    y_p, dy_p, _ = ref.sample(t + h)
    _, dy, ddy = ref.sample(t)
    np.testing.assert_allclose(dy, (y_p - y_m) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(ddy, (dy_p - dy_m) / (2 * h), atol=1e-5)


def test_minimum_jerk_moves_rest_to_rest_through_its_targets():
    ref = MinimumJerk(
        initial=np.array([0.1, -0.2]),
        offsets=np.array([[0.5, 0.0], [0.0, -0.3]]),
        starts=np.array([0.5, 2.0]),
        durations=np.array([1.0, 0.5]),
    )
    t = np.array([0.0, 0.5, 1.0, 1.5, 1.8, 2.0, 2.25, 2.5, 3.0])
    y, dy, ddy = ref.sample(t)
    np.testing.assert_allclose(y[[0, 1]], [[0.1, -0.2]] * 2)
    np.testing.assert_allclose(y[2], [0.1 + 0.25, -0.2])  # halfway: s(1/2) = 1/2
    np.testing.assert_allclose(y[[3, 4, 5]], [[0.6, -0.2]] * 3)
    np.testing.assert_allclose(y[[7, 8]], [[0.1, -0.5]] * 2)
    np.testing.assert_allclose(dy[2], [0.5 * 1.875, 0.0])  # peak speed 15/8 D / T
    assert np.all(dy[[0, 1, 3, 4, 5, 7, 8]] == 0) and np.all(ddy[[0, 3, 5, 8]] == 0)
    _derivatives_match(ref, np.linspace(0.01, 2.99, 37))
    np.testing.assert_allclose(ref.step, [0.5, 0.3])


def test_minimum_jerk_refuses_overlapping_moves():
    with pytest.raises(ValueError, match="must not overlap"):
        MinimumJerk(np.zeros(1), np.array([[1.0], [0.0]]), np.array([0.0, 0.5]), np.array([1.0, 1.0]))


def test_sinusoid_and_its_derivatives():
    ref = Sinusoid(
        initial=np.array([0.2]),
        amplitude=np.array([0.1]),
        frequency=np.array([0.5]),
        phase=np.array([0.3]),
        offset=np.array([-0.05]),
    )
    y, _, _ = ref.sample(np.array([0.0, 1.0]))
    np.testing.assert_allclose(y[:, 0], [0.15 + 0.1 * np.sin(0.3), 0.15 + 0.1 * np.sin(np.pi + 0.3)])
    _derivatives_match(ref, np.linspace(0.0, 3.0, 31))


def test_prefiltered_step_derivatives():
    _derivatives_match(
        PrefilteredStep(np.zeros(2), np.array([0.1, -1.0]), 11.4, 130.0), np.linspace(0.01, 2, 20)
    )
