"""Property: whatever a URDF holds, building the robot from it (description, MuJoCo plant,
Pinocchio model, parity: what `dawr-mj run` does before simulating) either succeeds or raises the
project's own errors, as one line, with nothing else on stderr; and a URDF that builds is one
rerun's URDF loader takes too (the recording, written after the simulation, cannot fail on it).

The shipped slider (dawr_mj/robot/models/slider) is the seed, with the optional elements it lacks added
(joint dynamics, safety controller, calibration, a fixed tool link with a mesh and a material), so
that the mutations reach every kind of attribute: values made non-numeric, NaN, infinite,
negative, huge, empty or of the wrong count, attributes deleted, elements duplicated or deleted.
"""

import copy
import random
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rerun.urdf import UrdfTree

from dawr_mj.builders.experiment import build
from dawr_mj.errors import DawrError
from dawr_mj.io.recording.viewer_urdf import viewer_urdf
from dawr_mj.robot.registry import known_robots
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import paper_document

TOOL = """
  <link name="tool">
    <inertial><origin xyz="0 0 0.01" rpy="0 0 0"/><mass value="0.1"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="tool.stl" scale="1 1 1"/></geometry>
      <material name="red"><color rgba="1 0 0 1"/></material></visual>
    <collision><geometry><cylinder radius="0.01" length="0.05"/></geometry></collision>
  </link>
  <joint name="flange" type="fixed">
    <parent link="carriage"/><child link="tool"/><origin xyz="0.05 0 0" rpy="0 0 0"/>
  </joint>
"""
JOINT_EXTRAS = (
    '<dynamics damping="0.1" friction="0.2"/>'
    '<safety_controller soft_lower_limit="-0.9" soft_upper_limit="0.9" k_position="10" k_velocity="1"/>'
    '<calibration rising="0.0"/>'
)
SEED = (
    known_robots()["slider"].urdf.read_text()
    .replace("</robot>", TOOL + "</robot>")
    .replace('velocity="10"/>', 'velocity="10"/>' + JOINT_EXTRAS)
)
STL = b"\0" * 80 + (1).to_bytes(4, "little") + b"\0" * 50  # one (degenerate) triangle

BAD_VALUES = ["abc", "nan", "inf", "-inf", "", "1e308", "-1e308", "1e30", "-1", "-0.5", "0", "1 2", "1 2 3 4",
              "0 0 0", "1,2,3", "0x10", "NaN NaN NaN"]


def _mutate(root: ET.Element, rng: random.Random, kind: str, value: str) -> None:
    """One mutation of `kind` on a random element of `root` (drawn by `rng`)."""
    elements = [e for e in root.iter() if e is not root]
    element = rng.choice(elements)
    parent = next(p for p in root.iter() if element in list(p))
    if kind == "delete element":
        parent.remove(element)
    elif kind == "duplicate element":
        parent.insert(list(parent).index(element), copy.deepcopy(element))
    elif element.attrib:
        attribute = rng.choice(sorted(element.attrib))
        if kind == "delete attribute":
            del element.attrib[attribute]
        elif kind == "negate":
            element.set(attribute, " ".join(f"-{v}" for v in element.get(attribute).split()))
        elif kind == "drop a number":
            element.set(attribute, " ".join(element.get(attribute).split()[1:]))
        else:
            element.set(attribute, value)


mutation = st.tuples(
    st.sampled_from(["delete element", "duplicate element", "delete attribute", "negate", "drop a number",
                     "set", "set", "set"]),
    st.sampled_from(BAD_VALUES),
)


@settings(
    max_examples=120, derandomize=True, deadline=None, database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(mutations=st.lists(mutation, min_size=1, max_size=3), seed=st.integers(0, 2**32 - 1))
def test_a_mutated_urdf_builds_or_is_refused_in_one_line(capfd, mutations, seed):
    rng = random.Random(seed)
    root = ET.fromstring(SEED)
    for kind, value in mutations:
        _mutate(root, rng, kind, value)
    with tempfile.TemporaryDirectory() as folder:
        urdf = Path(folder) / "slider.urdf"
        urdf.write_text(ET.tostring(root, encoding="unicode"))
        (Path(folder) / "tool.stl").write_bytes(STL)
        doc = paper_document()
        doc["robot"]["urdf"] = str(urdf)
        try:
            build(validate_scenario(doc, file="fuzz.yaml"))
        except DawrError as exc:
            assert "\n" not in str(exc), str(exc)
            assert str(urdf) in str(exc) or "fuzz.yaml" in str(exc)
        else:
            with viewer_urdf(urdf, None) as copy_for_rerun:  # what the recording hands the loader
                UrdfTree.from_file_path(copy_for_rerun, entity_path_prefix="fuzz")
        err = capfd.readouterr().err
        assert len(err.splitlines()) <= 1, err
        assert "at line" not in err and "Traceback" not in err, err
