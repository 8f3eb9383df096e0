"""What a URDF must hold before any C++ parser sees it: a bounded size, a tree, valid numbers.

Pinocchio (urdfdom), MuJoCo and rerun's URDF loader each read the file their own way, and each
fails its own way on a bad value: a Python traceback, several lines of C++ on stderr, a refusal
after the whole simulation (the recording), or a model that silently differs. `check_size` (before
parsing) and `check_tree` (on the parsed tree) refuse such a file first, with one `UrdfError` line
naming the element, the attribute and the value.

The numbers checked are every attribute one of the three reads (`JOINT_NUMBERS`, `LINK_NUMBERS`,
`GEOMETRY_NUMBERS`); the limits (`MAX_URDF_BYTES`, `MAX_LINKS`, `MAX_MOVABLE_JOINTS`, `MAX_DEPTH`)
lie far above real robots (a 7-DOF arm with hands has < 100 links, a humanoid about 60 joints) and
far below what the parsers cannot take: Pinocchio's data grows as the cube of the joint count
(a 300-joint chain takes 2.7 GB and 13 s to build, 1000 joints over 23 GB) and urdfdom crashes on
10,000 links.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

MAX_URDF_BYTES = 4 * 1024 * 1024
"""Largest URDF file read [bytes] (the shipped and example-robot-data URDFs are < 25 kB)."""
MAX_LINKS = 512
"""Most links in one URDF."""
MAX_MOVABLE_JOINTS = 128
"""Most revolute, prismatic and continuous joints (a 128-joint chain builds in 0.5 s, 380 MB)."""
MAX_DEPTH = 256
"""Most joints from the root link to any link (parsers that walk the tree recursively)."""

MOVABLE = ("revolute", "prismatic", "continuous")
JOINT_TYPES = (*MOVABLE, "fixed")
NEEDS_LIMIT = ("revolute", "prismatic")
"""Joint types urdfdom refuses without a `<limit>`."""


class UrdfError(ValueError):
    """The URDF cannot be used as an arm: the message says which joint or tag, and why.

    `field`: "locked" when the locked joints are at fault, "file" otherwise.
    """

    def __init__(self, message: str, *, field: str = "file"):
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class Number:
    """What one attribute must hold: `count` finite numbers separated by spaces, each in
    [minimum, maximum]; `required`: the attribute must be there; `nonzero`: not all zero."""

    count: int = 1
    minimum: float = -math.inf
    maximum: float = math.inf
    required: bool = False
    nonzero: bool = False

    def allowed(self) -> str:
        what = "a finite number" if self.count == 1 else f"{self.count} finite numbers separated by spaces"
        bounds = []
        if self.minimum > -math.inf:
            bounds.append(f">= {self.minimum:g}")
        if self.maximum < math.inf:
            bounds.append(f"<= {self.maximum:g}")
        if bounds:
            what += " " + " and ".join(bounds)
        return what + (", not all zero" if self.nonzero else "")

    def problem(self, text: str | None) -> str | None:
        """Why `text` (the attribute's value, None if absent) is refused, or None."""
        if text is None:
            return "missing" if self.required else None
        try:
            values = [float(v) for v in text.split()]
        except ValueError:
            return "not a number"
        if len(values) != self.count or not all(math.isfinite(v) for v in values):
            return "wrong"
        if any(v < self.minimum or v > self.maximum for v in values):
            return "out of range"
        if self.nonzero and not any(values):
            return "all zero"
        return None


FINITE = Number()
VECTOR = Number(3)
POSE = {"xyz": VECTOR, "rpy": VECTOR}
SIZE = Number(minimum=0.0, required=True)

JOINT_NUMBERS: dict[str, dict[str, Number]] = {
    "origin": POSE,
    "axis": {"xyz": Number(3, required=True)},
    "limit": {
        "lower": FINITE, "upper": FINITE,
        "effort": Number(minimum=0.0, required=True), "velocity": Number(minimum=0.0, required=True),
    },
    "dynamics": {"damping": Number(minimum=0.0), "friction": Number(minimum=0.0)},
    "mimic": {"multiplier": FINITE, "offset": FINITE},
    "safety_controller": {
        "soft_lower_limit": FINITE, "soft_upper_limit": FINITE, "k_position": FINITE,
        "k_velocity": Number(required=True),
    },
    "calibration": {"rising": FINITE, "falling": FINITE},
}
"""A joint's child element -> its numeric attributes (urdfdom's required ones marked)."""

MOVING_JOINT_NUMBERS = {**JOINT_NUMBERS, "axis": {"xyz": Number(3, required=True, nonzero=True)}}
"""`JOINT_NUMBERS` of a movable joint: its axis has a direction (a fixed joint's is ignored)."""

LINK_NUMBERS: dict[str, dict[str, Number]] = {
    "inertial/origin": POSE,
    "inertial/mass": {"value": Number(minimum=0.0, required=True)},
    "inertial/inertia": {
        "ixx": SIZE, "iyy": SIZE, "izz": SIZE,
        "ixy": Number(required=True), "ixz": Number(required=True), "iyz": Number(required=True),
    },
}
"""A link's element -> its numeric attributes (a mass or principal moment is >= 0)."""

GEOMETRY_NUMBERS: dict[str, dict[str, Number]] = {
    "origin": POSE,
    "geometry/box": {"size": Number(3, minimum=0.0, required=True)},
    "geometry/cylinder": {"radius": SIZE, "length": SIZE},
    "geometry/capsule": {"radius": SIZE, "length": SIZE},
    "geometry/sphere": {"radius": SIZE},
    "geometry/mesh": {"scale": Number(3, nonzero=True)},
    "material/color": {"rgba": Number(4, minimum=0.0, maximum=1.0, required=True)},
}
"""A `<visual>`'s or `<collision>`'s element -> its numeric attributes (rerun's loader reads
them for the recording; a wrong one would fail it after the simulation)."""

SINGLE = {
    "joint": ("parent", "child", *JOINT_NUMBERS),
    "link": ("inertial",),
    "inertial": ("origin", "mass", "inertia"),
    "visual": ("origin", "geometry", "material"),
    "collision": ("origin", "geometry"),
    "material": ("color", "texture"),
}
"""Elements a parent may hold at most once: the parsers would each pick one of several."""


def check_size(path: Path) -> None:
    """Refuse a file over `MAX_URDF_BYTES` before it is read."""
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise UrdfError(f"{path}: not a readable URDF ({exc.strerror or exc})") from None
    if size > MAX_URDF_BYTES:
        raise UrdfError(
            f"{path}: {size} bytes; a URDF of at most {MAX_URDF_BYTES} bytes ({MAX_URDF_BYTES // 2**20} MiB)"
        )


def check_tree(root: ET.Element, path: Path) -> list[ET.Element]:
    """Refuse a URDF whose links and joints do not form one bounded tree with valid numbers;
    return its joints depth first from the root link, siblings in file order (the order of q
    that MuJoCo and Pinocchio both use)."""
    links, joints = root.findall("link"), root.findall("joint")
    if len(links) > MAX_LINKS:
        raise UrdfError(f"{path}: {len(links)} links; at most {MAX_LINKS}")
    movable = sum(j.get("type") in MOVABLE for j in joints)
    if movable > MAX_MOVABLE_JOINTS:
        raise UrdfError(f"{path}: {movable} movable joints; at most {MAX_MOVABLE_JOINTS}")
    link_names = _unique_names(links, "link", path)
    _unique_names(joints, "joint", path)
    for element in links + joints + root.findall("material"):
        _check_single(element, f"{element.tag} '{element.get('name')}'", path)
        _check_numbers(element, path)
    parents: dict[str, ET.Element] = {}
    children: dict[str, list[ET.Element]] = {}
    for joint in joints:
        where = f"joint '{joint.get('name')}'"
        kind = joint.get("type", "")
        if kind not in JOINT_TYPES:
            raise UrdfError(f"{path}: {where} has type '{kind}'; supported: {', '.join(JOINT_TYPES)}")
        ends = {end: joint.find(end) for end in ("parent", "child")}
        if None in ends.values():
            raise UrdfError(f"{path}: {where} needs a <parent link> and a <child link>")
        ends = {end: element.get("link") for end, element in ends.items()}
        for end, name in ends.items():
            if name not in link_names:
                raise UrdfError(f"{path}: {where} <{end} link>: got {name!r}; a link of this URDF")
        if kind in NEEDS_LIMIT and joint.find("limit") is None:
            raise UrdfError(f"{path}: {where} ({kind}) needs a <limit effort=... velocity=...>")
        if ends["child"] in parents:
            first = parents[ends["child"]].get("name")
            raise UrdfError(
                f"{path}: link '{ends['child']}' is the child of joints '{first}' and '{joint.get('name')}'; "
                "a link has one parent"
            )
        parents[ends["child"]] = joint
        children.setdefault(ends["parent"], []).append(joint)
        _check_mimic(joint, joints, path)
    if not root.get("name"):
        raise UrdfError(f"{path}: <robot name>: missing; the robot's name")
    for material in root.iter("material"):
        if not material.get("name"):
            raise UrdfError(f"{path}: a <material> without a name; every material needs one")
    roots = [link.get("name") for link in links if link.get("name") not in parents]
    if len(roots) != 1:
        found = ", ".join(f"'{r}'" for r in roots[:5]) if roots else "none (the joints form a loop)"
        found = found if links else "no <link> at all"
        raise UrdfError(f"{path}: one root link (a link no joint moves) is needed; found {found}")
    return _depth_first(roots[0], children, len(joints), path)


def _unique_names(elements: list[ET.Element], tag: str, path: Path) -> set[str]:
    names: set[str] = set()
    for element in elements:
        name = element.get("name")
        if not name:
            raise UrdfError(f"{path}: a <{tag}> without a name; every {tag} needs a unique name")
        if name in names:
            raise UrdfError(f"{path}: {tag} '{name}' is defined twice; {tag} names must be unique")
        names.add(name)
    return names


def _check_single(element: ET.Element, where: str, path: Path) -> None:
    """Refuse a repeated child that may appear once (`SINGLE`), in `element` and below it."""
    once = SINGLE.get(element.tag, ())
    for tag in once:
        if len(element.findall(tag)) > 1:
            raise UrdfError(f"{path}: {where} has {len(element.findall(tag))} <{tag}> elements; at most one")
    for child in element:
        if child.tag in SINGLE and element.tag != "joint":
            _check_single(child, f"{where} <{child.tag}>", path)


def _check_numbers(element: ET.Element, path: Path) -> None:
    """Every numeric attribute of a joint or link, by `JOINT_NUMBERS` / `LINK_NUMBERS`, of each
    of a link's visuals and collisions by `GEOMETRY_NUMBERS`, and of a top-level material."""
    name = element.get("name")
    if element.tag == "joint":
        table = MOVING_JOINT_NUMBERS if element.get("type") in MOVABLE else JOINT_NUMBERS
        groups = [(f"joint '{name}'", element, table)]
    elif element.tag == "material":  # a material defined once for the whole file
        groups = [(f"material '{name}'", element, {"color": GEOMETRY_NUMBERS["material/color"]})]
    else:
        groups = [(f"link '{name}'", element, LINK_NUMBERS)]
        for tag in ("visual", "collision"):
            for i, shape in enumerate(element.findall(tag)):
                label = f"link '{name}' <{tag}>" if len(element.findall(tag)) == 1 else (
                    f"link '{name}' <{tag}> {i + 1}"
                )
                groups.append((label, shape, GEOMETRY_NUMBERS))
                _check_geometry(shape, label, path)
    for where, owner, table in groups:
        for child_path, attributes in table.items():
            for child in owner.findall(child_path):
                for attribute, rule in attributes.items():
                    value = child.get(attribute)
                    why = rule.problem(value)
                    if why is not None:
                        tags = "".join(f"<{t}>" for t in child_path.split("/"))[:-1]
                        shown = "missing" if value is None else f"got {value!r}"
                        element = f"{where}{'' if where.endswith('>') else ' '}{tags} {attribute}>"
                        raise UrdfError(f"{path}: {element}: {shown}; {rule.allowed()}")


def _check_geometry(shape: ET.Element, where: str, path: Path) -> None:
    """A visual or collision holds one `<geometry>` with one known shape; a mesh names its file."""
    geometry = shape.find("geometry")
    kinds = [child.tag for child in geometry] if geometry is not None else []
    known = ("box", "cylinder", "capsule", "sphere", "mesh")
    if len(kinds) != 1 or kinds[0] not in known:
        got = f"<{'>, <'.join(kinds)}>" if kinds else "nothing"
        raise UrdfError(f"{path}: {where} <geometry>: got {got}; one of <{'>, <'.join(known)}>")
    mesh = geometry.find("mesh")
    if mesh is not None and not mesh.get("filename"):
        raise UrdfError(f"{path}: {where} <geometry><mesh filename>: missing; the mesh file's name or URI")


def _check_mimic(joint: ET.Element, joints: list[ET.Element], path: Path) -> None:
    mimic = joint.find("mimic")
    if mimic is None:
        return
    leader = mimic.get("joint")
    names = [j.get("name") for j in joints if j is not joint]
    if leader not in names:
        where = f"joint '{joint.get('name')}' <mimic joint>"
        raise UrdfError(f"{path}: {where}: got {leader!r}; another joint's name")


def _depth_first(
    root: str, children: dict[str, list[ET.Element]], count: int, path: Path
) -> list[ET.Element]:
    ordered: list[ET.Element] = []
    stack = [(joint, 1) for joint in reversed(children.get(root, []))]
    while stack:
        joint, depth = stack.pop()
        if depth > MAX_DEPTH:
            deep = f"joint '{joint.get('name')}' lies {depth} joints deep"
            raise UrdfError(f"{path}: {deep} below the root link; at most {MAX_DEPTH}")
        ordered.append(joint)
        stack.extend((j, depth + 1) for j in reversed(children.get(joint.find("child").get("link"), [])))
    if len(ordered) != count:
        # every link has one parent and one link has none, so the joints not reached form loops
        reached = set(map(id, ordered))
        loop = next(j.get("name") for siblings in children.values() for j in siblings if id(j) not in reached)
        raise UrdfError(f"{path}: joint '{loop}' is on a loop of joints, unreachable from root link '{root}'")
    return ordered
