"""Hostile and careless URDFs through the real CLI: files named as meshes that are none, bad numbers,
oversized trees, and what the C++ parsers print. Each is one line on stderr, exit 2 before the
simulation (or, for a mesh, one warning and nothing of the file in the recording)."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from dawr_mj.io.viewer_meshes import light_glb
from dawr_mj.robot.model import RobotModel
from dawr_mj.robot.urdf import RobotDescription, UrdfError, load_description
from dawr_mj.robot.urdf_checks import MAX_LINKS, MAX_URDF_BYTES
from tests.conftest import run_cli, two_link_urdf
from tests.io.recording.test_recording import read_entities


def _stl(header: bytes) -> bytes:
    """A binary STL of one triangle whose 80-byte header holds `header`."""
    triangle = np.array([0, 0, 1, 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0], dtype="<f4").tobytes()
    return header.ljust(80, b"\0") + (1).to_bytes(4, "little") + triangle + b"\0\0"


def _scenario(folder: Path, urdf: Path) -> Path:
    """A 0.05 s step of the two-link arm `urdf`, one compensator."""
    doc = {
        "name": "hostile",
        "duration": 0.05,
        "robot": {"urdf": str(urdf)},
        "plant": {"timestep": 0.002, "friction": {"law": "none"}},
        "controller": {"gains": {"level": "acceleration", "kp": 400.0, "kd": 40.0, "ki": 800.0}},
        "reference": {"step": [0.5, 0.3]},
        "compensators": ["none"],
    }
    path = folder / "hostile.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _refused(result, out: Path) -> str:
    """The one error line of a run refused with exit 2, nothing written to `out`."""
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert not out.exists() or not any(out.iterdir())
    return lines[0]


# --- class 3: files that are no mesh never reach the recording --------------------------------


def _visual(uri: str) -> str:
    return f'<visual><geometry><mesh filename="{uri}"/></geometry></visual>'


@pytest.mark.slow
def test_files_that_are_no_mesh_or_lie_outside_their_package_are_left_out_of_the_recording(tmp_path):
    """Four decoys on the forearm (a text file named .stl, an OBJ-named system-like file given by
    file://, a valid STL reached by package:// with a '..' out of the package, and a valid STL
    reached through a link out of the package): one warning each, no Asset3D for the forearm and
    none of their bytes in the .rrd; the upper arm's real mesh is still embedded."""
    package = tmp_path / "two_link_description"
    (package / "urdf").mkdir(parents=True)
    (package / "meshes").mkdir()
    (package / "meshes" / "upper.stl").write_bytes(_stl(b"GENUINE_UPPER_MESH"))
    (package / "meshes" / "text.stl").write_text("DECOY_TEXT_STL private notes\n")
    (tmp_path / "notes.obj").write_text("DECOY_FILE_URI root:x:0:0\n")
    (tmp_path / "outside.stl").write_bytes(_stl(b"DECOY_DOTDOT"))
    (tmp_path / "linked.stl").write_bytes(_stl(b"DECOY_SYMLINK"))
    (package / "meshes" / "link.stl").symlink_to(tmp_path / "linked.stl")
    decoys = [
        "package://two_link_description/meshes/text.stl",
        f"file://{tmp_path / 'notes.obj'}",
        "package://two_link_description/../outside.stl",
        "package://two_link_description/meshes/link.stl",
    ]
    urdf = package / "urdf" / "two_link.urdf"
    urdf.write_text(two_link_urdf(
        upper=_visual("package://two_link_description/meshes/upper.stl"),
        fore="".join(_visual(uri) for uri in decoys),
    ))
    out = tmp_path / "out"
    result = run_cli("run", str(_scenario(tmp_path, urdf)), "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    warnings = [line for line in result.stderr.splitlines() if line.startswith("warning: ")]
    assert len(warnings) == 4 and len(result.stderr.splitlines()) == 4, result.stderr
    for line, uri in zip(warnings, decoys, strict=True):
        assert line.startswith(f"warning: {urdf}: link 'fore': mesh '{uri}' ")
        assert line.endswith("the recording shows the link without it") or "robot.mesh_dirs" in line
    assert "names " + str(package / "meshes" / "text.stl") + ", not a valid STL file" in warnings[0]
    assert "not a valid OBJ file (line 1 is not an OBJ statement)" in warnings[1]
    assert "DECOY" not in result.stderr  # a decoy's content is not repeated either
    assert "leads out of its package folder" in warnings[2]
    assert "not found" in warnings[3]
    recording = out / "recording.rrd"
    data = recording.read_bytes()
    for marker in (b"DECOY_TEXT_STL", b"DECOY_FILE_URI", b"DECOY_DOTDOT", b"DECOY_SYMLINK"):
        assert marker not in data
    entities = read_entities(recording)
    meshes = sorted(e for e in entities if "Asset3D:blob" in entities[e]["static"])
    assert meshes == ["/none/two_link/visual_geometries/upper/visual_0",
                      "/unsaturated/two_link/visual_geometries/upper/visual_0"]
    genuine = light_glb(package / "meshes" / "upper.stl")  # the viewer gets the mesh's light copy
    for entity in meshes:
        assert bytes(entities[entity]["static"]["Asset3D:blob"][0]) == genuine


# --- class 4: bad numbers are one line before the simulation -----------------------------------

FORE_MESH = '<visual><geometry><mesh filename="fore.stl" scale="0.001 0.001 0.001"/></geometry></visual>'


@pytest.mark.slow
@pytest.mark.parametrize(
    ("old", "new", "element", "value"),
    [
        ('effort="10"', 'effort="ten"', "joint 'elbow' <limit effort>", "'ten'"),
        ('scale="0.001 0.001 0.001"', 'scale="a b c"', "link 'fore' <visual><geometry><mesh scale>",
         "'a b c'"),
        ('<origin xyz="0 0 0.3"/>', '<origin xyz="0 0.3"/>', "joint 'elbow' <origin xyz>", "'0 0.3'"),
        ('<mass value="1.0"/>', '<mass value="-1.0"/>', "link 'fore' <inertial><mass value>", "'-1.0'"),
    ],
)
def test_a_bad_number_is_refused_in_one_line_before_the_run(tmp_path, old, new, element, value):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(two_link_urdf(fore=FORE_MESH).replace(old, new, 1))
    (tmp_path / "fore.stl").write_bytes(_stl(b"fore"))
    out = tmp_path / "out"
    line = _refused(run_cli("run", str(_scenario(tmp_path, urdf)), "--out", str(out)), out)
    assert f"{urdf}: {element}: got {value}; " in line
    assert "hostile.yaml: field 'robot.urdf'" in line


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('ixx="0.005"', 'ixx="nan"', "link 'fore' <inertial><inertia ixx>: got 'nan'; a finite number >= 0"),
        ('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>', "joint 'shoulder' <axis xyz>: got '0 0 0'; 3 finite"),
        ('velocity="5"', 'velocity="inf"', "joint 'shoulder' <limit velocity>: got 'inf'"),
        ('effort="30" ', "", "joint 'shoulder' <limit effort>: missing"),
        ('<limit effort="30" lower="-3" upper="3" velocity="5"/>', "",
         "joint 'shoulder' (revolute) needs a <limit"),
        ('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/><dynamics damping="-1"/>',
         "joint 'shoulder' <dynamics damping>: got '-1'; a finite number >= 0"),
        ('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/><mimic joint="elbow" multiplier="x"/>',
         "joint 'shoulder' <mimic multiplier>: got 'x'"),
        ('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/><axis xyz="1 0 0"/>', "joint 'shoulder' has 2 <axis>"),
        ('<link name="tool">', '<link name="fore"/><link name="tool">', "link 'fore' is defined twice"),
        ('<child link="fore"/>', '<child link="upper"/>', "link 'upper' is the child of joints"),
        ('<parent link="fore"/>', '<parent link="nowhere"/>', "joint 'flange' <parent link>: got 'nowhere'"),
        ('<robot name="two_link">', "<robot>", "<robot name>: missing"),
        ("</robot>", '<link name="stray"/></robot>', "one root link (a link no joint moves) is needed"),
        (FORE_MESH, '<visual><geometry><cylinder radius="0.1"/></geometry></visual>',
         "link 'fore' <visual><geometry><cylinder length>: missing"),
        (FORE_MESH, "<visual><origin/></visual>", "link 'fore' <visual> <geometry>: got nothing"),
    ],
)
def test_every_attribute_the_parsers_read_is_checked(tmp_path, old, new, message):
    urdf = tmp_path / "arm.urdf"
    text = two_link_urdf(fore=FORE_MESH)
    assert old in text
    urdf.write_text(text.replace(old, new, 1))
    with pytest.raises(UrdfError) as refused:
        load_description(urdf)
    assert str(refused.value).startswith(f"{urdf}: ") and message in str(refused.value)
    assert "\n" not in str(refused.value)


