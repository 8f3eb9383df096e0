"""The arm plant: pushes, payloads and the wall, each checked against an independent computation."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate
from dawr_mj.plant.disturbances import EndEffectorWrench
from dawr_mj.plant.mujoco_plant import Plant, PlantDescription, compile_plant
from dawr_mj.robot.model import RobotModel, parity
from dawr_mj.robot.payload import Payload
from dawr_mj.robot.registry import known_robots
from dawr_mj.robot.urdf import load_description
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import shipped_document

PANDA = known_robots()["panda"]
Q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])


def _panda(payload=None):
    robot = load_description(PANDA.urdf, locked=PANDA.locked)
    description = PlantDescription(
        urdf=PANDA.urdf,
        timestep=1e-3,
        integrator="euler",
        effort_limit=np.full(7, 87.0),
        joint_limits=False,
        wall=None,
        robot=robot,
        payload=payload,
    )
    return robot, compile_plant(description, saturated=True)


def test_a_push_is_j_transpose_f_at_the_point_as_pinocchio_computes_it():
    robot, m = _panda()
    d = mujoco.MjData(m)
    d.qpos[:] = Q
    push = EndEffectorWrench(
        "panda_hand",
        np.array([0.01, 0.0, 0.1]),
        np.array([10.0, -20.0, 30.0]),
        np.array([1.0, 2.0, -3.0]),
        0.0,
        1.0,
    )
    qfrc = push.generalized_force(m, d)

    model = RobotModel(robot)
    frame = model.model.getFrameId("panda_hand", pin.BODY)
    pin.framesForwardKinematics(model.model, model.data, Q)
    jac = pin.computeFrameJacobian(model.model, model.data, Q, frame, pin.LOCAL_WORLD_ALIGNED)
    offset = model.data.oMf[frame].rotation @ push.point
    v_point = jac[:3] - pin.skew(offset) @ jac[3:]  # velocity of the point = v_frame + w x r
    expected = v_point.T @ push.force + jac[3:].T @ push.torque
    np.testing.assert_allclose(qfrc, expected, atol=1e-12)
    assert push.active(0.0) and not push.active(1.0)


@pytest.mark.parametrize("known", [True, False])
def test_a_payload_is_in_the_plant_and_in_the_model_only_when_known(known):
    payload = Payload("panda_hand", 3.0, np.array([0.0, 0.0, 0.1]), radius=0.04, known=known)
    robot, m = _panda(payload)
    assert m.body("payload").mass[0] == pytest.approx(3.0)
    model = RobotModel(robot, payload=payload if known else None)
    report = parity(model, m)
    if known:
        assert report.worst < 1e-12
    else:
        assert report.gravity > 1.0  # 3 kg at ~0.5 m: the model misses newtons-metres of gravity


def test_the_model_can_be_made_deliberately_heavier():
    robot = load_description(PANDA.urdf, locked=PANDA.locked)
    nominal, heavy = RobotModel(robot), RobotModel(robot, mass_scale=1.2)
    np.testing.assert_allclose(heavy.inertia(Q), 1.2 * nominal.inertia(Q), rtol=1e-12)
    np.testing.assert_allclose(heavy.gravity(Q), 1.2 * nominal.gravity(Q), rtol=1e-12, atol=1e-12)


def test_a_perturbed_model_builds_but_a_tight_parity_tolerance_refuses():
    from dawr_mj.errors import ModelParityError

    doc = shipped_document("panda_push")
    exp = build(validate_scenario({**doc, "model": {"mass_scale": 1.2, "friction_scale": 0.5}}))
    assert exp.parity.worst < 1e-12  # measured on the unperturbed model
    np.testing.assert_allclose(exp.model.inertia(Q), 1.2 * RobotModel(exp.robot).inertia(Q), rtol=1e-12)
    np.testing.assert_allclose(exp.controller.friction.coulomb, 0.25)
    with pytest.raises(
        ModelParityError, match=r"Pinocchio and MuJoCo disagree: max \|dM\| = .* \(tolerance 1e-20\)"
    ):
        build(validate_scenario({**doc, "model": {"parity_tolerance": 1e-20}}))


def test_wall_force_is_the_stiffness_times_the_penetration_on_an_arm():
    """The calibration k_s = stiffness x A (A from body_invweight0) measured statically."""
    doc = shipped_document("panda_wall")
    doc["duration"] = 3.0
    exp = build(validate_scenario(doc))
    trace = simulate(exp, ["none"]).traces["none"]
    plant = Plant(exp.plant, saturated_rows=1, twin_rows=0)
    m, d = plant.models[0], plant.datas[0]
    for k in (2000, 2500, 2999):  # pressed on the wall, nearly still
        d.qpos[:], d.qvel[:] = trace.q[k], trace.qd[k]
        mujoco.mj_forward(m, d)
        penetration = plant.wall_penetration(0)
        assert penetration > 0.005
        assert np.abs(trace.qd[k]).max() < 0.05
        assert trace.f_wall[k] == pytest.approx(5000.0 * penetration, rel=5e-3)


def test_only_the_end_effector_sphere_touches_the_wall():
    exp = build(validate_scenario(shipped_document("panda_wall")))
    m = compile_plant(exp.plant, saturated=True)
    assert m.npair == 1 and np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    assert {m.geom(m.pair_geom1[0]).name, m.geom(m.pair_geom2[0]).name} == {"ee_contact", "wall"}
