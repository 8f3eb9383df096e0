"""Light viewer meshes: the Panda's COLLADA links become small glTF files of the same shape and
colours, the same bytes in every process, cached, and a file that cannot be converted stays itself."""

import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from rerun.chunk import RrdReader

from dawr_mj.io.viewer_meshes import (
    CREASE_ANGLE,
    DEFAULT_MAX_FACES,
    MeshConversionError,
    ViewerMesh,
    default_cache_dir,
    light_glb,
    mesh_bytes,
    shading_normals,
    viewer_mesh,
)
from dawr_mj.robot.mesh_formats import mesh_problem
from dawr_mj.robot.meshes import mesh_files
from dawr_mj.robot.registry import known_robots
from tests.conftest import ROOT

PANDA = known_robots()["panda"].urdf
VISUAL = {m.path.name: m.path for m in mesh_files(PANDA) if m.path is not None and m.path.suffix == ".dae"}
SMALL_STL = next(m.path for m in mesh_files(PANDA) if m.path is not None and m.path.name == "link1.stl")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One cache for the module: each Panda link is converted once."""
    return tmp_path_factory.mktemp("viewer_meshes")


def parts(glb: Path | bytes) -> list[tuple[tuple[int, ...] | None, int]]:
    """(RGBA base colour or None, triangles) of each geometry of a glTF binary file."""
    source = glb if isinstance(glb, Path) else trimesh.util.wrap_as_stream(glb)
    scene = trimesh.load(source, file_type="glb", force="scene", process=False)
    found = []
    for geometry in scene.geometry.values():
        material = getattr(geometry.visual, "material", None)
        colour = getattr(material, "baseColorFactor", None)
        found.append((None if colour is None else tuple(int(c) for c in colour), len(geometry.faces)))
    return found


def source_colours(path: Path) -> set:
    scene = trimesh.load(path, force="scene", process=False)
    return {tuple(int(c) for c in g.visual.material.baseColorFactor) for g in scene.geometry.values()}


def test_a_panda_link_comes_under_the_budget_with_its_shape_and_colours(cache):
    source = VISUAL["link6.dae"]  # the link with the most triangles (21620) and 4 colours
    light = viewer_mesh(source, cache_dir=cache)
    assert light.is_light and light.reason == ""
    assert light.path.suffix == ".glb" and light.path.parent == cache
    found = parts(light.path)
    faces = sum(n for _, n in found)
    assert 0.95 * DEFAULT_MAX_FACES <= faces <= DEFAULT_MAX_FACES
    assert {colour for colour, _ in found} == source_colours(source)  # white body, black cap
    before = trimesh.load(source, force="scene").bounds
    after = trimesh.load(light.path, force="scene").bounds
    np.testing.assert_allclose(after, before, atol=1e-3)  # [m]: the file's frame and size are kept
    assert light.path.stat().st_size < source.stat().st_size / 8


def test_a_mesh_under_the_budget_is_converted_but_not_decimated(cache):
    light = viewer_mesh(SMALL_STL, cache_dir=cache)
    source = trimesh.load(SMALL_STL, force="mesh", process=False)
    source.merge_vertices()
    assert parts(light.path) == [(None, len(source.faces))]  # an STL has no colour: none is made up
    converted = trimesh.load(light.path, force="mesh", process=False)
    assert len(np.unique(converted.vertices.round(6), axis=0)) == len(source.vertices)
    np.testing.assert_allclose(converted.bounds, source.bounds, atol=1e-6)


@settings(max_examples=12, deadline=None)
@given(max_faces=st.integers(min_value=20, max_value=7000))
def test_any_budget_bounds_the_triangles_of_a_panda_hand(max_faces):
    try:
        glb = light_glb(VISUAL["hand.dae"], max_faces=max_faces)  # 7078 triangles, 5 parts, 2 colours
    except MeshConversionError as exc:
        # the hand's white shell has ~16 pieces the decimator keeps whole: ~75 triangles at least
        assert max_faces < 500, exc
        assert str(exc) == f"decimation could not bring its 7078 triangles under {max_faces}"
        return
    assert 0 < sum(n for _, n in parts(glb)) <= max_faces
    assert mesh_problem_of(glb) is None


def mesh_problem_of(glb: bytes) -> str | None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "light.glb"
        path.write_bytes(glb)
        return mesh_problem(path)


colours = st.tuples(*[st.integers(0, 255)] * 3).map(lambda rgb: (*rgb, 255))


@settings(max_examples=15, deadline=None)
@given(
    spheres=st.lists(st.tuples(st.integers(1, 3), colours), min_size=1, max_size=4),
    max_faces=st.integers(min_value=100, max_value=3000),
)
def test_any_file_of_coloured_parts_keeps_its_colours_under_any_budget(spheres, max_faces):
    scene = trimesh.Scene()
    for i, (subdivisions, colour) in enumerate(spheres):
        sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=0.05)
        sphere.apply_translation([0.2 * i, 0.0, 0.0])
        sphere.visual = trimesh.visual.TextureVisuals(
            material=trimesh.visual.material.PBRMaterial(baseColorFactor=colour)
        )
        scene.add_geometry(sphere, geom_name=f"sphere{i}")
    with tempfile.TemporaryDirectory() as folder:
        source = Path(folder) / "spheres.glb"
        source.write_bytes(scene.export(file_type="glb"))
        found = parts(light_glb(source, max_faces=max_faces))
    total = sum(80 * 4**s for s, _ in spheres)
    assert 0 < sum(n for _, n in found) <= min(total, max_faces)
    assert {c for c, _ in found} == {c for _, c in spheres}  # each colour holds >= 80/3920 of the faces


CONVERT = (
    "import sys; from pathlib import Path; from dawr_mj.io.viewer_meshes import viewer_mesh\n"
    "print(viewer_mesh(Path(sys.argv[1]), cache_dir=Path(sys.argv[2])).path)\n"
)
"""A process that converts the mesh argv[1] into the cache argv[2] and prints the copy's path."""