# --- class 5: oversized URDFs are refused before parsing ---------------------------------------


def _chain(links: int) -> str:
    """A URDF chain of `links` links joined by revolute joints."""
    body = "".join(
        f'<link name="l{i}"><inertial><mass value="1"/>'
        f'<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
        for i in range(links)
    )
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>'
        '<limit effort="10" lower="-1" upper="1" velocity="1"/></joint>'
        for i in range(1, links)
    )
    return f'<robot name="chain">{body}{joints}</robot>'


def test_a_thousand_link_chain_is_refused_at_once(tmp_path):
    """A 1000-link chain (~180 kB) would make Pinocchio ask for > 23 GB: refused by its link count."""
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(_chain(1000))
    out = tmp_path / "out"
    line = _refused(run_cli("run", str(_scenario(tmp_path, urdf)), "--out", str(out), timeout=60), out)
    assert f"{urdf}: 1000 links; at most {MAX_LINKS}" in line


def test_an_oversized_file_is_refused_before_it_is_read(tmp_path):
    urdf = tmp_path / "big.urdf"
    urdf.write_text(two_link_urdf().replace("</robot>", "<!--" + "x" * MAX_URDF_BYTES + "--></robot>"))
    out = tmp_path / "out"
    line = _refused(run_cli("run", str(_scenario(tmp_path, urdf)), "--out", str(out), timeout=60), out)
    assert f"{urdf}: {urdf.stat().st_size} bytes; a URDF of at most {MAX_URDF_BYTES} bytes (4 MiB)" in line


