"""The drives between u and the joint (dawr_mj.control.actuation, the scenario's `actuation:` section).

First the model alone on hand-made commands (exact numbers), then in the real loop (MuJoCo plant,
Pinocchio controller) on the paper's slider (100 N limit) and the pushed Panda. Runs are cut
short with overrides.
"""

import json
import math

import numpy as np
import pytest

from dawr_mj.analysis.metrics import clamped_steps
from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate
from dawr_mj.compensators import COMPENSATORS, StepSignals
from dawr_mj.control.actuation import Actuation, ActuatorDynamics, DirectActuation
from dawr_mj.conventions import TWIN
from dawr_mj.errors import ScenarioError
from dawr_mj.runners.run import run_experiment
from dawr_mj.spec.loading import load_scenario, validate_scenario
from tests.conftest import SCENARIOS, shipped_document

SHORT = {
    "paper_position": ["duration=5.0"],  # the push on [1, 4) s and a second after its release
    "panda_push": ["duration=1.5", "disturbances.0.start=0.3", "disturbances.0.end=1.2"],
}
FIELDS = ("q", "qd", "y", "dy", "x_c", "x_aw", "u", "sat_u", "d")
LAG = "actuation.bandwidth_hz=30.0"


def _experiment(name: str, *overrides: str, short: bool = True):
    return build(load_scenario(SCENARIOS / f"{name}.yaml", [*(SHORT[name] if short else []), *overrides]))


def _rows(result):
    return [*result.traces.values(), result.twin]


def _rates(trace, h):
    """max over k of |sat(u)_k+1 - sat(u)_k| / h, per joint."""
    return np.max(np.abs(np.diff(trace.sat_u, axis=0)), axis=0) / h


def _drive(**kw):
    """Two rows, one saturated and one twin, of one joint limited to 100 N, h = 1 ms."""
    drive = ActuatorDynamics(np.array([100.0]), 1e-3, **kw)
    drive.reset(2, 1, 1)
    return drive


def _response(drive, commands):
    """tau after each command of `commands` (n,), applied to both rows: (n, 2)."""
    return np.array([drive.command(k, np.full((2, 1), c))[:, 0].copy() for k, c in enumerate(commands)])


# ---- the model alone --------------------------------------------------------------------------


def test_the_lag_is_the_exact_step_of_a_first_order_lag_under_a_held_command():
    tau_c = 0.01  # [s]: ten steps of 1 ms
    drive = _drive(bandwidth_hz=1.0 / (2.0 * math.pi * tau_c))
    got = _response(drive, [0.0] * 5 + [50.0] * 40)
    assert np.all(got[:5] == 0.0)  # at rest holding the first command (tau_-1 = target_0)
    n = np.arange(1, 41)
    expected = 50.0 * (1.0 - np.exp(-n * 1e-3 / tau_c))
    for row in range(2):  # 50 N is within the limit: the twin and the saturated row alike
        np.testing.assert_allclose(got[5:, row], expected, rtol=1e-12)
    assert abs(got[5 + 9, 0] / 50.0 - (1.0 - math.exp(-1.0))) < 1e-12  # 63.2 % at one time constant


def test_the_rate_limit_bounds_every_step_and_then_the_drive_follows_exactly():
    drive = _drive(rate_limit=2000.0)  # 2 N per step of 1 ms
    got = _response(drive, [10.0] * 3 + [60.0] * 30)
    assert np.all(got[:3] == 10.0)
    np.testing.assert_allclose(got[3:28, 0], 10.0 + 2.0 * np.arange(1, 26), rtol=1e-15)
    assert np.all(got[28:] == 60.0)  # once it has caught up, tau_k = target_k to the bit
    assert np.array_equal(got[:, 0], got[:, 1])


