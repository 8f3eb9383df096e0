"""Model-recovery anti-windup (`mraw`): one step by hand, the model-recovery property on a
saturating 7-DOF step, its relation to DAW, the loop against the oracle, and its parameters'
refusals through the real CLI."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from dawr_mj.builders.experiment import build
from dawr_mj.builders.laws import make_compensator
from dawr_mj.builders.rows import simulate
from dawr_mj.compensators import COMPENSATORS, LoopFacts, ModelRecoveryAntiWindup, StepSignals
from dawr_mj.compensators.registry import compensator_class
from dawr_mj.control.gains import PidGains
from dawr_mj.spec.loading import load_scenario
from tests.conftest import SCENARIOS, run_cli
from tests.oracle_loop import simulate_oracle
from tests.sim.test_loop import _assert_equal

# powers of two keep every expected number exact
GAINS = PidGains(kp=[1.0], kd=[8.0], ki=[2.0])
PUSH_SHORT = ["duration=1.5", "disturbances.0.start=0.3", "disturbances.0.end=1.2"]


def _step_experiment(compensators: str, duration: float = 2.0):
    """panda_step: every joint stepped at once, d = 0, model = plant, joints 2, 4, 5, 6 saturate."""
    return build(load_scenario(SCENARIOS / "panda_step.yaml", [f"duration={duration}",
                                                               f"compensators={compensators}"]))


def test_one_step_by_hand():
    """omega = 2, zeta = 0.5: k1 = 4, k2 = 2; x_aw = (p, w) = (0.5, -1), e = 0.25, x_c = 1,
    excess_accel = 3, h = 0.25.
    correction: (k1 - kp) p + (k2 - kd) w = 3 * 0.5 + (-6) * (-1) = 7.5
    x_c+ = 1 + 0.25 (0.25 + 0.5) = 1.1875
    w+ = -1 + 0.25 (-4 * 0.5 - 2 * (-1) + 3) = -0.25,   p+ = 0.5 + 0.25 * (-0.25) = 0.4375"""
    law = ModelRecoveryAntiWindup(GAINS, 1, natural_frequency=2.0, damping=0.5)
    assert law.k1.tolist() == [4.0] and law.k2.tolist() == [2.0]
    law.x_aw[0, :, 0] = [0.5, -1.0]
    a_y = np.array([[1.0]])
    law.correct_accel(a_y)
    assert a_y.tolist() == [[8.5]]
    one = np.array([[1.0]])
    signals = StepSignals(e=0.25 * one, de=0 * one, x_c=one, excess_accel=3 * one, u=0 * one,
                          sat_u=0 * one, h=0.25)
    assert law.advance(signals).tolist() == [[1.1875]]
    assert law.x_aw[0, :, 0].tolist() == [0.4375, -0.25]


def test_defaults_are_the_controllers_frequency_critically_damped():
    law = ModelRecoveryAntiWindup(PidGains(kp=[4.0, 9.0], kd=[1.0, 1.0], ki=[0.5, 0.5]), 2)
    assert law.natural_frequency.tolist() == [2.0, 3.0] and law.damping.tolist() == [1.0, 1.0]
    assert law.k1.tolist() == [4.0, 9.0] and law.k2.tolist() == [4.0, 6.0]


def test_the_registry_and_the_factory_find_it():
    """The oracle builds its laws with `make_compensator`, which resolves names through the
    registry: the new law reaches it with its scenario parameters."""
    assert compensator_class("mraw") is COMPENSATORS["mraw"] is ModelRecoveryAntiWindup
    exp = _step_experiment("[none, {name: mraw, natural_frequency: 12.0, damping: 0.8}]", 0.1)
    law = make_compensator(exp, "mraw", 1)
    assert isinstance(law, ModelRecoveryAntiWindup)
    assert law.natural_frequency.tolist() == [12.0] * 7 and law.damping.tolist() == [0.8] * 7


@settings(max_examples=200, deadline=None)
@given(omega=st.floats(1.0, 3000.0), zeta=st.floats(0.01, 3.0), h=st.sampled_from([1e-4, 1e-3, 4e-3]))
def test_refused_exactly_when_the_discrete_copy_diverges(omega, zeta, h):
    """Jury's test of the discrete copy (module docstring): h k2 < 2 and 2 h k2 + h^2 k1 < 4,
    against the spectral radius of its matrix on (w, p) (points within 1e-6 of the unit circle
    are left out: there round-off decides)."""
    k1, k2 = omega**2, 2 * zeta * omega
    matrix = np.array([[1 - h * k2, -h * k1], [h * (1 - h * k2), 1 - h * h * k1]])
    radius = float(np.max(np.abs(np.linalg.eigvals(matrix))))
    assume(abs(radius - 1.0) > 1e-6)
    facts = LoopFacts(GAINS, np.array([1.0]), np.array([[1.0]]), h)
    make = lambda: ModelRecoveryAntiWindup.from_params(  # noqa: E731
        facts, 1, natural_frequency=np.array([omega]), damping=np.array([zeta]))
    if radius > 1.0:
        with pytest.raises(ValueError, match=f"too fast for the control period h = {h:g} s"):
            make()
    else:
        assert make().k1.tolist() == [k1]


@settings(max_examples=6, deadline=None)
@given(omega=st.floats(10.0, 40.0), zeta=st.floats(0.7, 1.5))
def test_it_recovers_the_unsaturated_response_once_the_actuators_leave_saturation(omega, zeta):
    """d = 0 and model = plant (panda_step): y - q_aw (= y + x_aw,pos) is the twin's output at
    every step to round-off, while saturated too; once nothing is withheld, y - y_twin follows
    the stabiliser's own discrete linear recursion exactly, and so decays to zero."""
    exp = _step_experiment(f"[{{name: mraw, natural_frequency: {omega!r}, damping: {zeta!r}}}]")
    result = simulate(exp)
    run, twin = result.traces["mraw"], result.twin
    assert run.status == "ok"
    p, w = run.x_aw[:, 0], run.x_aw[:, 1]
    assert np.max(np.abs(run.y + p - twin.y)) < 1e-12
    withheld = np.nonzero(np.any(run.u != run.sat_u, axis=1))[0]
    assert withheld.size > 0, "the step must saturate"
    last = withheld[-1] + 1  # x_aw at `last` is the first state not driven by the excess
    assert run.t[last] < 0.5
    h, k1, k2 = exp.control_period, omega**2, 2 * zeta * omega
    deviation = np.abs(run.y - twin.y)
    pk, wk = p[last].copy(), w[last].copy()
    for k in range(last, run.t.size):  # the copy with no input: w first, then p
        assert np.allclose(deviation[k], np.abs(pk), rtol=0, atol=1e-12)
        wk = wk + h * (-k1 * pk - k2 * wk)
        pk = pk + h * wk
    assert np.max(deviation[last]) > 1e-3  # the saturated run had left the twin
    released = float(np.max(np.hypot(p[last], w[last] / omega)))  # the copy's state, in rad
    slowest = omega * (zeta - math.sqrt(zeta**2 - 1)) if zeta > 1 else zeta * omega  # [1/s]
    after = run.t[-1] - run.t[last]  # 1.5 s and more
    # the envelope of a second-order decay: e^(-slowest t), times (1 + omega t) near zeta = 1
    envelope = 10 * released * (1 + omega * after) * math.exp(-slowest * after)
    assert np.max(deviation[-1]) <= envelope + 1e-15  # + round-off, where both are nothing
    # measured on the corners of the range: 1e-3 of the deviation at release at worst (10 rad/s, 1.5)
    assert np.max(deviation[-1]) < 2e-3 * np.max(deviation[last])


