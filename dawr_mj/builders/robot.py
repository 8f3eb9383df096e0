"""The arm of a scenario: its URDF (locked joints removed), its meshes, effort limits, q0, payload."""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dawr_mj.errors import Problem, ScenarioError, did_you_mean
from dawr_mj.robot.meshes import MeshFile, mesh_files
from dawr_mj.robot.payload import Payload
from dawr_mj.robot.registry import known_robots, resolve_urdf
from dawr_mj.robot.urdf import RobotDescription, UrdfError, load_description
from dawr_mj.spec.schema import PayloadSpec, RobotSpec, Scenario
from dawr_mj.spec.sizes import per_joint


@dataclass(frozen=True)
class Robot:
    """The loaded arm, and the names and sizes the scenario's other fields are checked against.

    file: the scenario file (for Problems). urdf: the URDF's path. source: the field that named it,
    `robot.urdf` or `robot.name`. description: the cleaned URDF. end_effector: the registered
    robot's default link for pushes, payloads and the wall's sphere (None for a URDF by path).
    effort_limit: (nv,) actuator limits [N or N m], `robot.effort_scale` applied. q0: (nv,)
    initial joint positions [m or rad]. payload: the carried mass, or None. meshes: every mesh
    the URDF names, resolved (`robot.mesh_dirs` first); a missing one, or one that is not a mesh
    file, has no path and is left out of the recording.
    """

    file: str
    urdf: Path
    source: str
    description: RobotDescription
    end_effector: str | None
    effort_limit: np.ndarray
    q0: np.ndarray
    payload: Payload | None
    meshes: tuple[MeshFile, ...] = ()

    @property
    def names(self) -> list[str]:
        """The controlled joints, in the order of q."""
        return list(self.description.joints)

    @property
    def nv(self) -> int:
        return len(self.description.joints)

    def per_joint(self, value, field: str) -> np.ndarray:
        """`value` (a number, or one per joint) as (nv,); a ScenarioError naming `field` if not."""
        return per_joint(value, self.nv, file=self.file, field=field)

    def link(self, body: str | None, field: str) -> str:
        """`body`, or the default end effector if None, checked to be one of the robot's links."""
        return resolve_link(self.description, self.end_effector, body, file=self.file, field=field)


def resolve_link(
    description: RobotDescription, end_effector: str | None, body: str | None, *, file: str, field: str
) -> str:
    """`body` (default `end_effector`) if it is a link of `description`; else a ScenarioError."""
    body = body or end_effector
    if body is None:
        allowed = "name a link: this robot has no default end effector"
        raise ScenarioError([Problem(file, field, None, allowed)])
    if body not in description.links:
        links = description.links
        allowed = f"one of the robot's links: {', '.join(links)}{did_you_mean(body, links)}"
        raise ScenarioError([Problem(file, field, body, allowed)])
    return body


def build_robot(scenario: Scenario) -> Robot:
    """Load `robot` (a URDF by path or a registered name) and size its per-joint fields."""
    file, spec = scenario.source, scenario.robot
    urdf = resolve_urdf(name=spec.name, urdf=spec.urdf, base_dir=scenario.base_dir, file=file)
    entry = known_robots().get(spec.name) if spec.name else None
    end_effector = entry.end_effector if entry else None
    locked = spec.locked
    if locked is None:
        locked = dict(entry.locked) if entry else {}
    source = "robot.urdf" if spec.urdf else "robot.name"
    description = _load(urdf, locked, source=source, file=file)
    mesh_dirs = _mesh_dirs(spec, scenario.base_dir, file)
    meshes = tuple(mesh_files(urdf, mesh_dirs=mesh_dirs))
    _warn_missing(urdf, meshes)
    nv = len(description.joints)

    def pj(value, field):
        return per_joint(value, nv, file=file, field=field)

    def link(body, field):
        return resolve_link(description, end_effector, body, file=file, field=field)

    effort_limit = _effort_limit(spec, description, pj, file)
    q0 = pj(spec.initial_q, "robot.initial_q") if spec.initial_q is not None else np.zeros(nv)
    payload = _payload(spec.payload, link, file) if spec.payload is not None else None
    return Robot(file, urdf, source, description, end_effector, effort_limit, q0, payload, meshes)


def _load(urdf: Path, locked: dict[str, float], *, source: str, file: str) -> RobotDescription:
    """The cleaned URDF with `locked` joints removed."""
    try:
        return load_description(urdf, locked=locked)
    except UrdfError as exc:
        if exc.field == "locked":
            raise ScenarioError([Problem(file, "robot.locked", locked, str(exc))]) from None
        raise ScenarioError([Problem(file, source, str(urdf), str(exc))]) from None


def _mesh_dirs(spec: RobotSpec, base_dir: Path, file: str) -> tuple[Path, ...]:
    """`robot.mesh_dirs` as absolute folders (relative ones from the scenario's folder); each must exist."""
    folders, problems = [], []
    for i, text in enumerate(spec.mesh_dirs):
        folder = Path(text)
        folder = (folder if folder.is_absolute() else base_dir / folder).resolve()
        if not folder.is_dir():
            allowed = f"an existing folder (looked for {folder})"
            problems.append(Problem(file, f"robot.mesh_dirs.{i}", text, allowed))
        folders.append(folder)
    if problems:
        raise ScenarioError(problems)
    return tuple(folders)


_warned: set[tuple[str, str, str]] = set()
"""(URDF, link, URI) of the missing meshes already reported by this process: a sweep builds the
same robot once per run, and one line per mesh is enough."""


def _warn_missing(urdf: Path, meshes: tuple[MeshFile, ...]) -> None:
    """One line on stderr per mesh that cannot be found or is left out (not a mesh file, out of
    its package folder: `MeshFile.skipped`). Not an error: the plant reads no meshes
    (`dawr_mj.robot.urdf` drops geometry), so the run is the same; the recording shows the link without
    that geometry (its frame, the joints' motion and the end-effector path stay)."""
    for mesh in meshes:
        key = (str(urdf), mesh.link, mesh.uri)
        if mesh.path is not None or key in _warned:
            continue
        _warned.add(key)
        hint = "" if mesh.skipped else " (robot.mesh_dirs names more folders to look in)"
        print(
            f"warning: {urdf}: link '{mesh.link}': mesh '{mesh.uri}' {mesh.why_left_out}; the recording "
            f"shows the link without it{hint}",
            file=sys.stderr,
        )


def _effort_limit(spec: RobotSpec, description: RobotDescription, pj, file: str) -> np.ndarray:
    """`robot.effort_limit`, else the URDF's (all > 0 and finite), times `robot.effort_scale`."""
    if spec.effort_limit is not None:
        limit = pj(spec.effort_limit, "robot.effort_limit")
    else:
        limit = np.asarray(description.effort, dtype=float).copy()
        if np.any(limit <= 0) or not np.all(np.isfinite(limit)):
            allowed = "the URDF has no usable effort limits (> 0 for every joint); give them here"
            raise ScenarioError([Problem(file, "robot.effort_limit", list(description.effort), allowed)])
    return limit * spec.effort_scale


def _payload(spec: PayloadSpec, link: Callable[[str | None, str], str], file: str) -> Payload:
    """`robot.payload` on its link (default: the end effector)."""
    body = link(spec.body, "robot.payload.body")
    try:
        return Payload(
            body=body, mass=spec.mass, point=np.asarray(spec.point), radius=spec.radius, known=spec.known
        )
    except ValueError as exc:
        raise ScenarioError([Problem(file, "robot.payload", spec.model_dump(), str(exc))]) from None
