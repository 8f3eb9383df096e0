import numpy as np
import pytest

from dawr_mj.reference import PrefilteredStep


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
