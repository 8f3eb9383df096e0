"""Mesh files of a URDF, resolved to paths MuJoCo (and a viewer) can read.

The plant never needs them (`dawr_mj.robot.urdf` drops geometry: dynamics come from the inertias and
the only contact is the end-effector sphere), but a recording or a viewer wants the arm's shape.
URDFs name meshes as `package://PKG/...`, `file://...` or paths relative to the file, and lay
their packages out in many ways: ROS puts the URDF inside the package (`PKG/urdf/x.urdf`),
pybullet_data puts the package folder beside the URDF (`xarm/xarm_description/` next to
`xarm/xarm6_robot.urdf`) or names a plain folder as a package (`package://meshes/...`).
`resolve_uri` tries each of these, and folders a scenario names (`robot.mesh_dirs`), without ever
leaving the folder a URI names. example-robot-data's visual meshes are mostly COLLADA (`.dae`),
which MuJoCo cannot read; the STL collision mesh of the same link, or an STL twin beside the
visual file, stands in for them (`link_meshes`).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from dawr_mj.robot.mesh_formats import mesh_problem

READABLE = (".stl", ".obj", ".msh")
"""Mesh formats MuJoCo reads."""


@dataclass(frozen=True)
class LinkMesh:
    """One mesh of a link: `path` a readable file, placed at `xyz` [m], `rpy` [rad] in the link's
    frame and scaled by `scale`; `source` says whether it is the link's visual or collision mesh."""

    link: str
    path: Path
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    scale: tuple[float, float, float]
    source: str


BELOW_DEPTH = 3
"""How many folder levels below the URDF's own folder are searched for a `package://` folder."""


@dataclass(frozen=True)
class MeshFile:
    """One mesh a link's `<visual>` or `<collision>` names: its `uri` as written in the URDF, the
    file it resolved to (`path`, None if it cannot be found or is left out) and where it was
    looked for; `skipped`: why a URI is left out although it names a file (a `package://` path
    out of its package folder, a file that is not a mesh: `dawr_mj.robot.mesh_formats`)."""

    link: str
    uri: str
    path: Path | None
    looked_for: str
    skipped: str = ""

    @property
    def why_left_out(self) -> str:
        """Why the recording shows the link without this mesh ("" if it shows it)."""
        if self.path is not None:
            return ""
        return self.skipped or f"not found (looked for {self.looked_for})"


def resolve_uri(uri: str, urdf: Path, *, mesh_dirs: Sequence[Path] = ()) -> Path | None:
    """The file a mesh URI names, or None if it cannot be found.

    `package://PKG/rest`: `rest` under the first of these folders that holds it (`package_roots`):
    in each of `mesh_dirs`, its folder PKG or the folder itself; a folder named PKG beside the URDF
    (so `package://meshes/...` is also relative to the URDF's folder), or the URDF's folder itself
    if it is named PKG; a folder named PKG up to `BELOW_DEPTH` levels below the URDF's folder; an
    ancestor of the URDF named PKG, or a folder PKG inside an ancestor, nearest first (the ROS
    layout, and example-robot-data's `share/example-robot-data`). `rest` must stay inside the
    folder: a `..` that leads out of it, or an absolute `rest`, is not followed. `file:///abs`:
    that path. Anything else: relative to each of `mesh_dirs` (staying inside it), then to the
    URDF's folder.
    """
    return _resolve(uri, Path(urdf).resolve(), tuple(Path(d).resolve() for d in mesh_dirs), {})


def package_roots(package: str, urdf: Path, *, mesh_dirs: Sequence[Path] = ()) -> list[Path]:
    """The folders `package://PKG/...` may name, in the order `resolve_uri` tries them; [] for a
    package name that is not a plain folder name (empty, `.`, `..`)."""
    if package in ("", ".", "..") or "\\" in package:
        return []
    urdf = Path(urdf).resolve()
    roots = []
    for folder in mesh_dirs:
        roots += [Path(folder).resolve() / package, Path(folder).resolve()]
    here = urdf.parent
    roots.append(here / package)
    roots += [here] if here.name == package else []
    roots += _below(here, package)
    for ancestor in here.parents:
        roots += [ancestor] if ancestor.name == package else []
        roots.append(ancestor / package)
    unique = list(dict.fromkeys(roots))
    return [root for root in unique if root.is_dir()]


def _resolve(uri: str, urdf: Path, mesh_dirs: tuple[Path, ...], cache: dict) -> Path | None:
    """`resolve_uri` with `urdf` and `mesh_dirs` resolved; `cache` keeps each package's roots."""
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://") :].partition("/")
        if package not in cache:
            cache[package] = package_roots(package, urdf, mesh_dirs=mesh_dirs)
        for root in cache[package]:
            path = _inside(root, rest)
            if path is not None:
                return path
        return None
    if uri.startswith("file://"):
        path = Path(uri[len("file://") :])
        return path if path.is_file() else None
    for folder in mesh_dirs:
        path = _inside(folder, uri)
        if path is not None:
            return path
    path = urdf.parent / uri  # relative to the URDF as its author wrote it, `..` included
    return path if path.is_file() else None


def _inside(root: Path, rest: str) -> Path | None:
    """root/rest if it is a file inside `root` once `..` and `.` are resolved lexically and links
    are followed (a link to a file elsewhere is outside), else None."""
    path = Path(os.path.normpath(root / rest))
    if not path.is_relative_to(root) or path == root or not path.is_file():
        return None
    return path if path.resolve().is_relative_to(root.resolve()) else None