def test_the_controllers_own_pd_gains_make_it_daw():
    """k1 = kp and k2 = kd: the command correction vanishes and the state equation is eq. (18),
    so mraw and daw run the same trajectories, with the push (d != 0) too."""
    exp = build(load_scenario(SCENARIOS / "panda_push.yaml", [*PUSH_SHORT, "compensators=[daw]"]))
    kp, kd = exp.gains.kp, exp.gains.kd
    omega, zeta = np.sqrt(kp), kd / (2 * np.sqrt(kp))
    matched = build(load_scenario(SCENARIOS / "panda_push.yaml", [*PUSH_SHORT,
        f"compensators=[{{name: mraw, natural_frequency: {omega.tolist()}, damping: {zeta.tolist()}}}]"]))
    daw, mraw = simulate(exp).traces["daw"], simulate(matched).traces["mraw"]
    for field in ("y", "u", "x_c", "x_aw"):
        assert np.max(np.abs(getattr(daw, field) - getattr(mraw, field))) < 1e-9, field
    default = simulate(build(load_scenario(SCENARIOS / "panda_push.yaml",
                                           [*PUSH_SHORT, "compensators=[mraw]"])))
    assert np.max(np.abs(default.traces["mraw"].u - daw.u)) > 1e-3  # k2 = 2 sqrt(kp) != kd


