"""The MuJoCo plant: saturation, friction free of hidden terms, and the wall's stiffness."""

import mujoco
import numpy as np
import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.plant.mujoco_plant import Plant
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import paper_document


def _plant(doc):
    exp = build(validate_scenario(doc, file="test.yaml"))
    plant = Plant(exp.plant, saturated_rows=1, twin_rows=1)
    plant.reset(exp.q0)
    return exp, plant


def test_saturated_row_clamps_and_twin_does_not():
    exp, plant = _plant(paper_document("paper_position"))
    for row in range(2):
        plant.datas[row].ctrl[:] = 250.0
        mujoco.mj_step(plant.models[row], plant.datas[row])
    assert plant.datas[0].actuator_force[0] == 100.0
    assert plant.datas[1].actuator_force[0] == 250.0


def test_plant_adds_no_hidden_joint_terms():
    exp, plant = _plant(paper_document("paper_position"))
    m = plant.model
    assert np.all(m.dof_armature == 0) and np.all(m.dof_damping == 0) and np.all(m.dof_frictionloss == 0)
    assert not m.jnt_limited.any()


@pytest.mark.parametrize("stiffness", [1000.0, 5000.0])
@pytest.mark.parametrize("push", [20.0, 60.0])
def test_wall_static_force_is_stiffness_times_penetration(stiffness, push):
    doc = paper_document("paper_force")
    doc["plant"]["wall"]["stiffness"] = stiffness
    doc["plant"]["wall"]["damping"] = 50.0  # to settle; no effect at rest
    doc["disturbances"] = []
    exp, plant = _plant(doc)
    m, d = plant.model, plant.datas[0]
    for _ in range(40000):  # 4 s at 0.1 ms: at rest against the wall
        d.qfrc_applied[0] = push - 200.0 * d.qvel[0]
        mujoco.mj_step(m, d)
    assert abs(d.qvel[0]) < 1e-6
    penetration = plant.wall_penetration(0)
    force = plant.wall_force(0)
    assert force == pytest.approx(push, rel=1e-3)
    assert force == pytest.approx(stiffness * penetration, rel=0.02)


def test_wall_force_is_zero_clear_of_the_wall():
    exp, plant = _plant(paper_document("paper_force"))
    d = plant.datas[0]
    d.qpos[0] = -0.01
    mujoco.mj_step(plant.model, d)
    assert plant.wall_force(0) == 0.0
    assert plant.wall_penetration(0) == pytest.approx(-0.01)


def test_step_rows_copies_each_rows_state_and_wall_reading_as_mujoco_has_them():
    """`step_rows` moves ctrl and qfrc_applied into the stepped rows' MjData and their qpos, qvel,
    actuator_force and wall reading out by address: the same doubles as MuJoCo's own arrays, for
    the rows stepped only, and the same as a batch of simulations gives."""
    exp = build(validate_scenario(paper_document("paper_force"), file="test.yaml"))
    rows_plant = Plant(exp.plant, saturated_rows=2, twin_rows=1, stepping="rows")
    batch_plant = Plant(exp.plant, saturated_rows=2, twin_rows=1, stepping="batch")
    q0 = np.array([[0.001], [0.004], [0.002]])  # in contact with the wall, each row its own depth
    for plant in (rows_plant, batch_plant):
        plant.reset(q0)
    ctrl, applied = np.array([[150.0], [-20.0], [130.0]]), np.array([[1.0], [2.0], [-3.0]])
    got = {}
    for name, plant in (("rows", rows_plant), ("batch", batch_plant)):
        q, qd, force = (np.full((3, 1), -7.0) for _ in range(3))
        wall = np.full(3, -7.0)
        for k in range(3):
            assert plant.step_rows([0, 2], ctrl, applied, q, qd, force, k, exp.timestep, wall) == []
        got[name] = q, qd, force, wall
    q, qd, force, wall = got["rows"]
    for r in (0, 2):
        d = rows_plant.datas[r]
        assert (q[r, 0], qd[r, 0], force[r, 0]) == (d.qpos[0], d.qvel[0], d.actuator_force[0])
        assert wall[r] == rows_plant.wall_force(r) > 0.0
    assert force[0, 0] == 100.0 and force[2, 0] == 130.0  # row 0 clamps, the twin does not
    assert (q[1, 0], qd[1, 0], force[1, 0], wall[1]) == (-7.0, -7.0, -7.0, -7.0)  # not stepped
    for mine, theirs in zip(got["rows"], got["batch"], strict=True):
        assert mine.tobytes() == theirs.tobytes()
