"""The MuJoCo runs of section 5 against a plain ODE integration of eqs. (32)-(44).

The reference solution below uses nothing from the project and no MuJoCo: the paper's equations
written out, integrated with RK4 at 0.05 ms (the prefilter integrated alongside).
"""

import functools
import math

import pytest

from tests.conftest import paper_outcome

M, SIGMA2, FC, ULIM = 6.67, 48.54, 25.0, 100.0


def _sgn(x):
    return (x > 0) - (x < 0)


@functools.cache  # the clamped loop without AW serves both tests below
def _simulate(*, force: bool, daw: bool, h: float, t_end: float, limit: float = ULIM):
    """Eqs. (32)-(37) (position) or (38)-(44) (force), the actuator clamped at +-limit (infinite:
    the unsaturated loop); returns (t, y, y_d) lists (not to be changed: they are cached)."""
    if force:
        k_e, KP, KD, KI, r, d_on = 1000.0, 10.0, 5.0, 10.0, 50.0, (1.0, 6.0)
        g = k_e / M  # eq. (42)
    else:
        k_e, KP, KD, KI, r, d_on = 0.0, 1000.0, 500.0, 4000.0, 0.1, (1.0, 4.0)
        g = 1.0 / M  # eq. (35)
    kp, kd, ki = g * KP, g * KD, g * KI

    def deriv(t, s):
        q, v, xc, p, w, yd, dyd = s
        ddyd = 130.0 * (r - yd) - 11.4 * dyd  # eqs. (37), (44)
        f_dist = 98.0 if d_on[0] <= t < d_on[1] else 0.0
        fric = FC * _sgn(v) + SIGMA2 * v
        if force:
            y, dy = k_e * q, k_e * v
            # eq. (41), with its +sigma_2 sign (eq. 34 as printed has -)
            u = fric + y + (M / k_e) * (ddyd - kp * (y - yd) - kd * (dy - dyd) - ki * xc)
        else:
            y, dy = q, v
            u = fric + M * (ddyd - kp * (y - yd) - kd * (dy - dyd) - ki * xc)  # eq. (34)
        sat = max(-limit, min(limit, u))
        a = (sat - fric - f_dist - k_e * q) / M  # eqs. (32), (38)
        aw_in = g * (u - sat) if daw else 0.0  # eq. (18): B_p K_aw (u - sat(u))
        return (v, a, (y - yd) + (p if daw else 0.0), w, -kp * p - kd * w + aw_in, dyd, ddyd)

    s = (0.0,) * 7
    t, out = 0.0, ([], [], [])
    for _ in range(int(round(t_end / h))):
        y = s[0] * (k_e if force else 1.0)
        out[0].append(t), out[1].append(y), out[2].append(s[5])
        k1 = deriv(t, s)
        k2 = deriv(t + h / 2, tuple(a + h / 2 * b for a, b in zip(s, k1, strict=True)))
        k3 = deriv(t + h / 2, tuple(a + h / 2 * b for a, b in zip(s, k2, strict=True)))
        k4 = deriv(t + h, tuple(a + h * b for a, b in zip(s, k3, strict=True)))
        steps = zip(s, k1, k2, k3, k4, strict=True)
        s = tuple(a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in steps)
        t += h
    return out


def _overshoot(t, y, yd, release):
    """The overshoot after release: max(0, max over t >= t_r of -s e), s = sign(e(t_r))."""
    i = next(k for k, tk in enumerate(t) if tk >= release - 1e-12)
    s = math.copysign(1.0, y[i] - yd[i])
    return max(0.0, max(-s * (yk - ydk) for yk, ydk in zip(y[i:], yd[i:], strict=True)))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("scenario", "force", "release", "tolerance"),
    [("paper_position", False, 4.0, 0.03), ("paper_force", True, 6.0, 0.05)],
)
@pytest.mark.parametrize("compensator", ["none", "daw"])
def test_overshoot_matches_plain_ode(scenario, force, release, tolerance, compensator):
    t, y, yd = _simulate(force=force, daw=compensator == "daw", h=5e-5, t_end=release + 4.0)
    expected = _overshoot(t, y, yd, release)
    outcome = paper_outcome(scenario)
    measured = outcome.metrics[compensator]["overshoot"][0]
    assert expected > 0
    assert measured == pytest.approx(expected, rel=tolerance), (measured, expected)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("scenario", "force", "window"),
    [("paper_position", False, (1.0, 4.0)), ("paper_force", True, (1.0, 6.0))],
)
def test_the_unsaturated_loops_overshoot_matches_the_plain_ode(scenario, force, window):
    """The twin is judged on the side the disturbance pushed the saturated uncompensated loop to
    (the sign of its mean error over the window), not on the sign of its own small residual at
    release: in 5.2 that reported 0.275 N for a 6.36 N bump."""
    start, release = window
    t, y, yd = _simulate(force=force, daw=False, h=5e-5, t_end=release + 4.0)
    pushed = [yk - ydk for tk, yk, ydk in zip(t, y, yd, strict=True) if start <= tk < release]
    side = math.copysign(1.0, sum(pushed))
    t, y, yd = _simulate(force=force, daw=False, h=5e-5, t_end=release + 4.0, limit=math.inf)
    i = next(k for k, tk in enumerate(t) if tk >= release - 1e-12)
    expected = max(0.0, max(-side * (yk - ydk) for yk, ydk in zip(y[i:], yd[i:], strict=True)))
    outcome = paper_outcome(scenario)
    assert outcome.judging.side[0] == side
    measured = outcome.metrics["unsaturated"]["overshoot"][0]
    assert expected > 0
    assert measured == pytest.approx(expected, rel=0.03), (measured, expected)
