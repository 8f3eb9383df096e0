"""Joint position limits as hard stops (`plant.joint_limits`) and the metric that shows them,
`time_at_joint_limit`: the ranges MuJoCo enforces, the steps its limit constraint acts, how far its
soft stop lets a joint past, the gates on the metric, and what anti-windup does (not) see of a stop.

panda_push_stops is panda_push with the stops on; the slider (range [-1, 1] m) is driven 5 cm past
its upper stop and held there, so that the integrator winds up against the stop."""

import math

import mujoco
import numpy as np
import pytest

from dawr_mj.analysis.expectations import evaluate_expect, measured
from dawr_mj.analysis.metrics import outside_range
from dawr_mj.io.terminal_table import metrics_table
from dawr_mj.plant.mujoco_plant import PlantDescription, compile_plant
from dawr_mj.robot.registry import known_robots
from dawr_mj.robot.urdf import load_description
from dawr_mj.runners.run import run_scenario
from dawr_mj.runners.sweep.table import metric_columns
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import run_cli, shipped_document, shipped_outcome

WRIST = 5
"""panda_joint6, the joint the push saturates: range [-0.0175, 3.7525] rad, its pose 2.0 rad."""


def _limited_plant(robot, urdf) -> mujoco.MjModel:
    description = PlantDescription(urdf=urdf, timestep=1e-3, integrator="euler",
                                   effort_limit=np.ones(len(robot.joints)), joint_limits=True,
                                   wall=None, robot=robot)
    return compile_plant(description, saturated=True)


def _enforced(model: mujoco.MjModel) -> np.ndarray:
    """(njnt, 2) the range MuJoCo enforces per joint, (-inf, inf) where it enforces none."""
    return np.where(model.jnt_limited[:, None].astype(bool), model.jnt_range, [-np.inf, np.inf])


# ---- the ranges


@pytest.mark.parametrize("name", sorted(known_robots()))
def test_the_urdf_ranges_are_exactly_the_ones_mujoco_enforces(name):
    entry = known_robots()[name]
    robot = load_description(entry.urdf, locked=entry.locked)
    np.testing.assert_array_equal(np.array(robot.joint_range), _enforced(_limited_plant(robot, entry.urdf)))
    for joint, (lower, upper) in zip(robot.joints, robot.joint_range, strict=True):
        assert ((lower, upper) == (-math.inf, math.inf)) if joint in robot.continuous else (lower < upper)


@pytest.mark.parametrize(
    ("limit", "expected"),
    [
        ("<limit effort='1' lower='-0.5' upper='0.25' velocity='1'/>", (-0.5, 0.25)),
        ("<limit effort='1' velocity='1'/>", (-math.inf, math.inf)),  # no range given
        ("<limit effort='1' lower='-0.5' velocity='1'/>", (-math.inf, math.inf)),  # half a range
        ("<limit effort='1' lower='0.5' upper='0.5' velocity='1'/>", (-math.inf, math.inf)),  # ignored
        ("<limit effort='1' lower='0.5' upper='-0.5' velocity='1'/>", (-math.inf, math.inf)),  # reversed
        # no <limit> at all: refused (urdfdom, Pinocchio's parser, refuses it; tests/hostile/test_urdf.py)
    ],
)
@pytest.mark.parametrize("kind", ["revolute", "prismatic"])
def test_a_range_the_urdf_does_not_give_in_full_is_no_range_as_for_mujoco(tmp_path, kind, limit, expected):
    urdf = tmp_path / "one.urdf"
    urdf.write_text(
        "<robot name='r'><link name='a'/><link name='b'><inertial><mass value='1'/>"
        "<inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/></inertial></link>"
        f"<joint name='j' type='{kind}'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>{limit}"
        "</joint></robot>"
    )
    robot = load_description(urdf)
    assert robot.joint_range == (expected,)
    np.testing.assert_array_equal(_enforced(_limited_plant(robot, urdf)), [expected])


# ---- the Panda pushed: joint 6 strikes its upper stop without compensation


def test_the_metric_counts_exactly_the_steps_in_which_mujocos_limit_constraint_acts():
    """Every sample q_k of the uncompensated row, put back into the plant: MuJoCo makes a joint-limit
    constraint row for joint j exactly when the metric counts q_k as outside j's range."""
    outcome = shipped_outcome("panda_push_stops")
    trace = outcome.result.traces["none"]
    model = outcome.experiment.compiled_plant[0]
    data = mujoco.MjData(model)
    active = np.zeros(trace.q.shape, dtype=bool)
    for k in range(trace.t.size):
        data.qpos[:], data.qvel[:] = trace.q[k], trace.qd[k]
        mujoco.mj_forward(model, data)
        limits = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT
        active[k, data.efc_id[: data.nefc][limits]] = True
    outside = outside_range(trace.q, outcome.judging.joint_range)
    np.testing.assert_array_equal(active, outside)
    counted = outside.sum(axis=0)
    assert counted[WRIST] == 63 and counted.sum() == 63  # only joint 6, for 63 steps
    np.testing.assert_array_equal(outcome.metrics["none"]["time_at_joint_limit"], counted * 1e-3)


