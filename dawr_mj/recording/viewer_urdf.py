"""The copy of a URDF that rerun's URDF loader reads for a recording's 3D view."""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from xml.etree import ElementTree

from dawr_mj.meshes import MeshFile, mesh_files, resolve_uri

MeshLightener = Callable[[Path], Path]
"""Turns a mesh file into the (lighter) file the viewer gets; the identity keeps the original."""


@contextmanager
def viewer_urdf(
    urdf: Path, meshes: Sequence[MeshFile] | None, *, lighten: MeshLightener | None = None
) -> Iterator[Path]:
    """A copy of `urdf` for rerun's URDF loader, in a temporary folder while inside the block.

    Each mesh is named by the absolute path `dawr_mj.meshes` resolved it to (`meshes`, else
    resolved here), passed through `lighten` when given: the loader finds `package://` folders
    only through ROS_PACKAGE_PATH and would miss the layouts other projects ship (a package folder
    beside or below the URDF, `robot.mesh_dirs`), and it embeds each file's bytes once per arm.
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
                mesh.set("filename", str(lighten(path) if lighten else path))
    for texture in root.iter("texture"):  # material textures, named like meshes
        path = resolve_uri(texture.get("filename", ""), urdf)
        if path is not None:
            texture.set("filename", str(path))
    with tempfile.TemporaryDirectory(prefix="dawr_mj_urdf_") as folder:
        copy = Path(folder) / urdf.name
        ElementTree.ElementTree(root).write(copy, encoding="utf-8", xml_declaration=True)
        yield copy
