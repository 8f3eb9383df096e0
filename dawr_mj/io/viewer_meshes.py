"""Light copies of a URDF's meshes for the recording's viewer: decimated, binary glTF, cached.

A recording embeds each mesh file once per arm it shows, and it shows one arm per compensator
plus the unsaturated twin. Robot vendors ship visual meshes made for CAD (example-robot-data's
Panda: COLLADA XML, 134k triangles, 10.5 MB per arm), far more than a viewer needs to show an arm
moving. `viewer_mesh` loads a mesh file (STL, OBJ, COLLADA or glTF binary) with trimesh, merges
its duplicate vertices, decimates it (fast_simplification's quadric decimation) to at most
`max_faces` triangles over the whole file and writes binary glTF, which rerun's `Asset3D` reads.
Parts of one colour are merged and decimated together; each colour stays the base colour of its
own glTF material, so the Panda is still white with black joints. A file without colours (STL)
gets no material: the viewer's default, as before. The file's own frame and units are kept; a
URDF's `<mesh scale=...>` stays the URDF's job.

Every file is converted, also one already under the budget (it is then not decimated): glTF with
merged vertices is smaller than STL or COLLADA, and every arm's mesh goes through one path.

Results are cached under `default_cache_dir()`, keyed by a hash of the source's bytes, the
parameters (the face budget, the decimator's aggressiveness, the crease angle),
`CONVERSION_VERSION` and the versions of the libraries that make the file, so a second run reads
them back in milliseconds (a process hashes each source once per version of the file: its path,
size, inode and change times). The output is a function of these alone (byte for byte). An entry is
named `KEY-DIGEST.glb`, DIGEST a hash of its own bytes, and is used only if its bytes still hash
to it: an entry cut short (a crash, a full disk) or changed since it was written is rebuilt, not
shown (hashing a light copy takes well under a millisecond). It is written to a temporary file
and renamed into place: processes may share the cache.

A file that cannot be converted is never an error: the viewer then gets the original file (as
before this module) and `ViewerMesh.reason` says why, for the caller to warn once. A conversion
that fails is a function of the same key, so the cache keeps its reason too (`KEY.failed`): later
runs skip the attempt (1.3 s for example-robot-data's UR5 upper arm, which decimation cannot bring
under 4000 triangles) and get `ViewerMesh.known`, so that a warning the user can do nothing about
is said once per cache, not on every run. A source that cannot be read is not kept: it may be
readable next time.
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import importlib.metadata
import os
import shutil
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FAILED = ".failed"
"""The suffix of a cache entry that keeps why a source could not be lightened (`KEY.failed`)."""

CONVERSION_VERSION = 1
"""Bumped whenever the conversion changes what it writes: older cache entries are then not used."""

DEFAULT_MAX_FACES = 4000
"""Triangles per mesh file by default: the Panda's 8 links, hand and two fingers come to ~37k of
their 135k triangles (28 %), ~1.3 MB of glTF per arm instead of 10.5 MB of COLLADA."""

CACHE_ENV = "DAWR_MJ_CACHE"
"""Environment variable naming dawr_mj's cache folder (the light meshes go in its `viewer_meshes`)."""

AGGRESSIVENESS = 5.0
"""fast_simplification's `agg`: how fast its quadric error threshold grows. Its default (7) pulls a
vertex of the Panda's link 6 4.9 mm off the surface (a visible wedge); at 5 no vertex of any Panda
link is more than 1.1 mm off, and every link still reaches its budget."""

CREASE_ANGLE = float(np.radians(30.0))
"""Edges whose faces meet at more than this [rad] are shaded sharp (their vertices are split, each
side with its own normal); below it, smooth. Smooth normals over a decimated CAD part's long thin
triangles drew dark streaks along the Panda's links in rerun; split at 30 degrees they are gone,
for ~40 % more vertices."""


class MeshConversionError(Exception):
    """A mesh file could not be turned into a light copy; the message says why."""


@dataclass(frozen=True)
class ViewerMesh:
    """What the viewer should be given for the mesh file `source`: `path`, the light glTF copy, or
    `source` itself when no copy could be made, and then `reason` says why ("" for a copy)."""

    source: Path
    path: Path
    reason: str = ""
    kept: Path | None = None
    """The cache entry that keeps this failure's reason (`KEY.failed`), None if none does."""
    known: bool = False
    """`kept` was there before this call: an earlier run found the failure (and said so)."""

    @property
    def is_light(self) -> bool:
        """Whether `path` is a light copy (not the source file)."""
        return not self.reason


