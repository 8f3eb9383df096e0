import xml.etree.ElementTree as ET

import pytest

from dawr_mj.robot.registry import known_robots
from dawr_mj.robot.urdf import UNBOUNDED, UrdfError, load_description


def test_geometry_is_dropped_and_continuous_joints_become_revolute():
    kinova = known_robots()["kinova"]
    robot = load_description(kinova.urdf)
    root = ET.fromstring(robot.xml)
    assert not list(root.iter("visual")) and not list(root.iter("collision")) and not list(root.iter("mesh"))
    assert "package://" not in robot.xml
    types = {j.get("name"): j.get("type") for j in root.findall("joint")}
    assert set(robot.continuous) == {"j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6"}
    for name in robot.continuous:
        assert types[name] == "revolute"
        limit = root.find(f"joint[@name='{name}']/limit")
        assert float(limit.get("lower")) == -UNBOUNDED and float(limit.get("upper")) == UNBOUNDED
    assert robot.effort == (40.0, 80.0, 40.0, 20.0, 20.0, 20.0)


def test_locked_joints_leave_the_controlled_list_in_tree_order():
    panda = known_robots()["panda"]
    robot = load_description(
        panda.urdf, locked={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0, "panda_joint3": 0.4}
    )
    assert robot.joints == (
        "panda_joint1",
        "panda_joint2",
        "panda_joint4",
        "panda_joint5",
        "panda_joint6",
        "panda_joint7",
    )
    assert dict(robot.locked)["panda_joint3"] == 0.4
    with pytest.raises(TypeError):
        robot.locked["panda_joint1"] = 0.0  # read-only


def test_an_unlocked_mimic_joint_is_refused():
    panda = known_robots()["panda"]
    with pytest.raises(
        UrdfError, match="'panda_finger_joint2' mimics 'panda_finger_joint1'; lock it"
    ) as info:
        load_description(panda.urdf, locked={})
    assert info.value.field == "locked"


def test_locking_an_unknown_joint_lists_the_movable_ones():
    panda = known_robots()["panda"]
    with pytest.raises(
        UrdfError, match=r"cannot lock wrist: not a movable joint; movable joints: panda_joint1, "
    ):
        load_description(
            panda.urdf, locked={"wrist": 0.0, "panda_finger_joint1": 0, "panda_finger_joint2": 0}
        )


def test_bad_files_are_refused(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        "<robot><joint name='j' type='floating'><parent link='a'/><child link='b'/></joint></robot>"
    )
    with pytest.raises(
        UrdfError, match="joint 'j' has type 'floating'; supported: revolute, prismatic, continuous, fixed"
    ):
        load_description(bad)
    bad.write_text("<robot><joint name='j' type='revolute'><parent link='a'/></joint></robot>")
    with pytest.raises(UrdfError, match="joint 'j' needs a <parent link> and a <child link>"):
        load_description(bad)
    bad.write_text("<robt/>")
    with pytest.raises(UrdfError, match="the root element is <robt>"):
        load_description(bad)
    bad.write_text("<robot>")
    with pytest.raises(UrdfError, match="not a readable URDF"):
        load_description(bad)
    bad.write_text("<robot name='r'><link name='a'/></robot>")
    with pytest.raises(UrdfError, match="no movable joint left to control"):
        load_description(bad)


def test_joints_are_in_tree_order_whatever_order_the_file_lists_them_in():
    so101 = known_robots()["so101"]
    robot = load_description(so101.urdf)
    assert robot.joints == (
        "shoulder_pan",
        "shoulder_lift",
        "elbow_flex",
        "wrist_flex",
        "wrist_roll",
        "gripper",
    )


def test_mujoco_extension_tags_are_removed(tmp_path):
    text = known_robots()["slider"].urdf.read_text()
    extension = '<mujoco><compiler balanceinertia="true" fusestatic="true"/></mujoco>'
    urdf = tmp_path / "slider.urdf"
    urdf.write_text(text.replace("</robot>", extension + "</robot>"))
    robot = load_description(urdf)
    assert "<mujoco" not in robot.xml and "balanceinertia" not in robot.xml


def test_a_locked_joint_named_like_a_link_is_renamed_for_pinocchio():
    so100 = known_robots()["so100"]
    robot = load_description(so100.urdf, locked={"gripper": 0.2})
    assert dict(robot.locked) == {"gripper.locked": 0.2} and "gripper" in robot.links
    assert "gripper" not in robot.joints
