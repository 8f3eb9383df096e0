import re
import tomllib
from pathlib import Path, PurePosixPath

import mujoco
import numpy as np
import pytest

import dawr_mj
from dawr_mj.builders.experiment import load_check
from dawr_mj.compensators.declaration import builtin_laws
from dawr_mj.plant.mujoco_plant import PlantDescription, compile_plant
from dawr_mj.robot.model import RobotModel, parity
from dawr_mj.robot.registry import MODELS_DIR, example_robot_data_dir, known_robots
from dawr_mj.robot.urdf import load_description
from tests.conftest import ROOT, SCENARIOS, run_cli

ROBOTS = known_robots()
ARMS = ["panda", "ur5", "ur10", "kinova", "z1", "xarm7"]


def _plant(entry, robot, **extra):
    description = PlantDescription(
        urdf=entry.urdf,
        timestep=1e-3,
        integrator="euler",
        effort_limit=np.full(len(robot.joints), 10.0),
        joint_limits=extra.pop("joint_limits", False),
        wall=None,
        robot=robot,
        **extra,
    )
    return compile_plant(description, saturated=True)


def test_example_robot_data_is_found_through_package_metadata():
    folder = example_robot_data_dir()
    assert folder is not None and (folder / "panda_description" / "urdf" / "panda.urdf").is_file()
    assert set(ARMS) <= set(ROBOTS)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_every_listed_robot_has_pinocchio_equal_to_mujoco(name):
    entry = ROBOTS[name]
    robot = load_description(entry.urdf, locked=entry.locked)
    model = RobotModel(robot)
    mj_model = _plant(entry, robot)
    assert model.joint_names == list(robot.joints) == [mj_model.joint(i).name for i in range(mj_model.njnt)]
    report = parity(model, mj_model, samples=16, seed=3)
    assert report.worst < 1e-12, report
    assert load_check(entry).ok


@pytest.mark.parametrize("name", ARMS)
def test_mujoco_adds_no_force_the_model_does_not_know_of(name):
    entry = ROBOTS[name]
    robot = load_description(entry.urdf, locked=entry.locked)
    m = _plant(entry, robot)
    assert np.all(m.dof_armature == 0) and np.all(m.dof_damping == 0) and np.all(m.dof_frictionloss == 0)
    assert np.all(m.jnt_stiffness == 0) and np.all(m.body_gravcomp == 0)
    assert m.neq == 0 and m.ngeom == 0 and m.npair == 0
    assert not np.any(m.jnt_limited)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    d.qpos[:], d.qvel[:] = rng.uniform(-2, 2, m.nq), rng.uniform(-2, 2, m.nv)
    mujoco.mj_forward(m, d)
    assert np.all(d.qfrc_passive == 0) and np.all(d.qfrc_constraint == 0) and d.nefc == 0


def test_fixed_links_are_kept_so_they_can_carry_the_end_effector():
    entry = ROBOTS["panda"]
    m = _plant(entry, load_description(entry.urdf, locked=entry.locked))
    bodies = {m.body(i).name for i in range(m.nbody)}
    assert {"panda_link8", "panda_hand", "panda_hand_tcp", "panda_leftfinger"} <= bodies


def test_joint_limits_when_asked_but_never_on_continuous_joints():
    entry = ROBOTS["kinova"]
    robot = load_description(entry.urdf)
    m = _plant(entry, robot, joint_limits=True)
    limited = {m.joint(i).name: bool(m.jnt_limited[i]) for i in range(m.njnt)}
    assert limited == {name: name not in robot.continuous for name in robot.joints}
    assert RobotModel(robot).model.nq == 6


@pytest.mark.parametrize(
    "locked",
    [
        {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.01},
        {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0, "panda_joint4": -1.2, "panda_joint7": 0.7},
    ],
)
def test_joints_locked_away_from_zero_agree_in_both(locked):
    entry = ROBOTS["panda"]
    robot = load_description(entry.urdf, locked=locked)
    model = RobotModel(robot)
    assert model.nv == 9 - len(locked)
    assert parity(model, _plant(entry, robot)).worst < 1e-12
    # a locked wrist changes the arm's inertia: the parity is not trivially satisfied
    if "panda_joint7" in locked:
        other = RobotModel(load_description(entry.urdf, locked={**locked, "panda_joint7": 0.0}))
        assert parity(other, _plant(entry, robot)).inertia > 1e-6


def test_models_command_lists_every_arm_with_dof_effort_limits_and_joints():
    result = run_cli("models")
    assert result.returncode == 0, result.stderr
    assert max(map(len, result.stdout.splitlines())) < 100
    table, _, laws = result.stdout.partition("\n\n")  # the robots, then the compensators
    lines = {line.split()[0]: line for line in table.splitlines()[1:] if not line.startswith(" ")}
    assert set(lines) == set(ROBOTS)
    listed = laws.splitlines()
    assert listed[0] == f"compensators: {', '.join(builtin_laws())}"
    described = " ".join(listed[1:]).split()  # a long description wraps onto indented lines
    for name, law in builtin_laws().items():
        start = described.index(name) + 1
        assert described[start:start + len(law.description.split())] == law.description.split()
    assert re.match(r"panda\s+7\s+87 87 87 87 12 12 12\s+\d\.\de-1[4-6]", lines["panda"])
    assert re.match(r"ur10\s+6\s+330 330 150 54 54 54\s", lines["ur10"])
    assert "does not load" not in result.stdout
    # under each robot its joints, in the order of q: the range and the effort limit with their units
    robots = table.splitlines()[1:]
    ur5 = robots[robots.index(lines["ur5"]) + 1:][:6]
    assert [line.split()[0] for line in ur5] == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                                 "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    assert ur5[2].split() == ["elbow_joint", "-3.142", "to", "3.142", "rad", "150", "N", "m"]
    slider = robots[robots.index(lines["slider"]) + 1]
    assert slider.split() == ["slider", "-1", "to", "1", "m", "100", "N"]
    kinova = robots[robots.index(lines["kinova"]) + 1]
    assert kinova.split() == ["j2s6s200_joint_1", "continuous", "40", "N", "m"]


def test_the_shipped_models_are_package_data():
    package = Path(dawr_mj.__file__).resolve().parent
    assert MODELS_DIR == package / "robot" / "models"
    assert ROBOTS["slider"].urdf == MODELS_DIR / "slider" / "slider.urdf"
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = pyproject["tool"]["setuptools"]["package-data"]["dawr_mj"]
    shipped = [f.relative_to(package).as_posix() for f in MODELS_DIR.rglob("*") if f.is_file()]
    assert {f"robot/models/slider/{name}" for name in ("slider.urdf", "README.md", "LICENSE")} <= set(shipped)
    for name in shipped:
        assert any(PurePosixPath(name).match(p) for p in patterns), f"{name} is not in package-data"


def test_shipped_scenarios_name_their_robot_so_they_run_from_any_folder():
    import yaml

    for path in sorted(SCENARIOS.glob("*.yaml")):
        robot = yaml.safe_load(path.read_text())["robot"]
        assert "urdf" not in robot and robot["name"] in ROBOTS, path.name