# --- class 12: what the C++ parsers print becomes one line -------------------------------------

ZERO_INERTIA = '<mass value="0"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'


def test_mujoco_s_multi_line_refusal_is_one_line_naming_the_element(tmp_path):
    """A massless moving link: MuJoCo's compile error (two lines) becomes one, naming the link."""
    text = two_link_urdf()
    text = text.replace('<mass value="1.0"/>\n      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0"'
                        ' izz="0.001"/>', ZERO_INERTIA)
    text = text.replace('<mass value="0.1"/>\n      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0"'
                        ' izz="1e-4"/>', ZERO_INERTIA)
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(text)
    out = tmp_path / "out"
    line = _refused(run_cli("run", str(_scenario(tmp_path, urdf)), "--out", str(out)), out)
    assert (f"{urdf}: MuJoCo: mass and inertia of moving bodies must be larger than mjMINVAL; "
            "Element name 'fore'") in line


def _unchecked(xml: str) -> RobotDescription:
    """A description whose text skipped `load_description`'s checks: it reaches urdfdom as is."""
    return RobotDescription(path=Path("arm.urdf"), xml=xml, joints=("shoulder", "elbow"))


def test_urdfdom_s_error_lines_on_fd_2_become_the_exception_s_one_line(capfd):
    with pytest.raises(ValueError) as refused:
        RobotModel(_unchecked(two_link_urdf().replace('effort="10"', 'effort="nan"')))
    assert str(refused.value) == (
        "arm.urdf: Pinocchio's URDF parser: joint [elbow]: effort value (nan) is not a valid float; "
        "Could not parse limit element for joint [elbow]; joint xml is not initialized correctly; "
        "The XML stream does not contain a valid URDF model."
    )
    assert capfd.readouterr().err == ""


def test_urdfdom_s_complaint_on_a_model_it_still_builds_is_one_warning_line(capfd, tmp_path):
    """urdfdom skips a link's unparsable inertial and Pinocchio builds the model without it: that
    is said once, as one line (the checks of `load_description` refuse such a file first)."""
    xml = two_link_urdf().replace('<mass value="0.1"/>', '<mass value="heavy"/>')
    RobotModel(_unchecked(xml))
    RobotModel(_unchecked(xml))
    assert capfd.readouterr().err == (
        "warning: arm.urdf: Pinocchio's URDF parser: Inertial: mass [heavy] is not a float; "
        "Could not parse inertial element for Link [tool]\n"
    )
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(xml)
    with pytest.raises(UrdfError, match=r"link 'tool' <inertial><mass value>: got 'heavy'"):
        load_description(urdf)
