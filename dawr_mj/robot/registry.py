"""Where robot descriptions come from: the URDFs shipped in `dawr_mj/robot/models/`, the arms of
example-robot-data (by name) and any URDF a scenario names by path."""

from __future__ import annotations

import importlib.metadata
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from dawr_mj.errors import Problem, ScenarioError, did_you_mean
from dawr_mj.robot.urdf import RobotDescription

MODELS_DIR = Path(__file__).resolve().parent / "models"
"""The robot descriptions shipped inside the package (package data), one folder per robot."""


@dataclass(frozen=True)
class RobotEntry:
    """A robot the harness can load by name.

    locked: joints held fixed by default, name -> position [m or rad] (e.g. the Panda's fingers).
    end_effector: the link a push or the wall's contact sphere attaches to by default.
    """

    name: str
    urdf: Path
    description: str
    locked: Mapping[str, float] = field(default_factory=dict)
    end_effector: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "locked", MappingProxyType(dict(self.locked)))


@dataclass(frozen=True)
class JointLimits:
    """A controlled joint's limits as the URDF gives them: position range [unit] ((-inf, inf)
    where it has none) and effort limit [N or N m] (0 where it gives none)."""

    name: str
    lower: float
    upper: float
    effort: float
    unit: str
    """"rad" for a revolute joint, "m" for a prismatic one."""
    continuous: bool = False
    """A URDF `continuous` joint: never position-limited."""


def joint_limits(description: RobotDescription, units: Sequence[str]) -> tuple[JointLimits, ...]:
    """Every controlled joint of `description` (tree order) with its range and effort limit;
    `units`: each joint's "rad" or "m" (`RobotModel.joint_units`)."""
    return tuple(
        JointLimits(name, float(low), float(high), float(effort), unit, name in description.continuous)
        for name, (low, high), effort, unit in zip(
            description.joints, description.joint_range, description.effort, units, strict=True)
    )


@dataclass(frozen=True)
class _Arm:
    path: str
    """Relative to example-robot-data's `robots/` folder."""
    description: str
    end_effector: str
    locked: tuple[tuple[str, float], ...] = ()


# Arms of example-robot-data 6.x that load with equal dynamics in MuJoCo and Pinocchio.
_EXAMPLE_ROBOT_DATA_ARMS = {
    "panda": _Arm(
        "panda_description/urdf/panda.urdf", "Franka Emika Panda, 7 DOF, fingers locked closed",
        "panda_hand", (("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)),
    ),
    "ur5": _Arm("ur_description/urdf/ur5_robot.urdf", "Universal Robots UR5, 6 DOF", "wrist_3_link"),
    "ur10": _Arm("ur_description/urdf/ur10_robot.urdf", "Universal Robots UR10, 6 DOF", "wrist_3_link"),
    "kinova": _Arm(
        "kinova_description/robots/kinova.urdf", "Kinova Jaco2 j2s6s200, 6 DOF, 3 of them continuous",
        "j2s6s200_end_effector",
    ),
    "z1": _Arm(
        "z1_description/urdf/z1.urdf", "Unitree Z1, 6 DOF, gripper locked", "link06",
        (("jointGripper", 0.0),),
    ),
    "xarm7": _Arm("xarm_description/urdf/xarm7.urdf", "UFactory xArm7, 7 DOF", "link7"),
    "so100": _Arm(
        "so_arm_description/urdf/so100.urdf", "SO-ARM100, 5 DOF, jaw locked", "gripper", (("gripper", 0.0),),
    ),
    "so101": _Arm(  # its file lists the joints tip first: the tree order is what counts
        "so_arm_description/urdf/so101.urdf", "SO-ARM101, 5 DOF, jaw locked", "gripper_link",
        (("gripper", 0.0),),
    ),
}


def example_robot_data_dir() -> Path | None:
    """example-robot-data's `robots/` folder inside the installed wheel, or None if not installed."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    folder = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    return folder if folder.is_dir() else None


def example_robot_data_arms() -> dict[str, RobotEntry]:
    """The arms of `_EXAMPLE_ROBOT_DATA_ARMS` whose URDF is installed."""
    folder = example_robot_data_dir()
    if folder is None:
        return {}
    robots = {}
    for name, arm in _EXAMPLE_ROBOT_DATA_ARMS.items():
        urdf = folder / arm.path
        if urdf.is_file():
            robots[name] = RobotEntry(name, urdf, arm.description, dict(arm.locked), arm.end_effector)
    return robots


def known_robots() -> dict[str, RobotEntry]:
    """Every robot loadable by name: the shipped ones first, then example-robot-data's arms."""
    return {**shipped_robots(), **example_robot_data_arms()}


def shipped_robots() -> dict[str, RobotEntry]:
    """Robots whose URDF lives in `dawr_mj/robot/models/NAME/NAME.urdf`."""
    robots = {}
    for folder in sorted(p for p in MODELS_DIR.iterdir() if p.is_dir()) if MODELS_DIR.is_dir() else []:
        urdf = folder / f"{folder.name}.urdf"
        if urdf.is_file():
            robots[folder.name] = RobotEntry(folder.name, urdf, _first_comment(urdf))
    return robots


def resolve_urdf(*, name: str | None, urdf: str | None, base_dir: Path, file: str) -> Path:
    """The URDF file for a scenario's `robot` block, or a ScenarioError naming the field."""
    if urdf is not None:
        path = Path(urdf)
        if not path.is_absolute():
            path = (base_dir / path).resolve()
        if not path.is_file():
            raise ScenarioError(
                [Problem(file, "robot.urdf", urdf, f"an existing URDF file (looked for {path})")]
            )
        return path
    robots = known_robots()
    if name not in robots:
        allowed = f"one of the known robots: {', '.join(sorted(robots))}{did_you_mean(name, robots)}"
        raise ScenarioError([Problem(file, "robot.name", name, allowed)])
    return robots[name].urdf


def _first_comment(urdf: Path) -> str:
    text = urdf.read_text(encoding="utf-8", errors="replace")
    start = text.find("<!--")
    if start < 0:
        return ""
    end = text.find("-->", start)
    return " ".join(text[start + 4 : end].split())