@dataclass(frozen=True)
class MeshBytes:
    """What the meshes of a list take in a recording: their sources' bytes and the bytes of what
    the viewer gets instead (`ViewerMesh.path`: the light copy, or the source where none could be
    made). A file listed twice (the Panda's two fingers) counts twice, as a recording embeds it."""

    meshes: tuple[ViewerMesh, ...]
    source_bytes: int
    viewer_bytes: int

    @property
    def not_light(self) -> tuple[ViewerMesh, ...]:
        """The meshes left as their source, each with its reason."""
        return tuple(m for m in self.meshes if not m.is_light)


def default_cache_dir() -> Path:
    """Where light meshes are cached: `$DAWR_MJ_CACHE/viewer_meshes`, else
    `$XDG_CACHE_HOME/dawr_mj/viewer_meshes`, else `~/.cache/dawr_mj/viewer_meshes`."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV]) / "viewer_meshes"
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "dawr_mj" / "viewer_meshes"


def viewer_mesh(
    source: Path, *, max_faces: int = DEFAULT_MAX_FACES, cache_dir: Path | None = None
) -> ViewerMesh:
    """The light copy of the mesh file `source` for the viewer (see the module's docstring).

    Never raises for a file `dawr_mj.robot.mesh_formats` accepts (only for `max_faces` < 1): a file that
    cannot be read, loaded or decimated gives `ViewerMesh(source, source, reason)`. An unwritable
    `cache_dir` (default `default_cache_dir()`) is replaced by a temporary folder that lasts until
    the process exits.
    """
    source = Path(source)
    if max_faces < 1:
        raise ValueError(f"max_faces must be at least 1, got {max_faces}")
    try:
        key = _source_key(source, max_faces)
    except OSError as exc:
        return ViewerMesh(source, source, f"not readable ({exc.strerror or exc})")
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    for place in (folder, *_fallback):
        entry = _verified_entry(place, key)
        if entry is not None:
            return ViewerMesh(source, entry)
        reason = _known_failure(place / f"{key}{FAILED}")
        if reason:
            return ViewerMesh(source, source, reason, kept=place / f"{key}{FAILED}", known=True)
    try:
        glb = light_glb(source, max_faces=max_faces)
    except MeshConversionError as exc:
        try:
            kept = _store(folder, f"{key}{FAILED}", str(exc).encode("utf-8"))
        except OSError:  # not kept: only this call knows, as before the cache kept failures
            kept = None
        return ViewerMesh(source, source, str(exc), kept=kept)
    try:
        return ViewerMesh(source, _store(folder, f"{key}-{_digest(glb)}.glb", glb))
    except OSError as failure:
        reason = f"no folder to write its light copy in ({failure.strerror or failure})"
        return ViewerMesh(source, source, reason)


def mesh_bytes(
    sources: Iterable[Path], *, max_faces: int = DEFAULT_MAX_FACES, cache_dir: Path | None = None
) -> MeshBytes:
    """`viewer_mesh` of each of `sources`, with the bytes they and their light copies take."""
    meshes = tuple(viewer_mesh(s, max_faces=max_faces, cache_dir=cache_dir) for s in sources)
    return MeshBytes(
        meshes,
        source_bytes=sum(_size(m.source) for m in meshes),
        viewer_bytes=sum(_size(m.path) for m in meshes),
    )


def light_glb(source: Path, *, max_faces: int = DEFAULT_MAX_FACES) -> bytes:
    """The light copy of `source` as glTF binary bytes, built without the cache.

    Raises `MeshConversionError` if trimesh cannot load the file, it holds no triangles or
    decimation fails or cannot get under `max_faces`.
    """
    import trimesh  # imported here: a run without a recording never needs it

    try:
        scene = trimesh.load(source, force="scene", process=False)
        parts = _parts_by_colour(scene.dump())
    except Exception as exc:  # noqa: BLE001 - trimesh's loaders raise anything on a file they cannot read
        raise MeshConversionError(f"trimesh cannot load it ({type(exc).__name__}: {exc})") from None
    total = sum(len(faces) for _, faces in parts.values())
    if total == 0:
        raise MeshConversionError("it holds no triangles")
    if total > max_faces:
        parts = _decimated(parts, max_faces)
    try:
        return _glb(parts)
    except Exception as exc:  # noqa: BLE001 - as for loading: a file trimesh reads should not stop a run
        raise MeshConversionError(f"glTF export failed ({type(exc).__name__}: {exc})") from None


def _glb(parts: dict) -> bytes:
    """`parts` as glTF binary: one mesh per colour, in colour order, with crease-aware normals."""
    import trimesh

    out = trimesh.Scene()
    for i, (colour, (vertices, faces)) in enumerate(sorted(parts.items(), key=_colour_order)):
        vertices, faces, normals = shading_normals(vertices, faces, CREASE_ANGLE)
        mesh = trimesh.Trimesh(vertices, faces, vertex_normals=normals, process=False)
        if colour is not None:
            rgba, metallic, roughness, alpha_mode = colour
            material = trimesh.visual.material.PBRMaterial(
                baseColorFactor=rgba, metallicFactor=metallic, roughnessFactor=roughness, alphaMode=alpha_mode
            )
            mesh.visual = trimesh.visual.TextureVisuals(material=material)
        out.add_geometry(mesh, geom_name=f"part{i}", node_name=f"part{i}")
    return out.export(file_type="glb", include_normals=True)


_Colour = tuple[tuple[int, int, int, int], float, float, str | None] | None
"""A part's look: its RGBA base colour (0-255), metallic and roughness factors and glTF alpha mode;
None for a part whose file gives it no colour."""


def _parts_by_colour(meshes) -> dict[_Colour, tuple[np.ndarray, np.ndarray]]:
    """The triangles of `meshes` (trimesh meshes in the file's frame) as one vertex and one face
    array per colour, duplicate vertices merged and degenerate triangles dropped."""
    import trimesh

    grouped: dict[_Colour, list] = {}
    for mesh in meshes:
        if isinstance(mesh, trimesh.Trimesh) and len(mesh.faces):
            grouped.setdefault(_colour(mesh.visual), []).append(mesh)
    parts = {}
    for colour, group in grouped.items():
        merged = trimesh.Trimesh(
            np.vstack([m.vertices for m in group]),
            np.vstack([m.faces + offset for m, offset in zip(group, _offsets(group), strict=True)]),
            process=False,
        )
        merged.merge_vertices(merge_tex=True, merge_norm=True)
        merged.update_faces(merged.nondegenerate_faces())
        merged.remove_unreferenced_vertices()
        if len(merged.faces):
            parts[colour] = (np.asarray(merged.vertices), np.asarray(merged.faces))
    return parts


def _offsets(meshes) -> list[int]:
    """Where each mesh's vertices start once the vertices of `meshes` are stacked."""
    return np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]]).tolist()


