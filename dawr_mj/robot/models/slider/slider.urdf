<?xml version="1.0"?>
<!-- The paper's 1-DOF linear actuator (the "Skill-Assist" slider, ref. [21]):
     a 6.67 kg carriage on a horizontal prismatic joint along x. The joint's effort limit is the
     actuator's force limit of section 5 (100 N). The carriage's collision box has its +x face at
     x = q + 0.05 m, so a wall whose face stands at x = 0.05 m touches it at q = 0. -->
<robot name="skill_assist_slider">
  <link name="base"/>
  <link name="carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="6.67"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <geometry><box size="0.1 0.1 0.05"/></geometry>
    </visual>
    <collision>
      <geometry><box size="0.1 0.1 0.05"/></geometry>
    </collision>
  </link>
  <joint name="slider" type="prismatic">
    <parent link="base"/>
    <child link="carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="100" lower="-1.0" upper="1.0" velocity="10"/>
  </joint>
</robot>