def test_two_processes_write_the_same_bytes(tmp_path):
    digests = []
    for seed in ("1", "2"):  # another hash seed: no set or dict order may leak into the file
        env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONHASHSEED": seed}
        done = subprocess.run(
            [sys.executable, "-c", CONVERT, str(VISUAL["link0.dae"]), str(tmp_path / seed)],
            capture_output=True, text=True, env=env, timeout=120, check=True,
        )
        path = Path(done.stdout.strip())
        assert path.parent == tmp_path / seed
        digests.append(hashlib.sha256(path.read_bytes()).hexdigest())
    assert digests[0] == digests[1]
    assert digests[0] == hashlib.sha256(light_glb(VISUAL["link0.dae"])).hexdigest()


def test_two_processes_filling_one_cache_at_once_leave_one_whole_entry(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    command = [sys.executable, "-c", CONVERT, str(VISUAL["link5.dae"]), str(tmp_path)]
    both = [subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env) for _ in range(2)]
    paths = {Path(p.communicate(timeout=120)[0].strip()) for p in both}
    assert [p.returncode for p in both] == [0, 0]
    (path,) = paths
    assert sorted(tmp_path.iterdir()) == [path]  # no temporary file left behind
    assert path.read_bytes() == light_glb(VISUAL["link5.dae"])


def test_a_cached_copy_is_read_back_not_rewritten(tmp_path):
    first = viewer_mesh(VISUAL["link1.dae"], cache_dir=tmp_path)
    before = first.path.stat()
    second = viewer_mesh(VISUAL["link1.dae"], cache_dir=tmp_path)
    after = second.path.stat()
    assert second.path == first.path
    assert (after.st_ino, after.st_mtime_ns) == (before.st_ino, before.st_mtime_ns)
    assert sorted(p.name for p in tmp_path.iterdir()) == [first.path.name]  # no temporary file left
    other = viewer_mesh(VISUAL["link1.dae"], cache_dir=tmp_path, max_faces=1000)
    assert other.path != first.path  # the parameters are part of the key
    assert sum(n for _, n in parts(other.path)) <= 1000


def test_a_source_changed_in_place_gets_its_new_light_copy(tmp_path):
    """The process remembers each source's key by its path and stat, never past a change of it."""
    source = tmp_path / "part.stl"
    source.write_bytes(trimesh.creation.box().export(file_type="stl"))
    first = viewer_mesh(source, cache_dir=tmp_path / "cache")
    assert viewer_mesh(source, cache_dir=tmp_path / "cache").path == first.path
    source.write_bytes(trimesh.creation.icosphere(subdivisions=1).export(file_type="stl"))
    changed = viewer_mesh(source, cache_dir=tmp_path / "cache")
    assert changed.path != first.path and changed.path.read_bytes() == light_glb(source)


