"""Direction-preserving saturation, `plant.saturation.policy: scale` (dawr_mj.control.saturation).

First the function alone (hypothesis over commands and limits), then the actuation objects, then
the real loop (MuJoCo plant, Pinocchio controller): a scalar scale is a clip, the batched loop
equals the plain oracle, Theorem 1 still holds with DAW, the pushed Panda behaves differently, and
a bad policy is one clear error. Runs are cut short with overrides.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate
from dawr_mj.control.actuation import ActuatorDynamics, DirectActuation
from dawr_mj.control.saturation import saturate
from dawr_mj.spec.loading import load_scenario
from tests.conftest import SCENARIOS, run_cli, shipped_outcome
from tests.oracle_loop import simulate_oracle

FIELDS = ("q", "qd", "y", "dy", "y_d", "x_c", "x_aw", "u", "sat_u", "f_wall", "d")
SCALE = "plant.saturation.policy=scale"
PUSH = ["duration=1.5", "disturbances.0.start=0.3", "disturbances.0.end=1.2"]  # panda_push, short

commands = st.floats(-1.0e4, 1.0e4, allow_nan=False)
limits = st.floats(1.0e-2, 1.0e3, allow_nan=False)


def _experiment(name, *overrides):
    return build(load_scenario(SCENARIOS / f"{name}.yaml", list(overrides)))


def _rows(result):
    return [*result.traces.values(), result.twin]


def _assert_same_traces(a_result, b_result):
    for a, b in zip(_rows(a_result), _rows(b_result), strict=True):
        assert a.label == b.label and a.status == b.status == "ok"
        for field in FIELDS:
            x, y = getattr(a, field), getattr(b, field)
            assert np.array_equal(x, y), (a.label, field, float(np.max(np.abs(x - y))))


def _assert_scaled(trace, limit):
    """Every step of a saturated row: sat(u) is u scaled into the limits, bit for bit, and at least
    one step cuts back several joints at once (what a clip would not do)."""
    assert np.array_equal(trace.sat_u, saturate("scale", trace.u, limit))
    cut = np.abs(trace.u - trace.sat_u) > 1e-9 * limit
    assert cut.sum(axis=1).max() >= 2, "no step scaled more than one joint"


# ---- the function alone -----------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 8).flatmap(lambda n: st.tuples(st.lists(commands, min_size=n, max_size=n),
                                                     st.lists(limits, min_size=n, max_size=n))))
def test_scale_keeps_the_direction_and_puts_the_binding_joint_on_its_limit(case):
    u, limit = (np.array(v) for v in case)
    out = saturate("scale", u, limit)
    ratio = np.abs(u) / limit
    assert np.all(np.abs(out) <= limit)  # within every limit, exactly
    if ratio.max() <= 1.0:
        assert np.array_equal(out, u)  # nothing to cut back
        return
    s = 1.0 / ratio.max()  # the smallest factor that brings every joint within its limit
    # out = s u: one direction (to a rounding: relative, or among subnormals one ulp of 5e-324 each)
    tiny = np.finfo(float).smallest_subnormal
    np.testing.assert_allclose(out, s * u, rtol=4e-16 * u.size, atol=u.size * tiny)
    assert np.all(out * u >= 0.0)  # no joint changes side (a subnormal may round to zero)
    at_limit = np.abs(out) == limit
    binding = ratio == ratio.max()
    assert np.all(at_limit[binding])  # the joint(s) that set s are exactly on their limit
    near = ratio >= ratio.max() * (1.0 - 4e-16)  # the joints that set s, to a rounding
    assert np.all(near[at_limit])  # and only those reach their limit
    if near.sum() == 1:  # no tie: exactly one joint at its limit, the others strictly inside
        assert at_limit.sum() == 1


@settings(max_examples=200, deadline=None)
@given(commands, limits)
def test_with_one_joint_scale_is_clip_to_the_bit(u, limit):
    assert saturate("scale", [u], [limit]).tolist() == saturate("clip", [u], [limit]).tolist()
    assert saturate("clip", [u], [limit])[0] == min(max(u, -limit), limit)


def test_rows_are_scaled_each_by_its_own_factor():
    u = np.array([[30.0, -5.0], [1.0, 1.0], [-10.0, 40.0]])
    out = saturate("scale", u, np.array([10.0, 20.0]))
    np.testing.assert_array_equal(out, [[10.0, -5.0 / 3.0], [1.0, 1.0], [-5.0, 20.0]])


# ---- the actuation objects --------------------------------------------------------------------


def test_direct_actuation_scales_the_saturated_rows_only():
    actuation = DirectActuation(np.array([10.0, 20.0]), saturation="scale")
    actuation.reset(3, 2, 2)  # two saturated rows, one twin row
    u = np.array([[30.0, -5.0], [1.0, 1.0], [30.0, -5.0]])
    np.testing.assert_array_equal(actuation.command(0, u), [[10.0, -5.0 / 3.0], [1.0, 1.0], [30.0, -5.0]])
    clip = DirectActuation(np.array([10.0, 20.0]))
    clip.reset(3, 2, 2)
    assert clip.command(0, u) is u  # clip: MuJoCo's ctrlrange does it, u goes unchanged
    with pytest.raises(ValueError, match="scale saturation needs the effort limits"):
        DirectActuation(saturation="scale")
    with pytest.raises(ValueError, match="saturation must be one of clip, scale, got 'squash'"):
        DirectActuation(np.array([1.0]), saturation="squash")


@pytest.mark.parametrize("compensator_input", ["clamp", "applied"])
def test_the_drives_scale_their_reference_before_the_lag(compensator_input):
    """The scaling acts on the command, before the drive: a drive that is never rate-limited
    delivers the scaled vector, and `clamp` feeds the laws u - scaled(u)."""
    limit = np.array([10.0, 20.0])
    drive = ActuatorDynamics(limit, 1e-3, rate_limit=1e12, saturation="scale",
                             compensator_input=compensator_input)
    drive.reset(2, 2, 1)
    u = np.array([[30.0, -5.0], [30.0, -5.0]])
    tau = drive.command(0, u).copy()
    np.testing.assert_array_equal(tau, [[10.0, -5.0 / 3.0], [30.0, -5.0]])
    seen = np.zeros((1, 2))
    drive.saturation_seen(u[:1], np.array([[7.0, 7.0]]), seen)
    expected = [[10.0, -5.0 / 3.0]] if compensator_input == "clamp" else [[7.0, 7.0]]
    np.testing.assert_array_equal(seen, expected)


# ---- in the loop ------------------------------------------------------------------------------


def test_drives_that_never_rate_limit_deliver_the_scaled_vector_as_the_plain_actuators_do():
    """Scaling before the drive is consistent: with a rate limit that never binds and no lag, the
    drives give the same numbers as the plain actuators, to the bit, laws' inputs included."""
    plain = simulate(_experiment("panda_push", *PUSH, SCALE))
    drives = simulate(_experiment("panda_push", *PUSH, SCALE, "actuation.rate_limit=1.0e12"))
    _assert_same_traces(drives, plain)
    assert np.any(plain.traces["daw"].u != plain.traces["daw"].sat_u)


