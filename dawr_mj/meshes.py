"""Mesh files of a URDF, resolved to paths MuJoCo (and a viewer) can read.

The plant never needs them (`dawr_mj.urdf` drops geometry: dynamics come from the inertias and
the only contact is the end-effector sphere), but a recording or a viewer wants the arm's shape.
URDFs name meshes as `package://PKG/...`, `file://...` or paths relative to the file, and
example-robot-data's visual meshes are mostly COLLADA (`.dae`), which MuJoCo cannot read; the
STL collision mesh of the same link, or an STL twin beside the visual file, stands in for them.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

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


def resolve_uri(uri: str, urdf: Path) -> Path | None:
    """The file a mesh URI names, or None if it cannot be found.

    `package://PKG/rest`: `rest` under the nearest folder above the URDF named PKG (the ROS layout,
    and example-robot-data's `share/example-robot-data`). `file:///abs`: that path. Anything else:
    relative to the URDF's folder.
    """
    urdf = Path(urdf).resolve()
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://") :].partition("/")
        for folder in urdf.parents:
            if folder.name == package and (folder / rest).is_file():
                return folder / rest
        return None
    path = Path(uri[len("file://") :]) if uri.startswith("file://") else urdf.parent / uri
    return path if path.is_file() else None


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


def missing_meshes(urdf: Path) -> list[tuple[str, str, str]]:
    """(link, URI, where it was looked for) of every visual or collision mesh of `urdf` that
    `resolve_uri` cannot find: a URDF naming a file that is not there is broken, even though the
    plant itself never reads meshes."""
    missing = []
    for link in ET.parse(urdf).getroot().findall("link"):
        for mesh in link.findall("visual/geometry/mesh") + link.findall("collision/geometry/mesh"):
            uri = mesh.get("filename", "")
            if resolve_uri(uri, urdf) is None and (link.get("name", ""), uri) not in [m[:2] for m in missing]:
                missing.append((link.get("name", ""), uri, _looked_for(uri, Path(urdf).resolve())))
    return missing


def _looked_for(uri: str, urdf: Path) -> str:
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://") :].partition("/")
        return f"{rest} in a folder named {package} above {urdf.parent}"
    return str(Path(uri[len("file://") :]) if uri.startswith("file://") else urdf.parent / uri)