def test_a_saturated_drive_limits_its_reference_so_nothing_winds_up_inside_it():
    drive = _drive(bandwidth_hz=30.0, rate_limit=2000.0)
    got = _response(drive, [0.0] + [1000.0] * 200 + [0.0] * 100)
    saturated, twin = got[:, 0], got[:, 1]
    assert saturated.max() <= 100.0 and saturated[200] > 99.99  # it reached the limit, no further
    assert twin.max() == 400.0  # the twin's drive has no limit: 200 steps of 2 N
    # after the release the saturated drive comes down as one that had held exactly 100 N
    fresh = _drive(bandwidth_hz=30.0, rate_limit=2000.0)
    held = _response(fresh, [100.0] + [0.0] * 100)
    np.testing.assert_allclose(saturated[201:], held[1:, 0], rtol=0.0, atol=1e-9)
    assert twin[201] == 398.0  # the twin's comes down from where it had gone


def test_withheld_is_the_clamps_excess_or_the_applied_forces_shortfall():
    u = np.array([[150.0, -20.0], [-130.0, 40.0]])
    applied = np.array([[90.0, -15.0], [-100.0, 41.0]])
    out = np.zeros((2, 2))
    for mode, expected in [
        ("clamp", [[50.0, 0.0], [-30.0, 0.0]]),  # u - clip(u, -limit, limit), limits (100, 50)
        ("applied", [[60.0, -5.0], [-30.0, -1.0]]),
    ]:
        drive = ActuatorDynamics(np.array([100.0, 50.0]), 1e-3, bandwidth_hz=10.0, compensator_input=mode)
        seen = np.zeros((2, 2))
        drive.latch(u, applied, 2, seen, out)
        assert out.tolist() == expected, mode
        assert (u - seen).tolist() == expected, mode


def test_the_direct_latch_is_the_generic_one_to_the_bit():
    """The compiled latch of `DirectActuation` gives the generic `Actuation.latch`'s numbers: the
    twin rows see what was applied, the saturated ones too, and u - sat(u) of the saturated ones."""
    rng = np.random.default_rng(3)
    u, applied = rng.normal(size=(5, 3)) * 100.0, rng.normal(size=(5, 3)) * 100.0
    direct = DirectActuation(np.array([50.0, 60.0, 70.0]))
    for withheld in (np.zeros((3, 3)), None):
        seen_fast, seen_generic = np.full((5, 3), np.nan), np.full((5, 3), np.nan)
        withheld_generic = None if withheld is None else np.full((3, 3), np.nan)
        direct.latch(u, applied, 3, seen_fast, withheld)
        Actuation.latch(direct, u, applied, 3, seen_generic, withheld_generic)
        assert seen_fast.tobytes() == seen_generic.tobytes() == applied.tobytes()
        if withheld is not None:
            assert withheld.tobytes() == withheld_generic.tobytes() == (u[:3] - applied[:3]).tobytes()


@pytest.mark.parametrize("kw, message", [
    ({"rate_limit": [1.0, -1.0]}, "rate_limit must be positive and finite per actuator, got [1.0, -1.0]"),
    ({"bandwidth_hz": [1.0, 2.0, 3.0]}, "bandwidth_hz must have one value per actuator (2), got shape (3,)"),
    ({"bandwidth_hz": math.inf}, "bandwidth_hz must be positive and finite per actuator, got [inf, inf]"),
    ({"rate_limit": [[1.0, 2.0]]}, "rate_limit must have one value per actuator (2), got shape (1, 2)"),
    ({"compensator_input": "filtered"}, "compensator_input must be one of clamp, applied, got 'filtered'"),
])
def test_bad_drive_parameters_are_refused_with_the_value(kw, message):
    with pytest.raises(ValueError) as info:
        ActuatorDynamics(np.array([10.0, 10.0]), 1e-3, **kw)
    assert str(info.value) == message


def test_the_drive_refuses_commands_for_other_actuators():
    drive = ActuatorDynamics(np.array([10.0, 10.0]), 1e-3, rate_limit=1.0)
    with pytest.raises(ValueError, match="2 actuators, got commands for 7"):
        drive.reset(3, 7, 2)