def test_one_joint_clip_and_scale_give_identical_traces():
    """The slider has one joint: a scalar scale is a clip, every law's trace is the same to the bit."""
    laws = "compensators=[none, daw, conditional, backcalc, clamp]"
    clip = simulate(_experiment("paper_position", "duration=5.0", laws))
    scale = simulate(_experiment("paper_position", "duration=5.0", laws, SCALE))
    assert np.any(clip.traces["none"].u != clip.traces["none"].sat_u)  # it does saturate
    _assert_same_traces(scale, clip)


ORACLE_CASES = {
    "7-DOF arm, end-effector push": ("panda_push", [*PUSH, "compensators=[none, daw, conditional]"]),
    "drives: lag and rate limit, laws fed u - scaled(u)": ("panda_push", [*PUSH,
        "actuation.bandwidth_hz=[30.0, 30.0, 30.0, 30.0, 50.0, 50.0, 50.0]", "actuation.rate_limit=1000.0"]),
    "drives, laws fed the applied force, period 4 h": ("panda_push", [*PUSH, "controller.period=0.004",
        "actuation.bandwidth_hz=40.0", "actuation.compensator_input=applied"]),
}


@pytest.mark.parametrize("case", list(ORACLE_CASES))
def test_the_batched_loop_equals_the_oracle_with_scale(case):
    name, overrides = ORACLE_CASES[case]
    exp = _experiment(name, *overrides, SCALE)
    batched = simulate(exp)
    _assert_same_traces(batched, simulate_oracle(exp))
    limit = exp.plant.effort_limit
    if not exp.scenario.actuation.has_dynamics:  # MuJoCo applied the scaled vector itself
        _assert_scaled(batched.traces["none"], limit)
    for trace in batched.traces.values():
        assert np.all(np.abs(trace.sat_u) <= limit)


