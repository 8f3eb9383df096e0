"""The metrics of one trace (dawr_mj.analysis.metrics) on hand-made traces: each expected number is derived
by hand in the test. h = 0.25 s and errors in powers of two keep every expected number exact."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from dawr_mj.analysis.metrics import (
    METRIC_UNITS,
    METRICS,
    Judging,
    clamped_steps,
    compute_metrics,
    default_band,
    metric_unit,
    overshoot_sides,
    release_index_of,
    settling_time,
)
from dawr_mj.sim.trace import Trace

H = 0.25
"""[s] t = 0, 0.25, ..., 1.75 for the usual 8 samples."""


def _columns(a) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    return a.reshape(-1, 1) if a.ndim == 1 else a


def _trace(y, *, y_d=None, x_c=None, u=None, sat_u=None, d=None, q=None, h=H, label="none",
           joints=None) -> Trace:
    """A row of n samples at step h. y, y_d, x_c: (n,) or (n, m); u, sat_u, d, q: (n,) or (n, nv).
    Omitted: y_d = x_c = 0, u = 0 (nv = m, or q's nv), sat_u = u (no clamp), d = 0, q = 0.
    `joints`: whether the outputs are the joints (their names the same); default: when nv = m."""
    y = _columns(y)
    n, m = y.shape
    if u is None:
        u = np.zeros((n, m if q is None else _columns(q).shape[1]))
    u = _columns(u)
    nv = u.shape[1]
    return Trace(
        label=label,
        saturated=label != "unsaturated",
        t=np.arange(n) * h,
        q=np.zeros((n, nv)) if q is None else _columns(q),
        qd=np.zeros((n, nv)),
        y=y,
        dy=np.zeros((n, m)),
        y_d=np.zeros((n, m)) if y_d is None else _columns(y_d),
        x_c=np.zeros((n, m)) if x_c is None else _columns(x_c),
        x_aw=np.zeros((n, 2, m)),
        u=u,
        sat_u=u.copy() if sat_u is None else _columns(sat_u),
        f_wall=np.zeros(n),
        d=np.zeros((n, nv)) if d is None else _columns(d),
        output_names=[f"j{i}" for i in range(m)] if (nv == m if joints is None else joints) else
        [f"y{i}" for i in range(m)],
        joint_names=[f"j{i}" for i in range(nv)],
    )


def _metrics(trace, twin=None, *, release=None, side=1.0, band=0.125, h=H,
             joint_range=None, effort_limit=None, saturation="clip") -> dict[str, np.ndarray]:
    """compute_metrics with one Judging for every output (side and band scalars or (m,)); the trace
    is its own twin unless one is given. joint_range: (nv, 2); omitted, no joint has a stop."""
    m, nv = trace.y.shape[1], trace.q.shape[1]
    if joint_range is None:
        joint_range = np.tile([-np.inf, np.inf], (nv, 1))
    judging = Judging(release, np.broadcast_to(np.asarray(side, dtype=float), (m,)).copy(),
                      np.broadcast_to(np.asarray(band, dtype=float), (m,)).copy(), h,
                      joint_range=joint_range, effort_limit=effort_limit, saturation=saturation)
    return compute_metrics(trace, trace if twin is None else twin, judging)


# ---- overshoot and peak_error_after_release


def test_overshoot_is_the_swing_past_the_reference_opposite_to_the_push():
    # pushed up (side +1), released at k = 4 (t_r = 1.0 s), then swings below the reference
    e = [0.0, 0.5, 1.0, 1.0, 0.75, -0.25, -0.5, -0.125]
    out = _metrics(_trace(e), release=4, side=1.0)
    # max over k >= 4 of -e: max(-0.75, 0.25, 0.5, 0.125) = 0.5 (k = 6)
    assert out["overshoot"][0] == 0.5
    # max over k >= 4 of |e|: 0.75 at the release itself
    assert out["peak_error_after_release"][0] == 0.75
    # the side is the Judging's: told the push was downwards, the same row's overshoot is max e = 0.75
    assert _metrics(_trace(e), release=4, side=-1.0)["overshoot"][0] == 0.75


def test_overshoot_side_comes_from_the_judging_not_from_the_rows_error_at_release():
    # the reference row (uncompensated): pushed up in the window [0.25, 1.0) s, released at t_r = 1.0
    reference = _trace([0.0, 1.0, 2.0, 1.0, 0.5, -0.5, -1.0, 0.0])
    side = overshoot_sides(reference, 4, [(0.25, 1.0)])
    np.testing.assert_array_equal(side, [1.0])  # mean of e over k = 1, 2, 3: 4 / 3 > 0
    # a twin-like row that nearly recovered: at t_r a small residual of the other sign, then its bump
    twin_like = [0.0, 0.25, 0.5, 0.25, -0.0625, -0.25, -0.125, 0.0]
    assert np.sign(twin_like[4]) == -1.0  # sign(e(t_r)) would have judged it as pushed down ...
    # ... and measured max(0, max e[4:]) = 0; judged on the scenario's side: max(-e[4:]) = 0.25 (k = 5)
    assert _metrics(_trace(twin_like), release=4, side=side)["overshoot"][0] == 0.25


def test_a_same_side_runaway_has_no_overshoot_but_its_peak_error_after_release():
    # pushed up and still running away upwards after t_r (k = 4): never below the reference
    e = [0.0, 0.25, 0.5, 0.5, 0.5, 0.75, 1.0, 1.5]
    out = _metrics(_trace(e), release=4, side=1.0)
    assert out["overshoot"][0] == 0.0  # max(0, max of -e[4:] = -0.5)
    assert out["peak_error_after_release"][0] == 1.5  # max |e[4:]|: the last sample


def test_classical_step_overshoot_without_a_release():
    # output 0 steps up 0 -> 1, output 1 steps down 0 -> -1 (y_d moves at k = 1)
    y_d = np.array([[0.0, 0.0]] + [[1.0, -1.0]] * 7)
    y = np.array([[0.0, 0.0], [0.5, -0.5], [1.0, -1.5], [1.25, -1.0],
                  [1.125, -1.0], [1.0, -1.0], [1.0, -1.0], [1.0, -1.0]])
    x_c = np.full((8, 2), 0.5)
    trace = _trace(y, y_d=y_d, x_c=x_c)
    side = overshoot_sides(trace, None, [])
    np.testing.assert_array_equal(side, [-1.0, 1.0])  # -sign(y_d(end) - y_d(0)) = -sign(1), -sign(-1)
    out = _metrics(trace, side=side)
    # up: max(0, max(y - 1)) = 0.25 at k = 3; down: max(0, max(-(y + 1))) = 0.5 at k = 2
    np.testing.assert_array_equal(out["overshoot"], [0.25, 0.5])
    # over the whole run: |e| = |y - y_d| peaks at k = 1 (0.5, 0.5), and at k = 2 for output 1 (0.5)
    np.testing.assert_array_equal(out["peak_error_after_release"], [0.5, 0.5])
    np.testing.assert_array_equal(out["xc_at_release"], [0.0, 0.0])  # no release: 0, whatever x_c


def test_a_zero_step_has_no_side_and_no_overshoot():
    trace = _trace([0.0, 0.5, -0.25, 0.0, 0.0, 0.0, 0.0, 0.0])  # y_d = 0 throughout
    side = overshoot_sides(trace, None, [])
    np.testing.assert_array_equal(side, [0.0])  # -sign(0 - 0)
    out = _metrics(trace, side=side)
    assert out["overshoot"][0] == 0.0  # max(0, max of 0 * e)
    assert out["peak_error_after_release"][0] == 0.5  # the excursion is scored here instead


# ---- overshoot_sides


def test_sides_are_the_mean_error_over_the_disturbance_windows_before_release():
    # the window [0.25, 1.5) s holds k = 1 .. 5; the release at k = 4 keeps k = 1, 2, 3
    e = np.array([[4.0, -4.0], [-1.0, 1.0], [-1.0, 0.5], [-1.0, 0.5],
                  [8.0, -8.0], [8.0, -8.0], [0.0, 0.0], [0.0, 0.0]])
    u = np.zeros((8, 2))
    u[0] = [9.0, -9.0]  # both actuators clamp at k = 0 (sat_u = 0): ignored, windows come first
    reference = _trace(e, u=u, sat_u=np.zeros((8, 2)))
    # output 0: mean(-1, -1, -1) = -1 (all k < 4: +1 / 4 > 0; the whole window: 13 / 5 > 0)
    # output 1: mean(1, 0.5, 0.5) = 2 / 3 > 0 (all k < 4: -2 / 4 < 0; the whole window: -14 / 5 < 0)
    np.testing.assert_array_equal(overshoot_sides(reference, 4, [(0.25, 1.5)]), [-1.0, 1.0])


def test_without_windows_the_sides_come_from_the_clamped_steps_before_release():
    e = np.array([[4.0, -1.0], [-1.0, 1.0], [-1.0, 2.0], [0.0, 0.0],
                  [0.0, -8.0], [8.0, -8.0], [0.0, 0.0], [0.0, 0.0]])
    u = np.zeros((8, 2))
    u[[1, 2, 5], 0] = 9.0  # joint 0 clamps at k = 1, 2 and, after the release, at k = 5
    reference = _trace(e, u=u, sat_u=np.zeros((8, 2)))
    # output 0: clamped before k = 4: mean(-1, -1) = -1 (all k < 4: 2 / 4 > 0; with k = 5: 6 / 3 > 0)
    # output 1 never clamps: all k < 4, mean(-1, 1, 2, 0) = 1 / 2 > 0 (k = 4, 5 would make it negative)
    np.testing.assert_array_equal(overshoot_sides(reference, 4, []), [-1.0, 1.0])


def test_the_side_of_an_output_that_is_not_a_joint_reads_any_actuators_clamps():
    # one output, two actuators: only actuator 1 clamps, at k = 2
    u = np.zeros((8, 2))
    u[2, 1] = -9.0
    reference = _trace([4.0, 4.0, -1.0, 4.0, 0.0, 0.0, 0.0, 0.0], u=u, sat_u=np.zeros((8, 2)))
    assert clamped_steps(reference)[:, 0].tolist() == [False, False, True, False, False, False, False, False]
    # mean over the clamped step k = 2: -1 (all k < 4: 11 / 4 > 0)
    np.testing.assert_array_equal(overshoot_sides(reference, 4, []), [-1.0])


def test_a_mean_error_of_exactly_zero_counts_as_plus_one():
    # no windows, no clamps: all k < 4, mean(1, -1, 0.5, -0.5) = 0 exactly; k = 4 .. 7 are after t_r
    reference = _trace([1.0, -1.0, 0.5, -0.5, -4.0, -4.0, -4.0, -4.0])
    np.testing.assert_array_equal(overshoot_sides(reference, 4, []), [1.0])


def test_without_a_release_the_side_is_minus_the_sign_of_the_step():
    y_d = np.zeros((8, 3))
    y_d[4:] = [2.0, -0.5, 0.0]  # steps up, down, none
    e = np.full((8, 3), -1.0)  # the error plays no part without a release
    np.testing.assert_array_equal(overshoot_sides(_trace(y_d + e, y_d=y_d), None, []), [-1.0, 1.0, 0.0])


# ---- settling_time and unwinding_time


def test_settling_time_settles_never_settles_or_never_leaves():
    t = np.arange(8) * H
    e = np.array([
        [1.0, 0.5, 0.25, 0.125, 0.0625, 0.0, 0.0, 0.0],  # outside (> 0.125) at k = 0, 1, 2
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25],  # outside at the last sample
        [0.125, -0.125, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],  # on the band's edge: inside
        [0.0, 0.0, 0.5, 0.0, 0.0, -0.25, 0.0, 0.0],  # leaves twice, last at k = 5
    ]).T
    band = np.full(4, 0.125)
    # from k = 0: inside for good from k = 3 (t = 0.75), never, from the start, from k = 6 (t = 1.5)
    np.testing.assert_array_equal(settling_time(t, e, band, 0), [0.75, np.nan, 0.0, 1.5])
    # from k = 2 (t = 0.5): t[3] - t[2] = 0.25, never, 0, t[6] - t[2] = 1.0
    np.testing.assert_array_equal(settling_time(t, e, band, 2), [0.25, np.nan, 0.0, 1.0])


def test_settling_time_is_counted_from_the_release_with_the_judgings_band():
    e = [1.0, 1.0, 1.0, 1.0, 0.5, 0.25, 0.0625, 0.0]  # t_r = 1.0 s (k = 4)
    # band 0.125: last outside at k = 5, inside from k = 6: 1.5 - 1.0 = 0.5
    assert _metrics(_trace(e), release=4, band=0.125)["settling_time"][0] == 0.5
    # band 0.25: last outside at k = 4, inside from k = 5: 1.25 - 1.0 = 0.25
    assert _metrics(_trace(e), release=4, band=0.25)["settling_time"][0] == 0.25
    # band 1/32: the last sample is inside but k = 6 is not: from k = 7, 1.75 - 1.0 = 0.75
    assert _metrics(_trace(e), release=4, band=1 / 32)["settling_time"][0] == 0.75
    # without a release, from t = 0: band 0.125 as above, inside from k = 6: 1.5
    assert _metrics(_trace(e), band=0.125)["settling_time"][0] == 1.5


def test_unwinding_time_is_the_settling_of_x_c_onto_the_twins_x_c():
    x_c = [0.0, 1.0, 2.0, 2.0, 1.5, 0.5, 0.25, 0.25]
    twin_x_c = [0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.25, 0.25]
    y = np.zeros(8)
    trace, twin = _trace(y, x_c=x_c), _trace(y, x_c=twin_x_c, label="unsaturated")
    # x_c - x_c_twin = [0, 0.5, 1, 1, 0.5, 0, 0, 0]: after k = 2, last outside 0.125 at k = 4,
    # inside from k = 5: 1.25 - 0.5 = 0.75
    assert _metrics(trace, twin, release=2, band=0.125)["unwinding_time"][0] == 0.75
    # band 0.5 (the same band as the error's): last outside at k = 3, inside from k = 4: 1.0 - 0.5 = 0.5
    assert _metrics(trace, twin, release=2, band=0.5)["unwinding_time"][0] == 0.5
    # the twin against itself never leaves; an x_c still off at the end never unwinds
    assert _metrics(twin, twin, release=2)["unwinding_time"][0] == 0.0
    stuck = _trace(y, x_c=[0.0, 1.0, 2.0, 2.0, 1.5, 0.5, 0.25, 1.0])
    assert np.isnan(_metrics(stuck, twin, release=2)["unwinding_time"][0])


# ---- the distance from the twin: J, tracking_deviation, l2_gain


def test_j_is_eq_12_the_squared_distance_of_x_c_from_the_twins():
    trace = _trace(np.zeros(8), x_c=[0.0, 1.0, 2.0, 2.0, 1.5, 0.5, 0.25, 0.25])
    twin = _trace(np.zeros(8), x_c=[0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.25, 0.25], label="unsaturated")
    # (x_c_twin - x_c)^2 = [0, 1/4, 1, 1, 1/4, 0, 0, 0]: sum 5/2, times h: 5/8
    assert _metrics(trace, twin)["J"][0] == 0.625
    assert _metrics(twin, twin)["J"][0] == 0.0  # Theorem 1 holds trivially


def test_tracking_deviation_and_l2_gain():
    y_twin = np.zeros(8)
    y = [0.0, 0.5, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0]
    # one output, two joints: d on joint 0 at k = 1, 2 and on joint 1 at k = 2, 3
    d = np.zeros((8, 2))
    d[[1, 2], 0] = 2.0
    d[[2, 3], 1] = 2.0
    trace = _trace(y, u=np.zeros((8, 2)), d=d)
    twin = _trace(y_twin, u=np.zeros((8, 2)), d=d, label="unsaturated")
    out = _metrics(trace, twin)
    # sqrt(4 x 0.5^2 x 0.25) = sqrt(1/4) = 0.5
    assert out["tracking_deviation"][0] == 0.5
    # ||d||_2 over both joints: sqrt(4 x 2^2 x 0.25) = 2, so 0.5 / 2
    assert out["l2_gain"][0] == 0.25


def test_l2_gain_is_nan_without_a_disturbance():
    trace = _trace([0.0, 0.5, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0])
    out = _metrics(trace, _trace(np.zeros(8), label="unsaturated"))
    assert out["tracking_deviation"][0] == 0.5  # as above: the deviation is still measured
    assert np.isnan(out["l2_gain"][0])


# ---- actuator metrics: peak_torque_rate, saturated_fraction


def test_peak_torque_rate_of_joint_outputs_is_per_joint():
    sat_u = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, -1.0], [1.0, -1.0],
                      [0.75, 1.0], [0.75, 1.0], [0.75, 1.0], [0.75, 1.0]])
    u = sat_u * 4.0  # the commands change 4 times faster: the applied forces are what counts
    out = _metrics(_trace(np.zeros((8, 2)), u=u, sat_u=sat_u))
    # joint 0: |diff| max 0.5 (k = 0->1, 1->2), / 0.25 = 2; joint 1: 2 (k = 3->4), / 0.25 = 8
    np.testing.assert_array_equal(out["peak_torque_rate"], [2.0, 8.0])


def test_peak_torque_rate_of_an_output_that_is_not_a_joint_is_the_max_over_actuators():
    sat_u = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, -1.0], [1.0, -1.0],
                      [0.75, 1.0], [0.75, 1.0], [0.75, 1.0], [0.75, 1.0]])
    # one output on two actuators: max(2, 8) as above
    out = _metrics(_trace(np.zeros(8), u=sat_u, sat_u=sat_u))
    np.testing.assert_array_equal(out["peak_torque_rate"], [8.0])
    # two outputs on three actuators: the same maximum repeated for both outputs
    three = np.hstack([sat_u, np.zeros((8, 1))])
    three[7, 2] = -0.5  # 0.5 / 0.25 = 2 < 8
    out = _metrics(_trace(np.zeros((8, 2)), u=three, sat_u=three))
    np.testing.assert_array_equal(out["peak_torque_rate"], [8.0, 8.0])
    # a single sample has no rate
    np.testing.assert_array_equal(_metrics(_trace([0.0], u=[[1.0, 2.0]]))["peak_torque_rate"], [0.0])


def test_saturated_fraction_per_joint_and_for_outputs_that_are_not_joints():
    sat_u = np.zeros((8, 2))
    u = np.zeros((8, 2))
    u[[1, 2], 0] = 4.0  # joint 0 clamps at k = 1, 2
    u[[2, 3, 4, 5], 1] = -4.0  # joint 1 at k = 2 .. 5
    out = _metrics(_trace(np.zeros((8, 2)), u=u, sat_u=sat_u))
    np.testing.assert_array_equal(out["saturated_fraction"], [0.25, 0.5])  # 2 / 8, 4 / 8
    # one output on both: any actuator, k = 1 .. 5: 5 / 8
    out = _metrics(_trace(np.zeros(8), u=u, sat_u=sat_u))
    np.testing.assert_array_equal(out["saturated_fraction"], [0.625])
    # a rounding-level difference is not a clamp: |u - sat u| = 2^-24 < 1e-9 x 1024
    u = np.full((8, 1), 1024.0)
    out = _metrics(_trace(np.zeros(8), u=u, sat_u=u - 2.0**-24))
    np.testing.assert_array_equal(out["saturated_fraction"], [0.0])


# ---- time_at_joint_limit


STOPS = np.array([[-1.0, 1.0], [-np.inf, np.inf], [0.5, 2.0]])
"""Three joints: a range [-1, 1], one without stops (continuous), a range [0.5, 2]."""
Q_STOPS = np.array([
    [0.0, 0.0, 1.0],
    [0.5, 1e6, 1.0],
    [1.0, 1e6, 2.0],  # on both edges of their ranges: inside (MuJoCo's limit acts from < 0 on)
    [1.25, -1e6, 2.25],  # joint 0 past its upper stop, joint 2 past its upper stop
    [1.5, -1e6, 1.0],
    [0.75, 0.0, 0.25],  # joint 2 below its lower stop
    [-1.0, 0.0, 0.25],
    [-1.25, 0.0, 1.0],  # joint 0 below its lower stop
])
"""(8, 3) q: joint 0 outside at k = 3, 4, 7, joint 2 at k = 3, 5, 6; joint 1 far out, never limited."""


def test_time_at_joint_limit_counts_the_samples_past_either_stop():
    out = _metrics(_trace(Q_STOPS, q=Q_STOPS), joint_range=STOPS)
    # 3 samples x 0.25 s, 0 (no stops however far it goes), 3 samples x 0.25 s
    np.testing.assert_array_equal(out["time_at_joint_limit"], [0.75, 0.0, 0.75])
    # one side at a time: upper stops only (lower at -inf): joint 0 k = 3, 4; joint 2 k = 3
    upper = STOPS.copy()
    upper[:, 0] = -np.inf
    np.testing.assert_array_equal(
        _metrics(_trace(Q_STOPS, q=Q_STOPS), joint_range=upper)["time_at_joint_limit"], [0.5, 0.0, 0.25])
    # lower stops only: joint 0 k = 7; joint 2 k = 5, 6
    lower = STOPS.copy()
    lower[:, 1] = np.inf
    np.testing.assert_array_equal(
        _metrics(_trace(Q_STOPS, q=Q_STOPS), joint_range=lower)["time_at_joint_limit"], [0.25, 0.0, 0.5])
    # no joint with a stop: 0 whatever q does
    np.testing.assert_array_equal(_metrics(_trace(Q_STOPS, q=Q_STOPS))["time_at_joint_limit"], [0.0] * 3)


def test_time_at_joint_limit_of_outputs_that_are_not_joints_is_the_largest_over_joints():
    # ranges that put the largest time on the middle joint (not the first, not the last, not the sum):
    # joint 0 in [-1.5, 1.25]: k = 4 -> 0.25 s; joint 1 in [-1e7, 1e5]: k = 1, 2 -> 0.5 s;
    # joint 2 in [0.125, 2]: k = 3 -> 0.25 s
    stops = np.array([[-1.5, 1.25], [-1e7, 1e5], [0.125, 2.0]])
    per_joint = _metrics(_trace(Q_STOPS, q=Q_STOPS), joint_range=stops)["time_at_joint_limit"]
    np.testing.assert_array_equal(per_joint, [0.25, 0.5, 0.25])
    one = _metrics(_trace(np.zeros(8), q=Q_STOPS), joint_range=stops)  # one output on three joints
    np.testing.assert_array_equal(one["time_at_joint_limit"], [0.5])
    # three outputs that are not the joints (a task-space output, m = nv): the largest for each
    task = _metrics(_trace(np.zeros((8, 3)), q=Q_STOPS, joints=False), joint_range=stops)
    np.testing.assert_array_equal(task["time_at_joint_limit"], [0.5, 0.5, 0.5])


def test_judging_refuses_a_joint_range_that_is_not_lower_upper_per_joint_and_keeps_a_copy():
    def judging(joint_range):
        return Judging(None, np.ones(1), np.ones(1), H, joint_range=joint_range)

    with pytest.raises(ValueError, match=r"joint_range must be \(nv, 2\): \(lower, upper\) per joint, "
                                         r"got shape \(2,\)"):
        judging([-1.0, 1.0])
    with pytest.raises(ValueError, match=r"lower < upper for every joint \(no NaN\), got \[\[1.0, 1.0\]\]"):
        judging([[1.0, 1.0]])
    with pytest.raises(ValueError, match=r"lower < upper for every joint \(no NaN\), got \[\[nan, 1.0\]\]"):
        judging([[np.nan, 1.0]])
    given = np.array([[-1.0, 1.0]])
    kept = judging(given)
    given[0, 1] = 0.0
    assert kept.joint_range.tolist() == [[-1.0, 1.0]] and not kept.joint_range.flags.writeable
    # a range per joint of the trace, or the trace and the judging disagree about the arm
    with pytest.raises(ValueError, match=r"judging.joint_range has 1 joints, the trace 3"):
        compute_metrics(_trace(Q_STOPS, q=Q_STOPS), _trace(Q_STOPS, q=Q_STOPS), kept)


def test_with_the_effort_limit_a_clamp_is_a_command_beyond_it_whatever_was_applied():
    """Drive dynamics make the applied force lag u: sat(u) below is 0.5 u throughout, which the
    rule u != sat(u) would count as clamped at every nonzero step."""
    u = np.zeros((8, 2))
    u[:, 0] = [0.0, 1.0, 2.0, 3.0, 2.0, 1.0, -2.5, -4.0]  # beyond 2 at k = 3, 6, 7
    u[:, 1] = [0.0, 0.5, 1.0, 1.0 + 2.0**-40, 1.0, 0.5, 0.0, 0.0]  # 2^-40 over 1: round-off, no clamp
    limit = np.array([2.0, 1.0])
    trace = _trace(np.zeros((8, 2)), u=u, sat_u=0.5 * u)
    np.testing.assert_array_equal(_metrics(trace, effort_limit=limit)["saturated_fraction"], [0.375, 0.0])
    np.testing.assert_array_equal(_metrics(trace)["saturated_fraction"], [0.875, 0.625])
    twin = _trace(np.zeros((8, 2)), u=u, sat_u=0.5 * u, label="unsaturated")  # its actuators have no limit
    np.testing.assert_array_equal(_metrics(twin, effort_limit=limit)["saturated_fraction"], [0.0, 0.0])


def test_under_scale_a_joint_scaled_within_its_own_limit_counts_as_saturated():
    """u = (4, 1) against limits (2, 2): clip cuts joint 0 alone (to 2; joint 1 keeps 1), scale
    divides both by r = 2 (to (2, 0.5)): joint 1 is cut though |1| < 2. k = 2, 3 of 8 carry it."""
    u = np.zeros((8, 2))
    u[[2, 3]] = [4.0, 1.0]
    u[5] = [1.0, -1.5]  # within both limits: neither policy cuts it
    limit = np.array([2.0, 2.0])
    trace = _trace(np.zeros((8, 2)), u=u, sat_u=np.clip(u, -limit, limit))
    clip = _metrics(trace, effort_limit=limit, saturation="clip")["saturated_fraction"]
    scale = _metrics(trace, effort_limit=limit, saturation="scale")["saturated_fraction"]
    np.testing.assert_array_equal(clip, [0.25, 0.0])
    np.testing.assert_array_equal(scale, [0.25, 0.25])
    # the twin is never saturated, whatever the policy
    twin = _trace(np.zeros((8, 2)), u=u, label="unsaturated")
    twin_fraction = _metrics(twin, effort_limit=limit, saturation="scale")["saturated_fraction"]
    np.testing.assert_array_equal(twin_fraction, [0.0, 0.0])


COMMAND = st.one_of(st.just(0.0), st.floats(0.01, 10.0), st.floats(-10.0, -0.01))
"""An actuator command [N m]: zero, or clearly not."""


@settings(max_examples=60, deadline=None)
@given(u=hnp.arrays(float, (6, 3), elements=COMMAND),
       limit=hnp.arrays(float, (3,), elements=st.floats(0.5, 5.0)))
def test_saturated_fraction_counts_the_steps_the_policy_changes(u, limit):
    """Under clip a step counts exactly when |u_i| > limit_i; under scale, for every nonzero joint
    of a vector with some |u_j| > limit_j (all of it shrinks); clip's steps are among scale's."""
    assume(np.all(np.abs(np.abs(u) / limit - 1.0) > 1e-6))  # clearly within or beyond: no round-off case
    trace = _trace(np.zeros((6, 3)), u=u)
    clip = clamped_steps(trace, limit, "clip")
    scale = clamped_steps(trace, limit, "scale")
    np.testing.assert_array_equal(clip, np.abs(u) > limit)
    beyond = (np.abs(u) > limit).any(axis=1, keepdims=True)
    np.testing.assert_array_equal(scale, beyond & (u != 0.0))
    assert not np.any(clip & ~scale)


# ---- the error and the integrator: iae, peak_abs_xc, error_at_release, xc_at_release


def test_error_at_release_is_e_at_the_release_sample_in_the_output_unit():
    """e = y - y_d = (0.5, 1, 0.75, -0.25, ...) - 0; released at k = 3 (t_r = 0.75 s): e_3 per
    output. Without a release: 0 (as xc_at_release); a row that ended before t_r: NaN."""
    y = np.array([[0.0, 0.5, 1.0, 0.75, -0.25, 0.0, 0.0, 0.0], [0.0, -0.5, -1.0, -2.0, 0.0, 0.0, 0.0, 0.0]]).T
    y_d = np.full((8, 2), 0.25)
    trace = _trace(y, y_d=y_d)
    np.testing.assert_array_equal(_metrics(trace, release=3)["error_at_release"], [0.5, -2.25])
    np.testing.assert_array_equal(_metrics(trace)["error_at_release"], [0.0, 0.0])
    short = _trace(y[:3], y_d=y_d[:3])  # diverged at k = 3, before the release
    assert np.isnan(_metrics(short, trace, release=5)["error_at_release"]).all()
    assert METRIC_UNITS["error_at_release"] == "{y}"
    assert metric_unit("error_at_release", "N", force="N", disturbance="N") == "N"


def test_iae_integrates_the_error_over_the_whole_run():
    # sum |e| = 0.5 + 0.5 + 1 + 0.25 + 0.25 = 2.5, times h: 0.625 (the release plays no part)
    y_d = np.ones(8)
    out = _metrics(_trace(1.0 + np.array([0.0, 0.5, -0.5, 1.0, -0.25, 0.25, 0.0, 0.0]), y_d=y_d), release=4)
    assert out["iae"][0] == 0.625


def test_peak_abs_xc_and_xc_at_release():
    trace = _trace(np.zeros(8), x_c=[0.0, 0.5, 1.5, -2.0, 0.75, 0.25, 0.0, 0.0])
    out = _metrics(trace, release=4)
    assert out["peak_abs_xc"][0] == 2.0  # |-2| at k = 3
    assert out["xc_at_release"][0] == 0.75  # x_c at k = 4
    assert _metrics(trace)["xc_at_release"][0] == 0.0  # no release


# ---- an empty row


def test_an_empty_row_has_every_metric_nan():
    empty = _trace(np.zeros((0, 2)), u=np.zeros((0, 3)))
    twin = _trace(np.ones((8, 2)), u=np.ones((8, 3)), label="unsaturated")
    out = _metrics(empty, twin, release=4)
    assert list(out) == list(METRICS)
    for name, value in out.items():
        assert value.shape == (2,), name
        assert np.isnan(value).all(), name


def test_every_metric_is_an_array_per_output():
    out = _metrics(_trace(np.zeros((8, 3))), release=4)
    assert list(out) == list(METRICS)
    assert all(value.shape == (3,) for value in out.values())


# ---- default_band, release_index_of


def test_default_band_is_two_percent_of_the_step_or_the_units_absolute_default():
    # 0.02 x 2^k is exact: 0.02 x 0.5 = 0.01, 0.02 x 2 = 0.04 (of |step|)
    band = default_band(np.array([0.5, 0.0, -2.0, 0.0]), ["m", "N", "rad", "rad"])
    np.testing.assert_array_equal(band, [0.01, 0.5, 0.04, 1e-3])
    # a scalar step is every output's
    np.testing.assert_array_equal(default_band(0.0, ["m", "rad", "N"]), [1e-3, 1e-3, 0.5])
    np.testing.assert_array_equal(default_band(0.25, ["m", "N"]), [0.005, 0.005])


def test_release_index_of_a_time_on_a_step_instant():
    # h = 0.3: t[3] = 3 x 0.3 = 0.8999999999999999, just below the 0.9 it names
    below = _trace(np.zeros(8), h=0.3)
    assert below.t[3] < 0.9
    assert release_index_of(below, 0.9) == 3
    # h = 0.1: t[3] = 0.30000000000000004, just above 0.3; and 0.1 + 0.2 lands on it exactly
    above = _trace(np.zeros(8), h=0.1)
    assert above.t[3] > 0.3
    assert release_index_of(above, 0.3) == 3
    assert release_index_of(above, 0.1 + 0.2) == 3
    # between samples: the next one; on t = 0: the first
    assert release_index_of(_trace(np.zeros(8)), 0.3) == 2  # t = 0.5
    assert release_index_of(_trace(np.zeros(8)), 0.0) == 0


def test_release_index_of_past_the_end_none_or_empty():
    trace = _trace(np.zeros(8))
    assert release_index_of(trace, 5.0) == 7  # the last sample
    assert release_index_of(trace, None) is None
    assert release_index_of(_trace(np.zeros(0)), 0.5) is None


@pytest.mark.parametrize("release", [None, 4])
def test_the_twin_judged_against_itself_is_perfect(release):
    y = [0.0, 0.5, 1.0, 1.0, 0.75, -0.25, -0.5, -0.125]
    twin = _trace(y, x_c=[0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.25, 0.25], d=np.ones(8), label="unsaturated")
    out = _metrics(twin, twin, release=release)
    assert (out["J"][0], out["tracking_deviation"][0], out["l2_gain"][0], out["unwinding_time"][0]) == (
        0.0, 0.0, 0.0, 0.0)


def test_an_output_that_is_not_a_joint_reads_every_actuator_even_when_m_equals_nv():
    """A task-space output of a 6-joint arm has 6 outputs: output j is not joint j. Here 2 outputs
    on 2 joints, only joint 1 clamps (steps 2 and 3 of 8) and changes by 4 per step of 0.25 s."""
    u = np.zeros((8, 2))
    u[2:4, 1] = 4.0
    sat = np.zeros((8, 2))
    sat[:, 1] = [0, 0, 1, 1, 0, 0, 0, 0]
    trace = _trace(np.zeros((8, 2)), u=u, sat_u=sat, joints=False)
    got = _metrics(trace)
    assert got["saturated_fraction"].tolist() == [0.25, 0.25]  # any actuator, for both outputs
    assert got["peak_torque_rate"].tolist() == [4.0, 4.0]  # |1 - 0| / 0.25, the max over actuators
    as_joints = _metrics(_trace(np.zeros((8, 2)), u=u, sat_u=sat, joints=True))
    assert as_joints["saturated_fraction"].tolist() == [0.0, 0.25]
    assert as_joints["peak_torque_rate"].tolist() == [0.0, 4.0]


def test_a_twin_with_no_sample_leaves_the_comparisons_undefined():
    row = _trace(np.full(8, 0.5), x_c=np.full(8, 0.25), d=np.ones(8))
    empty = _trace(np.zeros((0, 1)))
    got = _metrics(row, empty)
    for name in ("J", "tracking_deviation", "l2_gain", "unwinding_time"):
        assert np.isnan(got[name]).all(), name
    assert got["iae"].tolist() == [1.0]  # the row's own metrics still count: 8 x 0.5 x 0.25


def test_every_metric_has_a_unit_made_from_the_outputs_and_the_forces():
    assert set(METRIC_UNITS) == set(METRICS)
    units = {metric: metric_unit(metric, "rad", force="N m", disturbance="N m") for metric in METRICS}
    assert units["overshoot"] == "rad" and units["iae"] == "rad s" and units["J"] == "rad^2 s^3"
    assert units["l2_gain"] == "rad/(N m)" and units["peak_torque_rate"] == "N m/s"
    assert units["settling_time"] == "s" and units["saturated_fraction"] == ""
    assert metric_unit("peak_torque_rate", "N", force="N or N m", disturbance="N") == "N/s or N m/s"
    assert metric_unit("l2_gain", "m", force="N", disturbance="N or N m") == "m/(N or N m)"


@pytest.mark.parametrize("policy", ["clip", "scale"])
def test_on_a_real_arm_the_saturated_fraction_is_the_steps_the_applied_force_differs_from_u(policy):
    """Real MuJoCo: a Panda pushed with 120 N (joint 6 beyond its limit). Without drive dynamics
    the applied force is exactly sat(u) of the policy, so the metric (computed from u and the
    limits) counts exactly the steps in which MuJoCo applied something else than u; under
    scale, joints within their own limits are counted too."""
    from dawr_mj.builders.experiment import build
    from dawr_mj.runners.run import run_experiment
    from dawr_mj.spec.loading import load_scenario
    from tests.conftest import SCENARIOS

    sets = ["duration=1.5", "disturbances.0.start=0.3", "disturbances.0.end=1.2", "compensators=[none]",
            f"plant.saturation.policy={policy}"]
    outcome = run_experiment(build(load_scenario(SCENARIOS / "panda_push.yaml", sets)))
    trace = outcome.result.traces["none"]
    applied_differs = np.abs(trace.u - trace.sat_u) > 1e-9 * np.maximum(1.0, np.abs(trace.u))
    fraction = outcome.metrics["none"]["saturated_fraction"]
    np.testing.assert_array_equal(fraction, applied_differs.mean(axis=0))
    within = np.abs(trace.u) <= outcome.experiment.plant.effort_limit
    assert fraction[5] > 0.3  # joint 6 is held at its limit through the push
    # clip never cuts a joint within its limit; scale does (the push's whole torque vector shrinks)
    assert np.any(applied_differs & within) == (policy == "scale")


def test_the_definitions_are_every_metric_in_order_each_with_its_unit():
    from dawr_mj.analysis.metrics import DEFINITIONS

    assert tuple(DEFINITIONS) == METRICS
    assert METRIC_UNITS == {metric: definition.unit for metric, definition in DEFINITIONS.items()}
    assert all(definition.text and not definition.text.endswith(".") for definition in DEFINITIONS.values())