@pytest.mark.parametrize(
    "damage",
    [lambda b: b[: len(b) // 2], lambda b: b"XXXX" + b[4:], lambda b: b""],
    ids=["truncated", "bad magic", "empty"],
)
def test_a_damaged_cache_entry_is_rebuilt(tmp_path, damage):
    good = viewer_mesh(VISUAL["link2.dae"], cache_dir=tmp_path)
    whole = good.path.read_bytes()
    good.path.write_bytes(damage(whole))
    rebuilt = viewer_mesh(VISUAL["link2.dae"], cache_dir=tmp_path)
    assert rebuilt.is_light and rebuilt.path == good.path
    assert rebuilt.path.read_bytes() == whole


@pytest.mark.parametrize("tamper", ["another mesh", "a flipped byte"])
def test_a_tampered_cache_entry_is_rebuilt_not_shown(tmp_path, tamper):
    """An entry that is still a whole glTF binary file but not the bytes the conversion wrote
    (another mesh's, one changed vertex) is not given to the viewer."""
    good = viewer_mesh(SMALL_STL, cache_dir=tmp_path)
    whole = good.path.read_bytes()
    if tamper == "another mesh":
        changed = trimesh.creation.icosphere(subdivisions=1).export(file_type="glb")
    else:
        middle = len(whole) // 2 + 1  # in the binary chunk: the vertices and faces
        changed = whole[:middle] + bytes([whole[middle] ^ 0xFF]) + whole[middle + 1:]
    good.path.write_bytes(changed)
    assert mesh_problem_of(changed) is None  # it passes for a glTF binary file
    rebuilt = viewer_mesh(SMALL_STL, cache_dir=tmp_path)
    assert rebuilt.is_light and rebuilt.path.read_bytes() == whole
    assert [p.read_bytes() for p in tmp_path.iterdir()] == [whole]  # the tampered entry is gone


def test_an_unwritable_cache_falls_back_to_a_temporary_folder(tmp_path):
    blocker = tmp_path / "a file"
    blocker.write_text("not a folder")
    cache_dir = blocker / "cache"  # cannot be made, even by root
    light = viewer_mesh(VISUAL["finger.dae"], cache_dir=cache_dir)
    assert light.is_light and light.path.is_file() and not light.path.is_relative_to(blocker)
    assert light.path.read_bytes() == light_glb(VISUAL["finger.dae"])
    again = viewer_mesh(VISUAL["finger.dae"], cache_dir=cache_dir)
    assert again.path == light.path  # found in the fallback folder, not converted again


UNLOADABLE = {
    "empty.dae": b'<?xml version="1.0"?>\n<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema"/>\n',
    "index.obj": b"v 0 0 0\nv 1 0 0\nf 1 2 7\n",
    "nothing.stl": b"solid nothing\nendsolid nothing\n",
}


@pytest.mark.parametrize("name", sorted(UNLOADABLE))
def test_a_mesh_trimesh_cannot_convert_stays_the_original_with_a_reason(tmp_path, name):
    source = tmp_path / name
    source.write_bytes(UNLOADABLE[name])
    assert mesh_problem(source) is None  # the recording accepts it today
    light = viewer_mesh(source, cache_dir=tmp_path / "cache")
    assert not light.is_light
    assert light.path == source and source.read_bytes() == UNLOADABLE[name]
    assert light.reason.startswith(("trimesh cannot load it", "it holds no triangles"))
    # the cache keeps the failure alone (no light copy), and the next call reads it back
    assert [p.suffix for p in (tmp_path / "cache").iterdir()] == [".failed"]
    assert light.kept.read_text(encoding="utf-8") == light.reason and not light.known
    again = viewer_mesh(source, cache_dir=tmp_path / "cache")
    assert again == ViewerMesh(source, source, light.reason, kept=light.kept, known=True)


def test_a_kept_failure_is_tried_again_when_the_source_changes_or_the_entry_is_empty(tmp_path):
    source = tmp_path / "nothing.stl"
    source.write_bytes(UNLOADABLE["nothing.stl"])
    failed = viewer_mesh(source, cache_dir=tmp_path / "cache")
    failed.kept.write_text("")  # a damaged entry keeps no reason: convert again
    assert viewer_mesh(source, cache_dir=tmp_path / "cache") == failed
    source.write_bytes(SMALL_STL.read_bytes())  # now it converts: another key, no failure known
    light = viewer_mesh(source, cache_dir=tmp_path / "cache")
    assert light.is_light and light.kept is None and not light.known


def test_a_missing_file_stays_itself_with_a_reason(tmp_path):
    light = viewer_mesh(tmp_path / "gone.stl", cache_dir=tmp_path)
    assert light.path == tmp_path / "gone.stl"
    assert light.reason == "not readable (No such file or directory)"


def test_rerun_reads_the_light_copy_back(tmp_path, cache):
    light = viewer_mesh(VISUAL["link3.dae"], cache_dir=cache)
    rr.Asset3D(path=light.path)  # rerun accepts the file
    path = tmp_path / "mesh.rrd"
    rec = rr.RecordingStream("dawr_mj_viewer_meshes_test")
    rec.save(path)
    rec.log("link3", rr.Asset3D(path=light.path), static=True)
    rec.flush()
    rec.disconnect()
    (chunk,) = [c for c in RrdReader(path).stream() if c.entity_path == "/link3"]
    batch = chunk.to_record_batch()
    blob = batch.column("Asset3D:blob").to_pylist()[0][0]
    media = batch.column("Asset3D:media_type").to_pylist()[0][0]
    assert bytes(blob) == light.path.read_bytes()
    assert media == "model/gltf-binary"


def test_the_panda_arm_comes_to_about_a_megabyte(cache):
    visual = [m.path for m in mesh_files(PANDA) if m.path is not None and m.path.parent.name == "visual"]
    assert len(visual) == 11  # 8 links, the hand and two fingers (one file, counted twice)
    sizes = mesh_bytes(visual, cache_dir=cache)
    assert sizes.not_light == ()
    assert sizes.source_bytes == sum(p.stat().st_size for p in visual)
    assert sizes.viewer_bytes == sum(m.path.stat().st_size for m in sizes.meshes)
    assert 1.0e6 <= sizes.viewer_bytes <= 1.5e6 and sizes.source_bytes > 10e6


def test_the_cache_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("DAWR_MJ_CACHE", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "mine" / "viewer_meshes"
    monkeypatch.delenv("DAWR_MJ_CACHE")
    assert default_cache_dir() == tmp_path / "xdg" / "dawr_mj" / "viewer_meshes"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert default_cache_dir() == tmp_path / "home" / ".cache" / "dawr_mj" / "viewer_meshes"


def test_shading_splits_a_cube_at_its_edges_and_keeps_a_sphere_smooth():
    cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    vertices, faces, normals = shading_normals(cube.vertices, cube.faces, CREASE_ANGLE)
    assert len(vertices) == 24  # each corner once per side it bounds
    np.testing.assert_allclose(np.abs(normals).max(axis=1), 1.0)  # an axis each: flat sides
    np.testing.assert_allclose(vertices[faces], cube.vertices[cube.faces])  # the same triangles
    sphere = trimesh.creation.icosphere(subdivisions=3)  # neighbours meet at ~4 degrees
    vertices, faces, normals = shading_normals(sphere.vertices, sphere.faces, CREASE_ANGLE)
    assert len(vertices) == len(sphere.vertices)
    radial = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)
    assert np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", normals, radial), -1, 1))).max() < 1.0


TETRAHEDRON = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def test_an_obj_keeps_the_colour_its_material_file_gives_and_gets_none_without_one(tmp_path):
    (tmp_path / "red.mtl").write_text("newmtl red\nKd 1 0 0\n")
    (tmp_path / "red.obj").write_text("mtllib red.mtl\nusemtl red\n" + TETRAHEDRON)
    (tmp_path / "plain.obj").write_text(TETRAHEDRON)
    assert parts(light_glb(tmp_path / "red.obj")) == [((255, 0, 0, 255), 4)]
    assert parts(light_glb(tmp_path / "plain.obj")) == [(None, 4)]
