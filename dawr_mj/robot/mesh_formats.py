"""Whether a file a URDF names as a mesh is one: its content, not only its name.

The recording embeds every mesh it shows (rerun's URDF loader reads the file into an `Asset3D`),
and a recording is made to be shared. A URDF may name any file as a mesh (`file:///etc/passwd`, a
text file, a `..` path), so only files that parse as one of `FORMATS` are handed to the loader:
the formats rerun's `Asset3D` shows that robots ship their meshes in (example-robot-data's arms:
STL and COLLADA; OBJ and glTF binary are common elsewhere). The checks read the file's structure
(STL's triangle count against its size, OBJ's statements, COLLADA's XML root, glTF's header),
which no file of another kind passes by accident.
"""

from __future__ import annotations

import functools
import re
import struct
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

MAX_MESH_BYTES = 256 * 1024 * 1024
"""Largest mesh embedded [bytes]: a recording holds each once per run."""

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_VERTEX = rf"vertex\s+{_NUMBER}\s+{_NUMBER}\s+{_NUMBER}"
_FACET = (
    rf"facet\s+normal\s+{_NUMBER}\s+{_NUMBER}\s+{_NUMBER}\s+outer\s+loop\s+"
    rf"(?:{_VERTEX}\s+){{3}}endloop\s+endfacet"
)
_ASCII_STL = re.compile(rf"\s*solid[^\n]*\n(?:\s*{_FACET})*\s*endsolid[^\n]*\s*", re.ASCII)
_OBJ_FACE_INDEX = re.compile(r"-?\d+(?:/-?\d*){0,2}")
_OBJ_NUMBERS = {"v": (3, 7), "vn": (3, 3), "vt": (1, 3), "vp": (1, 3)}
"""OBJ statements of numbers, with how many they hold (a vertex may carry a weight or a colour)."""
_OBJ_NAMES = {"o", "g", "s", "mtllib", "usemtl"}
"""OBJ statements of names (objects, groups, smoothing groups, materials)."""


def _stl(data: bytes) -> str | None:
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * count:
            return None
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        return "neither a binary STL (84 bytes + 50 per triangle) nor an ASCII one"
    if _ASCII_STL.fullmatch(text) is None:
        return "not an ASCII STL (solid, facets of three vertices, endsolid)"
    return None


def _obj(data: bytes) -> str | None:
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return "not text"
    vertices = faces = 0
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split("#", 1)[0].split()
        if not words:
            continue
        keyword, rest = words[0], words[1:]
        if keyword in _OBJ_NUMBERS:
            low, high = _OBJ_NUMBERS[keyword]
            if not low <= len(rest) <= high or not all(re.fullmatch(_NUMBER, w) for w in rest):
                return f"line {number}: {keyword} needs {low} to {high} numbers"
            vertices += keyword == "v"
        elif keyword in ("f", "l", "p"):
            if not rest or not all(_OBJ_FACE_INDEX.fullmatch(w) for w in rest):
                return f"line {number}: {keyword} needs vertex indices"
            faces += 1
        elif keyword not in _OBJ_NAMES:
            return f"line {number} is not an OBJ statement"  # its text is not repeated: it may be private
    return None if vertices and faces else "no vertices or no faces"


def _collada(data: bytes) -> str | None:
    try:
        root = ET.fromstring(data)
    except ET.ParseError:
        return "not XML"
    return None if root.tag.rpartition("}")[2] == "COLLADA" else "XML whose root is not <COLLADA>"


def _glb(data: bytes) -> str | None:
    if len(data) < 12 or data[:4] != b"glTF":
        return "no glTF binary header"
    version, length = struct.unpack_from("<II", data, 4)
    if version != 2 or length != len(data):
        return "a glTF binary header that does not match the file"
    return None


FORMATS: dict[str, tuple[str, Callable[[bytes], str | None]]] = {
    ".stl": ("STL", _stl),
    ".obj": ("OBJ", _obj),
    ".dae": ("COLLADA", _collada),
    ".glb": ("glTF binary", _glb),
}
"""File suffix (any case) -> the format's name and its check (the reason it fails, or None)."""


def mesh_problem(path: Path) -> str | None:
    """Why `path` is not a mesh the recording may embed, or None if it is one of `FORMATS`."""
    accepted = ", ".join(f"{name} ({suffix})" for suffix, (name, _) in FORMATS.items())
    if path.suffix.lower() not in FORMATS:
        return f"not a mesh format the recording shows: {accepted}"
    try:
        stat = path.stat()
    except OSError as exc:
        return f"not readable ({exc.strerror or exc})"
    if stat.st_size > MAX_MESH_BYTES:
        return f"{stat.st_size} bytes, over the {MAX_MESH_BYTES // 2**20} MiB a mesh may have"
    return _content_problem(path, stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=1024)
def _content_problem(path: Path, mtime_ns: int, size: int) -> str | None:
    """`mesh_problem` of the file's content, once per version of the file (`mtime_ns`, `size`):
    a sweep builds the same robot for every run."""
    name, check = FORMATS[path.suffix.lower()]
    try:
        data = path.read_bytes()
    except OSError as exc:
        return f"not readable ({exc.strerror or exc})"
    why = check(data)
    return None if why is None else f"not a valid {name} file ({why})"