def _strike(trace, upper: float) -> tuple[float, float]:
    """(penetration [rad] past `upper` at its deepest, speed [rad/s] in the step before the stop)."""
    q = trace.q[:, WRIST]
    first = int(np.nonzero(q > upper)[0][0])
    return float(q.max() - upper), float(trace.qd[first - 1, WRIST])


def test_with_stops_joint6_goes_no_further_than_a_soft_stop_lets_it_and_without_passes_through():
    """MuJoCo's limit is a soft constraint: critically damped with the time constant tau of its
    solref (0.02 s), a joint striking it at speed v penetrates about v tau d / e <= v tau / e
    (d <= 0.95 its impedance) before it is thrown back. Tolerance: v tau / 2."""
    stops, free = shipped_outcome("panda_push_stops"), shipped_outcome("panda_push")
    upper = stops.judging.joint_range[WRIST, 1]
    assert upper == 3.7525
    np.testing.assert_array_equal(free.judging.joint_range, stops.judging.joint_range)  # the switch aside
    tau = stops.experiment.compiled_plant[0].jnt_solref[WRIST, 0]
    assert tau == 0.02
    depth, speed = _strike(stops.result.traces["none"], upper)
    assert speed > 10.0  # it strikes the stop at 10.8 rad/s
    assert 0.0 < depth <= speed * tau / 2, (depth, speed * tau / 2)  # 0.071 rad
    assert stops.metrics["none"]["time_at_joint_limit"][WRIST] == 63 * 1e-3  # 63 steps of 1 ms
    # without stops the same swing goes on to 3.94 rad, and the metric still says how long it was past
    depth_free, speed_free = _strike(free.result.traces["none"], upper)
    assert speed_free == speed  # the same run up to the stop
    assert depth_free > speed * tau / 2 and depth_free > 2.5 * depth  # 0.191 rad
    assert free.metrics["none"]["time_at_joint_limit"][WRIST] == 87 * 1e-3
    # the stop shortens the swing a little; it is still a windup: 1.82 against 1.94 rad
    assert 1.8 < stops.metrics["none"]["overshoot"][WRIST] < free.metrics["none"]["overshoot"][WRIST]
    # DAW and the twin never reach a stop: their runs are the same to the bit with stops or without
    for label in ("daw", "unsaturated"):
        a = stops.result.traces.get(label) or stops.result.twin
        b = free.result.traces.get(label) or free.result.twin
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.x_c, b.x_c)
        assert stops.metrics[label]["time_at_joint_limit"].max() == 0.0


def test_metrics_json_the_sweep_table_and_the_terminal_table_carry_the_time_at_the_stop():
    outcome = shipped_outcome("panda_push_stops")
    doc = outcome.metrics_document()
    joints = outcome.output_names
    assert doc["compensators"]["none"]["time_at_joint_limit"] == {
        name: (63 * 1e-3 if name == "panda_joint6" else 0.0) for name in joints
    }
    assert doc["compensators"]["daw"]["time_at_joint_limit"] == dict.fromkeys(joints, 0.0)
    assert doc["unsaturated"]["time_at_joint_limit"] == dict.fromkeys(joints, 0.0)
    assert "time_at_joint_limit.panda_joint6" in metric_columns(joints)
    table = metrics_table(outcome.metrics, joints, outcome.experiment.output.units).splitlines()
    assert table[0].endswith("outside range [s]")
    assert table[2 + WRIST].split()[0] == "panda_joint6" and table[2 + WRIST].endswith(" 0.063")
    # a run in which no joint leaves its range does not show the column
    quiet = {label: {**values, "time_at_joint_limit": np.zeros(7)}
             for label, values in outcome.metrics.items()}
    assert "outside range" not in metrics_table(quiet, joints, outcome.experiment.output.units)


@pytest.mark.slow
def test_a_gate_that_forbids_the_stop_fails_when_joint6_strikes_it(write_scenario):
    doc = shipped_document("panda_push_stops")
    doc["expect"] = {"none": {"time_at_joint_limit": {"max": 0.0}},
                     "daw": {"time_at_joint_limit": {"max": 0.0}}}
    expect = validate_scenario(doc).expect  # the metric is a name `expect:` knows (METRICS)
    outcome = shipped_outcome("panda_push_stops")
    checks = {c.compensator: c for c in evaluate_expect(expect, measured(outcome))}
    assert not checks["none"].passed and checks["none"].output == "panda_joint6"
    assert checks["none"].value == 63 * 1e-3
    assert checks["daw"].passed and checks["daw"].value == 0.0
    # and `dawr-mj check` says so, with exit code 1 (5 s are enough: the stop is struck at 4.15 s)
    doc["duration"] = 5.0
    result = run_cli("check", str(write_scenario(doc)))
    assert result.returncode == 1, result.stdout + result.stderr
    rows = {line.split()[0]: line.split() for line in result.stdout.splitlines()
            if "time_at_joint_limit" in line}
    assert rows["none"] == ["none", "time_at_joint_limit", "panda_joint6", "(worst)", "0.063", "<=", "0",
                            "FAIL"]
    assert rows["daw"][-1] == "PASS"


