"""One URDF, read once, handed to both MuJoCo (the plant) and Pinocchio (the model).

The two parsers differ in what they make of a URDF; `RobotDescription` removes the differences
before either sees the file:

- geometry is dropped (`<visual>`, `<collision>`): the plant needs only the inertias, and its one
  contact is an added end-effector sphere against the wall. This also removes `package://` mesh
  paths and the `.dae` meshes MuJoCo cannot read;
- a `continuous` joint becomes an unbounded `revolute` one, so Pinocchio gives it one coordinate
  (nq == nv) as MuJoCo does; the plant never limits it;
- `mimic` tags: MuJoCo turns them into equality constraints, Pinocchio (by default) ignores them.
  A mimic joint must be locked, otherwise it is refused;
- locked joints stay in the text and are removed by each side (MjSpec, `buildReducedModel`) at
  the locked value, so that the pose of the bodies past them is the same in both.
"""

from __future__ import annotations

import importlib.metadata
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

MOVABLE = ("revolute", "prismatic", "continuous")
UNBOUNDED = 1e9
"""Range [rad] written for a continuous joint turned revolute (only its one coordinate matters)."""


class UrdfError(ValueError):
    """The URDF cannot be used as an arm: the message says which joint or tag, and why.

    `field`: "locked" when the locked joints are at fault, "file" otherwise.
    """

    def __init__(self, message: str, *, field: str = "file"):
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class RobotDescription:
    """A sanitised URDF and what the rest of the harness needs to know about its joints.

    path: the file it came from. xml: the sanitised URDF text (no geometry, no continuous joints).
    joints: the controlled joints, in tree order (the order of q in both MuJoCo and Pinocchio).
    locked: joint name -> locked position [m or rad]. continuous: controlled joints that were
    `continuous` (never position-limited). effort: (len(joints),) the URDF's effort limits
    [N or N m] (0 where the URDF gives none). links: every link name.
    """

    path: Path
    xml: str
    joints: tuple[str, ...]
    locked: Mapping[str, float] = field(default_factory=dict)
    continuous: tuple[str, ...] = ()
    effort: tuple[float, ...] = ()
    links: tuple[str, ...] = ()
    all_joints: tuple[str, ...] = ()
    """Every movable joint of the file, locked or not."""
    meshes: tuple[tuple[str, str], ...] = ()
    """(link, filename) of every mesh the file's visual and collision geometry names."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "locked", MappingProxyType(dict(self.locked)))


def load_description(path: Path, *, locked: Mapping[str, float] | None = None) -> RobotDescription:
    """Read and sanitise `path`; `locked` maps joint names to the positions they are held at.

    Raises `UrdfError` for an unreadable file, an unknown locked joint, an unlocked mimic joint,
    a joint type other than revolute/prismatic/continuous/fixed, or a tree with no movable joint.
    """
    path = Path(path)
    locked = dict(locked or {})
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise UrdfError(f"{path}: not a readable URDF ({exc})") from None
    if root.tag != "robot":
        raise UrdfError(f"{path}: the root element is <{root.tag}>, a URDF's is <robot>")
    meshes = []
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                meshes += [(link.get("name", ""), m.get("filename", "")) for m in element.iter("mesh")]
                link.remove(element)
    movable, continuous, effort = [], [], {}
    for joint in root.findall("joint"):
        name, kind = joint.get("name", ""), joint.get("type", "")
        if kind == "fixed":
            continue
        if kind not in MOVABLE:
            raise UrdfError(f"{path}: joint '{name}' has type '{kind}'; supported: {', '.join(MOVABLE)}, fixed")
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
    unknown = sorted(set(locked) - set(movable))
    if unknown:
        raise UrdfError(
            f"cannot lock {', '.join(unknown)}: not a movable joint; movable joints: {', '.join(movable)}",
            field="locked",
        )
    joints = tuple(n for n in movable if n not in locked)
    if not joints:
        raise UrdfError(f"{path}: no movable joint left to control", field="locked" if locked else "file")
    return RobotDescription(
        path=path,
        xml=ET.tostring(root, encoding="unicode"),
        joints=joints,
        locked=locked,
        continuous=tuple(n for n in continuous if n not in locked),
        effort=tuple(effort[n] for n in joints),
        links=tuple(link.get("name", "") for link in root.iter("link")),
        all_joints=tuple(movable),
        meshes=tuple(meshes),
    )


def package_roots(urdf: Path, packages: set[str]) -> list[Path]:
    """Folders that may hold the ROS packages `packages` a URDF names in `package://NAME/...`:
    every folder above the URDF whose child is named like one of them, and example-robot-data's
    installed data folder."""
    roots = [p.parent for p in Path(urdf).resolve().parents if p.name in packages]
    try:
        roots.append(Path(importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share")))
    except importlib.metadata.PackageNotFoundError:
        pass
    return roots


def resolve_mesh(urdf: Path, filename: str) -> list[Path]:
    """Where a mesh `filename` of `urdf` may be, in the order a loader looks: `package://NAME/REST`
    under `package_roots`, `file://PATH`, or a path (relative to the URDF's folder)."""
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://"):].partition("/")
        return [root / package / rest for root in package_roots(urdf, {package})]
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    return [Path(urdf).resolve().parent / filename]


def missing_meshes(description: RobotDescription) -> list[tuple[str, str, list[Path]]]:
    """(link, filename, places looked in) of every mesh of the URDF that no candidate holds."""
    missing = []
    for link, filename in dict.fromkeys(description.meshes):
        places = resolve_mesh(description.path, filename)
        if not any(p.is_file() for p in places):
            missing.append((link, filename, places))
    return missing
