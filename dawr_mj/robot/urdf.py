"""One URDF, read once, handed to both MuJoCo (the plant) and Pinocchio (the model).

Before either parser sees the file, `dawr_mj.robot.urdf_checks` refuses one that is too large, is no
tree, or holds an invalid number (one `UrdfError` line naming the element and the value).
The two parsers differ in what they make of a URDF; `RobotDescription` removes the differences
before either sees the file:

- geometry is dropped (`<visual>`, `<collision>`): the plant needs only the inertias, and its one
  contact is an added end-effector sphere against the wall. This also removes `package://` mesh
  paths and the `.dae` meshes MuJoCo cannot read (`dawr_mj.robot.meshes` resolves them for viewers);
- a `continuous` joint becomes an unbounded `revolute` one, so Pinocchio gives it one coordinate
  (nq == nv) as MuJoCo does; the plant never limits it;
- the position range [lower, upper] of each controlled joint is read the way MuJoCo's URDF import
  reads it (`joint_range`), so that the metrics know the stops whether or not the plant enforces
  them;
- `mimic` tags: MuJoCo turns them into equality constraints, Pinocchio (by default) ignores them.
  A mimic joint must be locked, otherwise it is refused;
- locked joints stay in the text and are removed by each side (MjSpec, `buildReducedModel`) at
  the locked value, so that the pose of the bodies past them is the same in both. A locked joint
  named like a link is renamed `NAME.locked` in the text: `buildReducedModel` looks frames up by
  name alone and cannot tell the two apart.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from dawr_mj.errors import did_you_mean
from dawr_mj.robot.urdf_checks import UrdfError, check_size, check_tree

UNBOUNDED = 1e9
"""Range [rad] written for a continuous joint turned revolute (only its one coordinate matters)."""


@dataclass(frozen=True)
class RobotDescription:
    """A sanitised URDF and what the rest of the harness needs to know about its joints.

    path: the file it came from. xml: the sanitised URDF text (no geometry, no continuous joints).
    joints: the controlled joints, in tree order (the order of q in both MuJoCo and Pinocchio).
    locked: joint name (as in `xml`) -> locked position [m or rad]. continuous: controlled joints that were
    `continuous` (never position-limited). effort: (len(joints),) the URDF's effort limits
    [N or N m] (0 where the URDF gives none). links: every link name. joint_range: per controlled
    joint its (lower, upper) position range [m or rad], (-inf, inf) where it has none: a continuous
    joint, or a `<limit>` without both `lower` and `upper` or with lower >= upper, which MuJoCo's
    URDF import leaves unlimited too (`position_range`).
    """

    path: Path
    xml: str
    joints: tuple[str, ...]
    locked: Mapping[str, float] = field(default_factory=dict)
    continuous: tuple[str, ...] = ()
    effort: tuple[float, ...] = ()
    links: tuple[str, ...] = ()
    joint_range: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "locked", MappingProxyType(dict(self.locked)))


def load_description(path: Path, *, locked: Mapping[str, float] | None = None) -> RobotDescription:
    """Read and sanitise `path`; `locked` maps joint names to the positions they are held at.

    Raises `UrdfError` for an unreadable or oversized file, links and joints that are no tree or
    hold invalid numbers (`dawr_mj.robot.urdf_checks`), an unknown locked joint, an unlocked mimic
    joint, or a tree with no movable joint.
    """
    path = Path(path)
    locked = dict(locked or {})
    check_size(path)
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise UrdfError(f"{path}: not a readable URDF ({exc})") from None
    if root.tag != "robot":
        raise UrdfError(f"{path}: the root element is <{root.tag}>, a URDF's is <robot>")
    ordered = check_tree(root, path)
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    for extension in root.findall("mujoco"):
        # MuJoCo's URDF extension (<compiler balanceinertia=... fusestatic=...>) could change the
        # plant's inertias behind the model's back; the plant sets what it needs itself (a scenario
        # asks for balanceinertia with robot.balance_inertia, and the parity check sees its effect)
        root.remove(extension)
    names = [j.get("name", "") for j in ordered if j.get("type", "") != "fixed"]
    unknown = sorted(set(locked) - set(names))
    if unknown:
        raise UrdfError(
            f"cannot lock {', '.join(name + did_you_mean(name, names) for name in unknown)}: not a movable "
            f"joint; movable joints: {', '.join(names)}",
            field="locked",
        )
    movable, continuous, effort, ranges = [], [], {}, {}
    for joint in ordered:
        name, kind = joint.get("name", ""), joint.get("type", "")
        if kind == "fixed":
            continue
        mimic = joint.find("mimic")
        if mimic is not None:
            if name not in locked:
                raise UrdfError(
                    f"{path}: joint '{name}' mimics '{mimic.get('joint')}'; lock it (robot.locked) - "
                    "MuJoCo would couple the two by a constraint the model does not know of",
                    field="locked",
                )
            joint.remove(mimic)
        limit = joint.find("limit")
        ranges[name] = (-math.inf, math.inf) if kind == "continuous" else position_range(limit)
        if kind == "continuous":
            joint.set("type", "revolute")
            if limit is None:
                limit = ET.SubElement(joint, "limit", effort="0", velocity="0")
            # urdfdom rejects infinities; the plant never limits these joints (`continuous`)
            limit.set("lower", f"{-UNBOUNDED:g}")
            limit.set("upper", f"{UNBOUNDED:g}")
            continuous.append(name)
        movable.append(name)
        effort[name] = float(limit.get("effort", 0.0)) if limit is not None else 0.0
    link_names = {link.get("name", "") for link in root.iter("link")}
    for joint in ordered:
        name = joint.get("name", "")
        if name in locked and name in link_names:
            joint.set("name", f"{name}.locked")
            locked[f"{name}.locked"] = locked.pop(name)
    joints = tuple(n for n in movable if n not in locked and f"{n}.locked" not in locked)
    if not joints:
        raise UrdfError(f"{path}: no movable joint left to control", field="locked" if locked else "file")
    return RobotDescription(
        path=path,
        xml=ET.tostring(root, encoding="unicode"),
        joints=joints,
        locked=locked,
        continuous=tuple(n for n in continuous if n in joints),
        effort=tuple(effort[n] for n in joints),
        links=tuple(link.get("name", "") for link in root.iter("link")),
        joint_range=tuple(ranges[n] for n in joints),
    )


def position_range(limit: ET.Element | None) -> tuple[float, float]:
    """(lower, upper) [m or rad] of a revolute or prismatic joint's `<limit>`, as MuJoCo's URDF
    import makes it: a range only when both attributes are given and lower < upper (MuJoCo ignores
    an equal pair and does not limit a reversed one), else (-inf, inf)."""
    if limit is None or limit.get("lower") is None or limit.get("upper") is None:
        return -math.inf, math.inf
    lower, upper = float(limit.get("lower")), float(limit.get("upper"))
    return (lower, upper) if lower < upper else (-math.inf, math.inf)
