"""URDFs laid out as other projects ship them, through the real `dawr-mj run`: meshes found beside,
below and above the URDF or in `robot.mesh_dirs`, and a missing mesh that warns without stopping
the run."""

import json

import numpy as np
import pytest
import yaml

from dawr_mj.io.viewer_meshes import light_glb
from tests.conftest import run_cli, two_link_urdf
from tests.io.recording.test_recording import read_entities, series

# A thin tetrahedron 0.3 m long as ASCII STL (the forearm) and as OBJ (the upper arm).
_TETRA = [(-0.02, -0.02, 0.0), (0.02, -0.02, 0.0), (0.0, 0.02, 0.0), (0.0, 0.0, 0.3)]
_FACES = [(0, 2, 1), (0, 1, 3), (1, 2, 3), (2, 0, 3)]
FORE_STL = "solid fore\n" + "".join(
    "facet normal 0 0 0\n outer loop\n"
    + "".join(f"  vertex {x:g} {y:g} {z:g}\n" for x, y, z in (_TETRA[i] for i in face))
    + " endloop\nendfacet\n"
    for face in _FACES
) + "endsolid fore\n"
UPPER_OBJ = "".join(f"v {x:g} {y:g} {z:g}\n" for x, y, z in _TETRA) + "".join(
    f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in _FACES
)
RUNS = ("none", "daw", "unsaturated")


def _scenario(folder, urdf, **robot) -> dict:
    doc = {
        "name": "layout",
        "duration": 0.1,
        "robot": {"urdf": str(urdf), "initial_q": [0.2, -0.4], **robot},
        "plant": {"timestep": 0.002, "friction": {"law": "none"}},
        "controller": {"gains": {"level": "acceleration", "kp": 400.0, "kd": 40.0, "ki": 800.0}},
        "reference": {"step": [0.5, 0.3]},
        # within what the elbow's 10 N m can hold: no setup warning among the mesh warnings
        "disturbances": [{"joint": "elbow", "value": 8.0, "start": 0.02, "end": 0.06}],
    }
    path = folder / "scenario.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _arm(urdf, *, upper: str, fore: str):
    """The two-link arm with each link's mesh named `upper`, `fore` as its visual and collision."""

    def shapes(uri):
        return "".join(f'<{tag}><geometry><mesh filename="{uri}"/></geometry></{tag}>'
                       for tag in ("visual", "collision"))

    urdf.parent.mkdir(parents=True, exist_ok=True)
    urdf.write_text(two_link_urdf(upper=shapes(upper), fore=shapes(fore)))
    return urdf


def _meshes(folder):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "upper.obj").write_text(UPPER_OBJ)
    (folder / "fore.stl").write_text(FORE_STL)