def test_theorem_1_holds_with_scale_and_daw():
    """panda_step (d = 0, model = plant, M(q) varying): DAW needs only u - sat(u), so with the
    vector scaled x_c still equals the twin's to round-off (Theorem 1)."""
    exp = _experiment("panda_step", "duration=1.0", SCALE)
    result = simulate(exp)
    daw, none, twin = result.traces["daw"], result.traces["none"], result.twin
    _assert_scaled(daw, exp.plant.effort_limit)
    assert np.abs(none.x_c - twin.x_c).max() > 1e-3  # without DAW the states part
    assert np.abs(daw.x_c - twin.x_c).max() < 1e-12
    np.testing.assert_allclose(daw.x_aw[:, 0], twin.q - daw.q, atol=1e-12)  # x_aw = psi_bar - psi


@pytest.mark.slow
def test_on_the_pushed_panda_scale_drags_every_joint_and_daw_still_holds_the_pose():
    """panda_push_scale against panda_push cut to the same 5 s (clip's metrics are those of the full
    7 s run): the twin is the same to the bit; without compensation the scaled arm runs away."""
    scale = shipped_outcome("panda_push_scale")
    clip = build(load_scenario(SCENARIOS / "panda_push.yaml", ["duration=5.0"]))
    from dawr_mj.runners.run import run_experiment

    clip = run_experiment(clip)
    for field in FIELDS:
        assert np.array_equal(getattr(scale.result.twin, field), getattr(clip.result.twin, field)), field
    limit = scale.experiment.plant.effort_limit
    _assert_scaled(scale.result.traces["none"], limit)
    clip_none, scale_none = clip.metrics["none"], scale.metrics["none"]
    clip_daw, scale_daw = clip.metrics["daw"], scale.metrics["daw"]
    # clip: joint 6 alone winds up and swings 1.94 rad past; the others stay within 0.35 rad
    assert round(float(clip_none["overshoot"][5]), 2) == 1.94
    assert clip_none["peak_error_after_release"].max() < 2.0
    # scale: joints 2 and 4, which hold the arm up, are dragged away too (2.49 and 2.02 rad)
    assert np.all(scale_none["peak_error_after_release"][[1, 3]] > 1.0)
    assert np.all(scale_none["saturated_fraction"] > clip_none["saturated_fraction"])
    # DAW holds the pose under either policy; with scale its worst post-release error is smaller
    assert scale_daw["overshoot"].max() < 0.1 and clip_daw["overshoot"].max() < 0.1
    assert scale_daw["peak_error_after_release"].max() < 0.5 * clip_daw["peak_error_after_release"].max()
    assert not np.array_equal(scale_daw["overshoot"], clip_daw["overshoot"])


@pytest.mark.slow
@pytest.mark.parametrize("how", ["file", "--set"])
def test_an_unknown_policy_is_one_clear_error_and_runs_nothing(how, write_scenario, tmp_path):
    out = tmp_path / "out"
    if how == "file":
        text = (SCENARIOS / "panda_push_scale.yaml").read_text().replace("policy: scale", "policy: squash")
        path = tmp_path / "bad.yaml"
        path.write_text(text)
        result = run_cli("run", str(path), "--out", str(out), "--no-rerun")
    else:
        path = SCENARIOS / "panda_push.yaml"
        result = run_cli("run", str(path), "--set", "plant.saturation.policy=squash", "--out", str(out),
                         "--no-rerun")
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        f"error: {path}: field 'plant.saturation.policy': got 'squash'; input should be 'clip' or 'scale'"
    ]
    assert "Traceback" not in result.stderr
    assert not out.exists()