def _colour(visual) -> _Colour:
    """The colour a trimesh visual gives its mesh, or None if the file gave it none.

    A material's base colour (glTF, COLLADA: `PBRMaterial`; OBJ's .mtl: `SimpleMaterial`'s
    diffuse), or the most common of per-face or per-vertex colours. A texture is not kept: its
    coordinates do not survive decimation.
    """
    material = getattr(visual, "material", None)
    if material is not None and hasattr(material, "baseColorFactor"):
        if material.baseColorFactor is None:
            return None
        rgba = tuple(int(c) for c in np.asarray(material.main_color).ravel()[:4])
        metallic = 0.0 if material.metallicFactor is None else float(material.metallicFactor)
        roughness = 1.0 if material.roughnessFactor is None else float(material.roughnessFactor)
        return rgba, metallic, roughness, material.alphaMode
    if material is not None and getattr(material, "diffuse", None) is not None:
        return tuple(int(c) for c in np.asarray(material.main_color).ravel()[:4]), 0.0, 1.0, None
    if getattr(visual, "kind", None) in ("face", "vertex"):
        return tuple(int(c) for c in np.asarray(visual.main_color).ravel()[:4]), 0.0, 1.0, None
    return None


def _colour_order(item) -> tuple:
    """Parts sorted by colour (uncoloured first), so the file's order never depends on the source's."""
    colour = item[0]
    return (0,) if colour is None else (1, colour[0], colour[1], colour[2], colour[3] or "")


