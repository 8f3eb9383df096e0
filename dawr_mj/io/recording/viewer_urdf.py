"""The copy of a URDF that rerun's URDF loader reads for a recording's 3D view."""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from xml.etree import ElementTree

from dawr_mj.io.viewer_meshes import viewer_mesh
from dawr_mj.robot.meshes import MeshFile, mesh_files, resolve_uri

_warned: set[Path] = set()
"""Meshes this process already said it could not lighten: a sweep records the same robot often
(and a cache that cannot keep the failure, `ViewerMesh.known`, does not remember it across runs)."""


@contextmanager
def viewer_urdf(urdf: Path, meshes: Sequence[MeshFile] | None, *, light: bool = True) -> Iterator[Path]:
    """A copy of `urdf` for rerun's URDF loader, in a temporary folder while inside the block.

    Each mesh is named by the absolute path `dawr_mj.robot.meshes` resolved it to (`meshes`, else
    resolved here): the loader finds `package://` folders only through ROS_PACKAGE_PATH and would
    miss the layouts other projects ship (a package folder beside or below the URDF,
    `robot.mesh_dirs`). With `light`, the path is that of the mesh's light copy
    (`dawr_mj.io.viewer_meshes`: decimated, binary glTF, cached), since the loader embeds each file's
    bytes once per arm; a mesh that cannot be lightened is embedded as it is, with one warning.
    A visual whose mesh is missing is left out (its link keeps its frame; the build has warned
    about it), and so are the collision shapes, which repeat the visual ones and would double the
    file for mesh arms.
    """
    urdf = Path(urdf)
    if meshes is None:
        meshes = mesh_files(urdf)
    found = {(m.link, m.uri): m.path for m in meshes}
    root = ElementTree.parse(urdf).getroot()
    for link in root.iter("link"):
        name = link.get("name", "")
        for collision in link.findall("collision"):
            link.remove(collision)
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            path = found.get((name, mesh.get("filename", "")))
            if path is None:
                link.remove(visual)
            else:
                mesh.set("filename", str(_lightened(path, urdf, name) if light else path))
    for texture in root.iter("texture"):  # material textures, named like meshes
        path = resolve_uri(texture.get("filename", ""), urdf)
        if path is not None:
            texture.set("filename", str(path))
    with tempfile.TemporaryDirectory(prefix="dawr_mj_urdf_") as folder:
        copy = Path(folder) / urdf.name
        ElementTree.ElementTree(root).write(copy, encoding="utf-8", xml_declaration=True)
        yield copy


def tinted(copy: Path, rgb: tuple[int, int, int], name: str) -> Path:
    """A sibling `name.urdf` of the viewer copy `copy` with every visual's material coloured `rgb`.

    Rerun's URDF loader makes a visual's material colour a mesh's albedo factor (it multiplies the
    mesh's own colours, so dark parts stay dark) and a shape's colour: each run's arm comes out of
    the loader tinted, instead of taking a static log per visual afterwards. Each visual gets a
    material of its own name (a robot-wide material of the old name would take precedence),
    keeping the texture it had.
    """
    root = ElementTree.parse(copy).getroot()
    shared = {m.get("name"): m for m in root.findall("material")}
    rgba = " ".join(repr(_linear((c + 0.25) / 255)) for c in rgb) + " 1"
    for k, visual in enumerate(root.iter("visual")):
        material = visual.find("material")
        if material is None:
            material = ElementTree.SubElement(visual, "material")
        texture = material.find("texture")
        if texture is None and material.get("name") in shared:
            texture = shared[material.get("name")].find("texture")
        for child in list(material):
            material.remove(child)
        material.set("name", f"dawr_mj_tint_{k}")
        ElementTree.SubElement(material, "color", rgba=rgba)
        if texture is not None:
            material.append(texture)
    path = copy.with_name(f"{name}.urdf")
    ElementTree.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path


def _linear(srgb: float) -> float:
    """The linear value of an sRGB-encoded one (IEC 61966-2-1): the loader reads URDF colours as
    linear and stores them sRGB-encoded in 8 bits. Given (c + 0.25) / 255, it stores c, whether it
    rounds or truncates (every c of 0..255 checked against rerun 0.41)."""
    return srgb / 12.92 if srgb <= 0.04045 else ((srgb + 0.055) / 1.055) ** 2.4


def _lightened(path: Path, urdf: Path, link: str) -> Path:
    """The light copy of the mesh at `path`, or `path` itself if none can be made: warned once per
    cache (an installed robot's mesh is nothing the user can change; the cache keeps the failure,
    `ViewerMesh.known`), else once per process."""
    copy = viewer_mesh(path)
    if not copy.is_light and not copy.known and path not in _warned:
        _warned.add(path)
        once = f"; said once ({copy.kept} keeps it)" if copy.kept is not None else ""
        print(
            f"warning: {urdf}: link '{link}': mesh {path} goes into the recording as it is, not as a "
            f"light copy ({copy.reason}){once}",
            file=sys.stderr,
        )
    return copy.path