def _leaves_package(uri: str) -> bool:
    """Whether a `package://` URI's path leads out of its package folder (`..` past it, or absolute)."""
    rest = uri[len("package://") :].partition("/")[2]
    return rest.startswith("/") or os.path.normpath(rest).split(os.sep)[0] == ".."


def _below(folder: Path, package: str) -> list[Path]:
    """Folders named `package` 2 to `BELOW_DEPTH` levels below `folder` (one level down is beside
    the URDF, tried before), breadth first, names sorted; hidden folders and links to folders are
    not entered."""
    found, level = [], [folder]
    for depth in range(1, BELOW_DEPTH + 1):
        children = []
        for parent in level:
            try:
                with os.scandir(parent) as scan:
                    entries = sorted(scan, key=lambda e: e.name)
            except OSError:
                continue
            children += [
                Path(e.path) for e in entries
                if not e.name.startswith(".") and e.is_dir(follow_symlinks=False)
            ]
        if depth > 1:
            found += [child for child in children if child.name == package]
        level = children
    return found


def link_meshes(urdf: Path) -> tuple[list[LinkMesh], list[str]]:
    """Every link's visual meshes as readable files, and the links left without one.

    A visual mesh MuJoCo cannot read is replaced by an STL twin (same name, `.stl`, in its folder
    or in a sibling `collision` folder) or else by the link's readable collision meshes.
    """
    root = ET.parse(urdf).getroot()
    meshes, missing = [], []
    for link in root.findall("link"):
        name = link.get("name", "")
        visual = _meshes(link, "visual", urdf)
        chosen = [m for m in visual if m.path.suffix.lower() in READABLE]
        for mesh in visual:
            if mesh.path.suffix.lower() not in READABLE:
                twin = _stl_twin(mesh.path)
                if twin is not None:
                    chosen.append(LinkMesh(name, twin, mesh.xyz, mesh.rpy, mesh.scale, "visual"))
        if visual and not chosen:
            chosen = [m for m in _meshes(link, "collision", urdf) if m.path.suffix.lower() in READABLE]
        if visual and not chosen:
            missing.append(name)
        meshes.extend(chosen)
    return meshes, missing


def _meshes(link: ET.Element, tag: str, urdf: Path) -> list[LinkMesh]:
    found = []
    for element in link.findall(tag):
        mesh = element.find("geometry/mesh")
        if mesh is None:
            continue
        path = resolve_uri(mesh.get("filename", ""), urdf)
        if path is None:
            continue
        origin = element.find("origin")
        xyz = _triple(origin.get("xyz") if origin is not None else None, 0.0)
        rpy = _triple(origin.get("rpy") if origin is not None else None, 0.0)
        found.append(LinkMesh(link.get("name", ""), path, xyz, rpy, _triple(mesh.get("scale"), 1.0), tag))
    return found


def _stl_twin(path: Path) -> Path | None:
    for candidate in (path.with_suffix(".stl"), path.parent.parent / "collision" / f"{path.stem}.stl"):
        if candidate.is_file():
            return candidate
    return None


def _triple(text: str | None, default: float) -> tuple[float, float, float]:
    if not text:
        return (default, default, default)
    values = [float(v) for v in text.split()]
    return (values[0], values[0], values[0]) if len(values) == 1 else (values[0], values[1], values[2])


def mesh_files(urdf: Path, *, mesh_dirs: Sequence[Path] = ()) -> list[MeshFile]:
    """Every mesh the links of `urdf` name (visual and collision; a link naming one URI twice
    counts once), in file order, each resolved by `resolve_uri`."""
    urdf_path = Path(urdf).resolve()
    dirs = tuple(Path(d).resolve() for d in mesh_dirs)
    cache: dict = {}
    files, seen = [], set()
    for link in ET.parse(urdf).getroot().findall("link"):
        name = link.get("name", "")
        for mesh in link.findall("visual/geometry/mesh") + link.findall("collision/geometry/mesh"):
            uri = mesh.get("filename", "")
            if (name, uri) in seen:
                continue
            seen.add((name, uri))
            path = _resolve(uri, urdf_path, dirs, cache)
            looked_for = _looked_for(uri, urdf_path, bool(dirs))
            skipped = ""
            if path is None and uri.startswith("package://") and _leaves_package(uri):
                skipped = "leads out of its package folder (a '..' past it, or an absolute path)"
            elif path is not None and (problem := mesh_problem(path)) is not None:
                path, skipped = None, f"names {path}, {problem}"
            files.append(MeshFile(name, uri, path, looked_for, skipped))
    return files


def missing_meshes(urdf: Path, *, mesh_dirs: Sequence[Path] = ()) -> list[MeshFile]:
    """The meshes of `urdf` that `resolve_uri` cannot find, or that are left out (`MeshFile.skipped`).
    The plant never reads meshes, so such a mesh only leaves that geometry out of the recording."""
    return [m for m in mesh_files(urdf, mesh_dirs=mesh_dirs) if m.path is None]


def _looked_for(uri: str, urdf: Path, mesh_dirs: bool) -> str:
    dirs = "in robot.mesh_dirs, " if mesh_dirs else ""
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://") :].partition("/")
        return (
            f"{rest} in a folder named {package} {dirs}beside {urdf.parent}, up to {BELOW_DEPTH} "
            "levels below it, or above it"
        )
    if uri.startswith("file://"):
        return uri[len("file://") :]
    return f"{uri} {dirs}in {urdf.parent}"