def _decimated(parts: dict, max_faces: int) -> dict:
    """`parts` decimated to at most `max_faces` triangles in all.

    Each part gets a share of the budget in proportion to its triangles (a part whose share rounds
    to none is left out: it held less than 1/`max_faces` of the file). Quadric decimation may stop
    above its target (a part of many small pieces keeps a few triangles per piece): such a part is
    kept as it stopped and the others share what is left of the budget, until every part is
    within its share or the stopped parts alone exceed the budget.
    """
    settled: dict = {}  # parts the decimator left above their share, as it left them
    while True:
        free = max_faces - sum(len(faces) for _, faces in settled.values())
        rest = {colour: part for colour, part in parts.items() if colour not in settled}
        rest_faces = sum(len(faces) for _, faces in rest.values())
        if free < 0 or (free == 0 and rest):
            total = sum(len(faces) for _, faces in parts.values())
            raise MeshConversionError(f"decimation could not bring its {total} triangles under {max_faces}")
        result, stopped = dict(settled), {}
        for colour, (vertices, faces) in rest.items():
            target = free * len(faces) // rest_faces
            if target >= len(faces):
                result[colour] = (vertices, faces)
            elif target > 0:
                points, triangles = _simplify(vertices, faces, target)
                if len(triangles) > target:
                    stopped[colour] = (points, triangles)
                elif len(triangles):
                    result[colour] = (points, triangles)
        if not stopped and result:
            return result
        if not stopped:
            raise MeshConversionError(f"decimation to {max_faces} triangles left none")
        settled.update(stopped)