# ---- the scenario section ---------------------------------------------------------------------


@pytest.mark.parametrize("actuation, field, message", [
    ({"rate_limit": [1000.0, 1000.0]}, "actuation.rate_limit", "one value, or a list of 7 (one per joint)"),
    ({"bandwidth_hz": [30.0] * 8}, "actuation.bandwidth_hz", "one value, or a list of 7 (one per joint)"),
    ({"bandwidth_hz": 0.0}, "actuation.bandwidth_hz", "greater than 0"),
    ({"rate_limit": -5.0}, "actuation.rate_limit", "greater than 0"),
    ({"compensator_input": "feedback"}, "actuation.compensator_input", "'clamp' or 'applied'"),
    ({"rate_limt": 1000.0}, "actuation.rate_limt", "did you mean 'rate_limit'?"),
])
def test_the_section_is_checked_like_every_per_joint_field(actuation, field, message):
    doc = {**shipped_document("panda_push"), "actuation": actuation}
    with pytest.raises(ScenarioError) as info:
        build(validate_scenario(doc, file="arm.yaml"))
    (problem,) = info.value.problems
    assert problem.field == field and message in problem.allowed, str(problem)


# ---- in the loop ------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_position", "panda_push"])
def test_without_rate_limit_or_lag_the_drives_are_the_plain_clamp_and_nothing_changes(name):
    absent = _experiment(name, short=name != "paper_position")
    assert isinstance(absent.actuation, DirectActuation)
    reference = run_experiment(absent)
    for overrides in (["actuation={}"], ["actuation={rate_limit: null, compensator_input: applied}"]):
        exp = _experiment(name, *overrides, short=name != "paper_position")
        assert isinstance(exp.actuation, DirectActuation), overrides
        outcome = run_experiment(exp)
        for a, b in zip(_rows(outcome.result), _rows(reference.result), strict=True):
            for field in FIELDS:
                assert np.array_equal(getattr(a, field), getattr(b, field)), (overrides, a.label, field)
        # as JSON: a NaN (a settling time never reached) is not equal to itself
        assert json.dumps(outcome.metrics_document()) == json.dumps(reference.metrics_document())
    if name == "paper_position":  # the full run: the numbers the scenario file states
        none, daw = reference.metrics["none"], reference.metrics["daw"]
        assert round(float(none["overshoot"][0]), 3) == 0.239
        assert round(float(daw["overshoot"][0]), 4) == 0.0305
        assert daw["J"][0] < 1e-12 * none["J"][0]  # Theorem 1


@pytest.mark.parametrize("name", ["paper_position", "panda_push"])
def test_a_rate_limit_that_never_binds_changes_no_number(name):
    """The saturated rows' reference is clamped before MuJoCo clamps it again, and the laws are
    fed u - clip(u): the same numbers as the plain clamp, to the bit."""
    plain, drives = _experiment(name), _experiment(name, "actuation.rate_limit=1.0e12")
    assert isinstance(drives.actuation, ActuatorDynamics)
    for a, b in zip(_rows(simulate(drives)), _rows(simulate(plain)), strict=True):
        assert np.any(a.u != a.sat_u) or not a.saturated  # the saturated rows do saturate
        for field in FIELDS:
            assert np.array_equal(getattr(a, field), getattr(b, field)), (a.label, field)


@pytest.mark.parametrize("name, rate", [("paper_position", 2000.0), ("panda_push", 1000.0)])
def test_the_applied_force_never_changes_faster_than_the_rate_limit(name, rate):
    exp = _experiment(name, f"actuation.rate_limit={rate}")
    limited, unlimited = simulate(exp), simulate(_experiment(name))
    for trace in _rows(limited):
        assert trace.status == "ok"
        peak = _rates(trace, exp.timestep)
        assert np.all(peak <= rate * (1.0 + 1e-9)), (trace.label, peak)
        assert peak.max() >= rate * (1.0 - 1e-9), trace.label  # and it binds
    assert all(_rates(trace, exp.timestep).max() > 2.0 * rate for trace in _rows(unlimited))