# ---- the slider held against its stop: what anti-windup does not see


def _slider_against_its_stop(*, effort_limit: float, joint_limits: bool = True):
    """The paper's slider (range [-1, 1] m), no disturbance, a minimum-jerk move to 1.05 m over
    [0, 1.5] s, 5 cm past its upper stop, held until 4 s, then back to 0.5 m over [4, 5] s."""
    doc = shipped_document("paper_position")
    for key in ("expect", "metrics"):
        doc.pop(key)
    doc["disturbances"] = []
    doc["duration"] = 7.0
    doc["robot"]["effort_limit"] = effort_limit
    doc["plant"]["joint_limits"] = joint_limits
    doc["reference"] = {"kind": "minimum_jerk", "moves": [{"to": 1.05, "start": 0.0, "duration": 1.5},
                                                          {"to": 0.5, "start": 4.0, "duration": 1.0}]}
    return run_scenario(validate_scenario(doc))


def test_an_integrator_winding_up_against_a_stop_is_invisible_to_daw_while_nothing_clamps():
    """With an actuator that never clamps (1e4 N), u - sat(u) = 0: DAW's state stays 0 and its run
    is the uncompensated one to the bit, although the integrator winds up against the stop (which
    holds the slider 5 cm short of its reference for 3 s). The twin hits the same stop, so J = 0
    too: Theorem 1 compares with a twin that winds up as well."""
    stopped = _slider_against_its_stop(effort_limit=1e4)
    none, daw = stopped.result.traces["none"], stopped.result.traces["daw"]
    assert np.array_equal(none.u, none.sat_u)  # nothing clamps
    np.testing.assert_array_equal(daw.x_aw, 0.0)
    np.testing.assert_array_equal(daw.q, none.q)
    np.testing.assert_array_equal(daw.x_c, none.x_c)
    metrics = stopped.metrics
    assert metrics["none"]["time_at_joint_limit"][0] > 3.0  # 3.157 s on the stop
    assert metrics["daw"]["J"][0] == metrics["none"]["J"][0] == 0.0
    # wound up: compared with the same slider without its stop (which follows the reference to 1.05 m)
    free = _slider_against_its_stop(effort_limit=1e4, joint_limits=False).metrics["none"]
    assert free["time_at_joint_limit"][0] > 3.0  # it was past the real stop as long, but freely
    assert metrics["none"]["peak_abs_xc"][0] > 100 * free["peak_abs_xc"][0]  # 0.14 against 2e-4 m s
    assert metrics["none"]["peak_error_after_release"][0] > 0.15 > 100 * free["peak_error_after_release"][0]
    # a soft stop: held by the force F, the slider sits (1 - d) d tau^2 F / m past it (d = 0.95,
    # tau = 0.02 s: MuJoCo's impedance and time constant): 1.64 mm at F = 602 - 25 N just before 4 s
    k = int(np.searchsorted(none.t, 3.99))
    pressing = (none.sat_u[k, 0] - 25.0 - 48.54 * none.qd[k, 0]) / 6.67  # eq. (4) friction, M = 6.67 kg
    np.testing.assert_allclose(none.q[k, 0] - 1.0, 0.05 * 0.95 * 0.02**2 * pressing, rtol=0.05)


def test_daw_sees_the_windup_against_a_stop_only_once_the_actuator_clamps():
    """With the paper's 100 N actuator, the integrator winds against the stop until the command
    clamps; up to that step DAW's run is the uncompensated one, after it DAW limits the windup (by
    the actuator's excess, not by the stop): its peak error after the return is 0.017 against 0.198 m."""
    outcome = _slider_against_its_stop(effort_limit=100.0)
    none, daw = outcome.result.traces["none"], outcome.result.traces["daw"]
    clamped = np.nonzero(np.abs(none.u[:, 0] - none.sat_u[:, 0]) > 1e-9)[0]
    first = int(clamped[0])
    assert none.q[first, 0] > 1.0 and none.t[first] > 1.2  # the move never clamps: the stop makes it
    np.testing.assert_array_equal(daw.x_c[: first + 1], none.x_c[: first + 1])
    assert np.abs(daw.x_c[first + 2:] - none.x_c[first + 2:]).max() > 0.1
    got = outcome.metrics
    assert got["daw"]["peak_error_after_release"][0] < 0.1 * got["none"]["peak_error_after_release"][0]
    assert got["daw"]["time_at_joint_limit"][0] > 2.5 and got["none"]["time_at_joint_limit"][0] > 3.0