def _run(tmp_path, scenario):
    out = tmp_path / "out"
    proc = run_cli("run", str(scenario), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return proc, out


def _mesh_blobs(entities) -> dict[str, bytes]:
    return {e: bytes(entities[e]["static"]["Asset3D:blob"][0]) for e in entities
            if "Asset3D:blob" in entities[e]["static"]}


# (URDF path, upper arm's URI, where its OBJ is, forearm's URI, where its STL is, robot fields), all
# relative to the test's folder. Each run checks two layouts, one per link.
LAYOUTS = {
    # a plain `meshes/` folder beside the URDF named as a package, and the package folder beside
    # the URDF (pybullet_data's xArm6: xarm/xarm6_robot.urdf, xarm/xarm_description/meshes/...)
    "beside": ("robot/arm.urdf", "package://meshes/upper.obj", "robot/meshes",
               "package://some_description/meshes/fore.stl", "robot/some_description/meshes", {}),
    # the ROS layout (the URDF inside its package) and a package two levels below the URDF
    "above_and_below": ("robot/urdf/arm.urdf", "package://robot/meshes/upper.obj", "robot/meshes",
                        "package://some_description/meshes/fore.stl",
                        "robot/urdf/third_party/some_description/meshes", {}),
    # elsewhere, named by the scenario (relative to the scenario file): as DIR/PKG/rest and DIR/rest
    "mesh_dirs": ("robot/arm.urdf", "package://elsewhere_description/upper.obj",
                  "assets/elsewhere_description", "package://other_description/meshes/fore.stl",
                  "assets/meshes", {"mesh_dirs": ["assets"]}),
}


@pytest.mark.slow
@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_meshes_of_other_projects_layouts_reach_the_recording(tmp_path, layout):
    urdf, upper, upper_dir, fore, fore_dir, robot = LAYOUTS[layout]
    urdf = _arm(tmp_path / urdf, upper=upper, fore=fore)
    (tmp_path / upper_dir).mkdir(parents=True, exist_ok=True)
    (tmp_path / upper_dir / "upper.obj").write_text(UPPER_OBJ)
    (tmp_path / fore_dir).mkdir(parents=True, exist_ok=True)
    (tmp_path / fore_dir / "fore.stl").write_text(FORE_STL)
    proc, out = _run(tmp_path, _scenario(tmp_path, urdf, **robot))
    assert "warning:" not in proc.stderr and "not found" not in proc.stderr
    assert "Failed to read" not in proc.stderr  # rerun's URDF loader found every file too
    blobs = _mesh_blobs(read_entities(out / "recording.rrd"))
    # the visuals only (the collision shapes repeat them), each as its light glTF copy
    upper_glb = light_glb(tmp_path / upper_dir / "upper.obj")
    fore_glb = light_glb(tmp_path / fore_dir / "fore.stl")
    expected = {}
    for run in RUNS:
        expected[f"/{run}/two_link/visual_geometries/upper/visual_0"] = upper_glb
        expected[f"/{run}/two_link/visual_geometries/fore/visual_0"] = fore_glb
    assert blobs == expected


@pytest.mark.slow
def test_a_missing_mesh_warns_once_and_the_run_goes_on_without_it(tmp_path):
    """The fore link's mesh (visual and collision, one URI) is not there: one warning line, the run
    is the one it would be with the mesh (the plant reads no meshes), and the recording has the
    upper arm's mesh, every joint's motion and the end-effector path but no forearm geometry."""
    whole = _arm(tmp_path / "whole" / "arm.urdf", upper="package://meshes/upper.obj",
                 fore="package://meshes/fore.stl")
    _meshes(tmp_path / "whole" / "meshes")
    _, whole_out = _run(tmp_path / "whole", _scenario(tmp_path / "whole", whole))

    folder = tmp_path / "broken"
    urdf = _arm(folder / "arm.urdf", upper="package://meshes/upper.obj",
                fore="package://two_link_description/meshes/fore.stl")
    _meshes(folder / "meshes")
    (folder / "meshes" / "fore.stl").unlink()
    proc, out = _run(folder, _scenario(folder, urdf))

    warnings = [line for line in proc.stderr.splitlines() if "warning:" in line]
    assert warnings == [
        f"warning: {urdf}: link 'fore': mesh 'package://two_link_description/meshes/fore.stl' not found "
        f"(looked for meshes/fore.stl in a folder named two_link_description beside {folder}, up to 3 "
        "levels below it, or above it); the recording shows the link without it (robot.mesh_dirs names "
        "more folders to look in)"
    ]
    assert "Failed to read" not in proc.stderr and "Could not resolve" not in proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics == json.loads((whole_out / "metrics.json").read_text())
    assert set(metrics["compensators"]) == {"none", "daw"}

    entities = read_entities(out / "recording.rrd")
    assert set(_mesh_blobs(entities)) == {f"/{run}/two_link/visual_geometries/upper/visual_0" for run in RUNS}
    for run in RUNS:
        assert not [e for e in entities if e.startswith(f"/{run}/two_link/visual_geometries/fore")]
        for joint in ("shoulder", "elbow"):
            # the 3D scene (every 4 ms, a joint sent again once it moved): the rotation by q about y
            times, q = series(entities, f"{run}/{joint}/q")  # thinned: the line through it is q
            child = f"{run}/upper" if joint == "shoulder" else f"{run}/fore"  # the arm's joints: one entity
            every = entities[f"/{run}/scene/joints"]["rows"]
            rows = [r for r in every if r["Transform3D:child_frame"] == [child]]
            at = np.array([r["time"] for r in rows])
            assert len(rows) > 20 and np.all(at % 4_000_000 == 0)
            quat = np.array([r["Transform3D:quaternion"][0] for r in rows])  # x y z w
            q_at = np.interp(at, times, q)
            np.testing.assert_allclose(quat[:, 1], np.sin(q_at / 2), atol=1e-4 * np.ptp(q) + 1e-6)
        assert len(entities[f"/{run}/scene/end_effector"]["rows"]) > 20
        assert entities[f"/{run}/scene/end_effector"]["static"]["LineStrips3D:strips"]
    info = entities["/info"]["static"]["TextDocument:text"][0]
    missing = "`package://two_link_description/meshes/fore.stl` (link fore)"
    assert f"Meshes not found, left out of the 3D view: {missing}." in info


@pytest.mark.slow
def test_mesh_dirs_that_do_not_exist_are_refused(tmp_path):
    urdf = _arm(tmp_path / "arm.urdf", upper="meshes/upper.obj", fore="meshes/fore.stl")
    proc = run_cli("run", str(_scenario(tmp_path, urdf, mesh_dirs=["assets"])), "--no-rerun",
                   "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr == (
        f"error: {tmp_path / 'scenario.yaml'}: field 'robot.mesh_dirs.0': got 'assets'; an existing folder "
        f"(looked for {tmp_path / 'assets'})\n"
    )