def test_the_lag_in_the_loop_has_the_time_constant_one_over_two_pi_f_b():
    """A control period of 4 plant steps holds u; within each hold the applied force approaches
    the held target as 1 - exp(-t / tau), tau = 1 / (2 pi f_b) = 2 ms = 2 plant steps."""
    tau_c, every = 0.002, 4
    bandwidth = 1.0 / (2 * math.pi * tau_c)
    exp = _experiment("paper_position", "controller.period=0.004", f"actuation.bandwidth_hz={bandwidth}")
    result = simulate(exp)
    limit, h = exp.plant.effort_limit, exp.timestep
    checked = 0
    for trace in _rows(result):
        target = np.clip(trace.u, -limit, limit) if trace.saturated else trace.u
        assert np.array_equal(trace.sat_u[0], target[0])  # at steady state at t = 0
        for k0 in range(every, trace.t.size - every, every):
            before, goal = trace.sat_u[k0 - 1, 0], target[k0, 0]
            if abs(goal - before) < 1.0:  # too small a step to measure a fraction of
                continue
            fraction = (trace.sat_u[k0:k0 + every, 0] - before) / (goal - before)
            np.testing.assert_allclose(fraction, 1.0 - np.exp(-np.arange(1, every + 1) * h / tau_c),
                                       rtol=0.0, atol=1e-9)
            assert abs(fraction[1] - (1.0 - math.exp(-1.0))) < 1e-9  # 63.2 % at t = tau
            checked += 1
    assert checked > 100


def test_an_arm_holding_its_pose_does_not_sag_when_its_drives_start():
    """The drives start at steady state holding u_0 = G(q0): the Panda stays at q0 to round-off
    until the push (a drive starting from zero torque lets it fall 0.04 rad). Without Coulomb
    friction, whose sgn(qd) compensation the lag would delay."""
    exp = _experiment("panda_push", LAG, "actuation.rate_limit=1000.0", "plant.friction.coulomb=0.0")
    result = simulate(exp)
    before_push = result.twin.t < 0.3
    for trace in _rows(result):
        assert np.abs(trace.q[before_push] - exp.q0).max() < 1e-12, trace.label


def test_saturated_rows_never_apply_more_than_the_limit_and_the_twin_does():
    exp = _experiment("paper_position", LAG, "actuation.rate_limit=2000.0")
    result = simulate(exp)
    for trace in result.traces.values():  # the lag approaches the limit from below
        assert 99.999 < np.abs(trace.sat_u).max() <= 100.0
    assert np.abs(result.twin.sat_u).max() > 120.0  # 98 N + 25 N of Coulomb friction


def _replay_daw(exp, trace, excess):
    """x_aw of eq. (18) recomputed from a recorded DAW row, fed M^-1 excess (n, nv) per step."""
    law = COMPENSATORS["daw"](exp.gains, 1)
    x_aw = np.zeros_like(trace.x_aw)
    for k in range(trace.t.size):
        x_aw[k] = law.x_aw[0]
        accel = exp.model.inverse_inertia_times(trace.q[k], excess[k])
        e = trace.e[k][None]
        law.advance(StepSignals(e=e, de=np.zeros_like(e), x_c=trace.x_c[k][None], excess_accel=accel[None],
                                u=trace.u[k][None], sat_u=trace.sat_u[k][None], h=exp.timestep))
    return x_aw