@pytest.mark.parametrize("name, overrides", [
    ("panda_push", [*PUSH_SHORT, "compensators=[none, daw, mraw]"]),
    ("paper_position", ["duration=4.5", "controller.period=0.004",
                        "compensators=[none, {name: mraw, natural_frequency: 8.0, damping: 0.7}]"]),
], ids=["7-DOF arm, end-effector push", "slider, control period 4 h"])
def test_the_batched_loop_equals_the_oracle_bit_for_bit(name, overrides):
    exp = build(load_scenario(SCENARIOS / f"{name}.yaml", overrides))
    batched = simulate(exp)
    assert np.max(np.abs(batched.traces["mraw"].x_aw)) > 0  # the law acted
    _assert_equal(batched, simulate_oracle(exp))


@pytest.mark.slow
@pytest.mark.parametrize("entry, field, said", [
    ("{name: mraw, natural_frequency: -1.0}", "compensators.1.natural_frequency", "greater than 0"),
    ("{name: mraw, damping: 0.0}", "compensators.1.damping", "greater than 0"),
    ("{name: mraw, damping: [1.0, 2.0]}", "compensators.1.damping", "a list of 7 (one per joint)"),
    ("{name: mraw, natural_frequency: .inf}", "compensators.1.natural_frequency", "finite"),
    ("{name: mraw, stiffness: 2.0}", "compensators.1.stiffness", "allowed: damping, name, natural_frequency"),
    ("{name: mraw, natural_frequency: 2000.0}", "compensators.1", "too fast for the control period"),
])
def test_bad_parameters_are_one_line_and_exit_2_before_anything_runs(tmp_path, entry, field, said):
    out = tmp_path / "run"
    proc = run_cli("run", str(SCENARIOS / "panda_push.yaml"), "--set", f"compensators=[none, {entry}]",
                   "--out", str(out))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert "panda_push.yaml" in lines[0] and f"field '{field}'" in lines[0] and said in lines[0]
    assert not out.exists()


@settings(max_examples=40, deadline=None)
@given(values=st.lists(st.floats(-5.0, 5.0), min_size=8, max_size=8), h=st.floats(1e-4, 1e-2),
       omega=st.floats(0.5, 30.0), zeta=st.floats(0.2, 2.0))
def test_advancing_in_place_equals_the_allocating_form_bit_for_bit(values, h, omega, zeta):
    """The loop calls `advance_in_place` on its own x_c buffer: mraw's own (no array per control
    step, not the generic copy of `advance`) gives the same x_c and x_aw, to the bit, over steps."""
    assert "advance_in_place" in ModelRecoveryAntiWindup.__dict__
    gains = PidGains(kp=[1.0, 4.0], kd=[8.0, 2.0], ki=[2.0, 0.5])
    allocating = ModelRecoveryAntiWindup(gains, 2, natural_frequency=omega, damping=zeta)
    in_place = ModelRecoveryAntiWindup(gains, 2, natural_frequency=omega, damping=zeta)
    rows = np.array(values).reshape(2, 2, 2)

    def signals():
        zero = np.zeros((2, 2))
        return StepSignals(e=rows[0].copy(), de=zero, x_c=rows[1].copy(), excess_accel=rows[0][::-1].copy(),
                           u=zero, sat_u=zero, h=h)

    s, t = signals(), signals()
    buffer = t.x_c
    for _ in range(4):  # x_aw evolves: it must stay equal too
        s.x_c[:] = allocating.advance(s)
        in_place.advance_in_place(t)
        assert t.x_c is buffer  # written over the loop's buffer, not rebound
        np.testing.assert_array_equal(t.x_c, s.x_c)
        np.testing.assert_array_equal(in_place.x_aw, allocating.x_aw)