def _simplify(vertices: np.ndarray, faces: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """fast_simplification's quadric decimation of one part towards `target` triangles."""
    import fast_simplification

    try:
        points, triangles = fast_simplification.simplify(
            vertices.astype(np.float64), faces.astype(np.int64), target_count=target, agg=AGGRESSIVENESS
        )
    except Exception as exc:  # noqa: BLE001 - a compiled decimator's errors have no common type
        raise MeshConversionError(f"decimation failed ({type(exc).__name__}: {exc})") from None
    return np.asarray(points), np.asarray(triangles)


_CONVERTERS = ("trimesh", "fast_simplification", "pycollada", "numpy")
"""The packages whose versions decide the bytes a conversion writes."""


def shading_normals(
    vertices: np.ndarray, faces: np.ndarray, crease: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertex normals that shade a mesh smooth across gentle edges and sharp across creases.

    Each corner of a triangle gets the area-weighted mean normal of the triangles around its vertex
    that face within `crease` [rad] of its own; a vertex whose corners differ in normal is split
    into one vertex per normal. Returns the new vertices, faces and unit normals (numpy alone: no
    graph library, whose presence would change the output).
    """
    vertices, faces = np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int64)
    triangles = vertices[faces]
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    length = np.linalg.norm(cross, axis=1, keepdims=True)
    unit = np.divide(cross, length, out=np.zeros_like(cross), where=length > 0)
    corner_vertex = faces.ravel()
    corner_face = np.repeat(np.arange(len(faces)), 3)
    # every pair of corners at one vertex: corners sorted by vertex, each paired with its group
    order = np.argsort(corner_vertex, kind="stable")
    starts = np.flatnonzero(np.r_[True, np.diff(corner_vertex[order]) != 0])
    sizes = np.diff(np.r_[starts, len(order)])
    group = np.repeat(np.arange(len(starts)), sizes)
    pairs = sizes[group]
    first = np.repeat(np.arange(len(order)), pairs)
    within = np.arange(len(first)) - np.repeat(np.cumsum(pairs) - pairs, pairs)
    second = starts[group[first]] + within
    a, b = order[first], order[second]
    smooth = np.einsum("ij,ij->i", unit[corner_face[a]], unit[corner_face[b]]) >= np.cos(crease)
    summed = np.zeros((len(corner_vertex), 3))
    np.add.at(summed, a[smooth], cross[corner_face[b[smooth]]])  # |cross| = 2 x area: area-weighted
    norm = np.linalg.norm(summed, axis=1, keepdims=True)
    corner_normal = np.divide(summed, norm, out=np.zeros_like(summed), where=norm > 0)
    key = np.column_stack([corner_vertex, np.round(corner_normal * 2**16)])
    unique, first_corner, new_index = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return (
        vertices[corner_vertex[first_corner]],
        new_index.reshape(faces.shape),
        corner_normal[first_corner],
    )


@functools.cache
def _converter_versions() -> str:
    """`_CONVERTERS` with their installed versions, looked up once (each look-up reads metadata)."""
    return " ".join(f"{name}={importlib.metadata.version(name)}" for name in _CONVERTERS)


_source_keys: dict[tuple, str] = {}
"""The cache key of each source file this process hashed, by its path, size, inode and change
time: a sweep or a bench records the same robot again and again, and hashing its CAD meshes
(10.5 MB for the Panda) cost more than all the rest of the lookup."""


def _source_key(source: Path, max_faces: int) -> str:
    """`_cache_key` of the file `source`, read and hashed once per version of the file."""
    stat = source.stat()
    identity = (str(source.resolve()), stat.st_size, stat.st_ino, stat.st_mtime_ns, stat.st_ctime_ns)
    identity += (max_faces,)
    key = _source_keys.get(identity)
    if key is None:
        key = _source_keys[identity] = _cache_key(source.read_bytes(), source.suffix.lower(), max_faces)
    return key


def _cache_key(data: bytes, suffix: str, max_faces: int) -> str:
    """The key of the cache entry for a source's bytes: everything the output depends on (but
    for the files an OBJ's `mtllib` names: their colours are read, their bytes not hashed)."""
    digest = hashlib.sha256()
    parameters = f"max_faces={max_faces} agg={AGGRESSIVENESS!r} crease={CREASE_ANGLE!r}"
    digest.update(f"v{CONVERSION_VERSION} {suffix} {parameters} {_converter_versions()}\n".encode())
    digest.update(data)
    return digest.hexdigest()[:40]


def _digest(glb: bytes) -> str:
    """The hash of an entry's bytes that its name carries."""
    return hashlib.sha256(glb).hexdigest()[:32]


def _verified_entry(folder: Path, key: str) -> Path | None:
    """The entry of `key` in `folder` whose bytes hash to the digest in its name, or None; one
    that does not (renames are atomic: it was damaged, not half-written) is removed."""
    try:
        candidates = sorted(folder.glob(f"{key}-*.glb"))
    except OSError:  # a folder that cannot be listed holds no entry we can use
        return None
    for entry in candidates:
        try:
            if _digest(entry.read_bytes()) == entry.stem.removeprefix(f"{key}-"):
                return entry
            entry.unlink()
        except OSError:  # unreadable, or not ours to remove: not used either way
            continue
    return None


def _known_failure(entry: Path) -> str:
    """The reason a `KEY.failed` entry keeps, or "" (none, unreadable or empty: convert again)."""
    try:
        return entry.read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError):
        return ""


def _store(folder: Path, name: str, data: bytes) -> Path:
    """`data` written atomically as `name` in `folder`, else in this process's temporary cache;
    the last `OSError` if neither can be written."""
    try:
        return _write_atomically(folder, name, data)
    except OSError:
        return _write_atomically(_temporary_folder(), name, data)


def _write_atomically(folder: Path, name: str, data: bytes) -> Path:
    """`data` written to `folder/name` by a temporary file renamed into place: a reader never sees
    a part of it, and two processes writing the same entry leave one whole file."""
    folder.mkdir(parents=True, exist_ok=True)
    descriptor, temporary = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".tmp")
    try:
        with os.fdopen(descriptor, "wb") as file:
            file.write(data)
        os.replace(temporary, folder / name)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return folder / name


_fallback: list[Path] = []


def _temporary_folder() -> Path:
    """This process's own temporary cache, made once and removed when the process exits: the
    light copies must outlive the call, as the recording reads them afterwards."""
    if not _fallback:
        _fallback.append(Path(tempfile.mkdtemp(prefix="dawr_mj_viewer_meshes_")))
        atexit.register(shutil.rmtree, _fallback[0], ignore_errors=True)
    return _fallback[0]


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0