@pytest.mark.slow
def test_the_laws_are_fed_the_clamps_excess_or_the_applied_forces_shortfall():
    for mode in ("clamp", "applied"):
        exp = _experiment("paper_position", LAG, f"actuation.compensator_input={mode}")
        limit = exp.plant.effort_limit
        daw = simulate(exp).traces["daw"]
        clamp_excess = daw.u - np.clip(daw.u, -limit, limit)
        shortfall = daw.u - daw.sat_u
        fed, other = (clamp_excess, shortfall) if mode == "clamp" else (shortfall, clamp_excess)
        np.testing.assert_allclose(_replay_daw(exp, daw, fed), daw.x_aw, rtol=0.0, atol=1e-12)
        assert np.max(np.abs(_replay_daw(exp, daw, other) - daw.x_aw)) > 1e-5  # they do differ


@pytest.mark.slow
def test_clamp_and_applied_give_daw_a_different_J_and_overshoot():
    """The 5.1 experiment (full length) with a 30 Hz drive lag: both inputs keep DAW's J orders of
    magnitude below none's; `applied` also feeds the lag's shortfall, and J grows."""
    got = {}
    for mode in ("clamp", "applied"):
        outcome = run_experiment(_experiment("paper_position", LAG, f"actuation.compensator_input={mode}",
                                             short=False))
        got[mode] = {comp: {key: float(outcome.metrics[comp][key][0]) for key in ("J", "overshoot")}
                     for comp in ("none", "daw")}
    clamp, applied = got["clamp"], got["applied"]
    assert clamp["none"] == applied["none"]  # `none` reads no excess
    assert applied["daw"]["J"] > 5.0 * clamp["daw"]["J"]
    assert abs(applied["daw"]["overshoot"] - clamp["daw"]["overshoot"]) > 1e-4
    for mode in got.values():
        assert mode["daw"]["J"] < 1e-4 * mode["none"]["J"]
        assert mode["daw"]["overshoot"] < 0.2 * mode["none"]["overshoot"]


def test_without_saturation_only_applied_moves_the_integrator_away_from_the_twin():
    """A small step that never reaches the limit: with `clamp` every x_c equals the twin's to the
    bit (J = 0); `applied` feeds the lag's shortfall as if it were saturation."""
    for mode, zero in (("clamp", True), ("applied", False)):
        exp = _experiment("paper_position", LAG, "disturbances=[]", "reference.step=0.02",
                          f"actuation.compensator_input={mode}")
        outcome = run_experiment(exp)
        for label, metrics in outcome.metrics.items():
            assert metrics["saturated_fraction"][0] == 0.0, label  # the lag is not a clamp
        daw = outcome.result.traces["daw"]
        assert np.mean(daw.u != daw.sat_u) > 0.5  # u != sat(u) nearly all the time
        assert (outcome.metrics["daw"]["J"][0] == 0.0) == zero, mode
        assert outcome.metrics["none"]["J"][0] == 0.0


@pytest.mark.parametrize("name", ["paper_position", "panda_push"])
def test_a_clamp_judged_by_the_limit_counts_the_same_steps_as_u_not_sat_u_without_drive_dynamics(name):
    exp = _experiment(name)
    limit = exp.plant.effort_limit
    result = simulate(exp)
    assert clamped_steps(result.traces["none"]).any()
    for trace in _rows(result):
        assert np.array_equal(clamped_steps(trace, limit), clamped_steps(trace)), trace.label


def test_the_saturated_fraction_is_not_fooled_by_the_lag():
    """With a lag u != sat(u) nearly everywhere; the metric counts |u| > limit, about what the
    run without the lag counted (the push saturates the slider for 3 s of 5)."""
    plain = run_experiment(_experiment("paper_position"))
    lagged = run_experiment(_experiment("paper_position", LAG))
    for label, metrics in lagged.metrics.items():
        fraction, before = metrics["saturated_fraction"][0], plain.metrics[label]["saturated_fraction"][0]
        assert abs(fraction - before) < 0.01, label
        assert (fraction == 0.0) == (label == TWIN), label
    assert clamped_steps(lagged.result.traces["none"]).mean() > 0.9  # what u != sat(u) would count
