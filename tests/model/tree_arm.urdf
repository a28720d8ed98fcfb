<?xml version="1.0"?>
<!-- Test fixture: a tree (torso with two arms and a head) exercising what the shipped chains do
     not: branches, fixed joints inside the tree (merged into their parent body), a slanted
     joint axis (general Rodrigues path), a prismatic joint between revolutes, rotated inertial
     frames and products of inertia. Numbers are arbitrary but physical. -->
<robot name="tree_arm">
  <link name="base"/>
  <joint name="waist" type="revolute">
    <parent link="base"/><child link="torso"/>
    <origin xyz="0 0 0.5" rpy="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="100" velocity="2"/>
  </joint>
  <link name="torso">
    <inertial><origin xyz="0.02 0 0.2" rpy="0.1 0.2 0.3"/><mass value="8"/>
      <inertia ixx="0.3" ixy="0.01" ixz="-0.02" iyy="0.25" iyz="0.015" izz="0.12"/></inertial>
  </link>
  <joint name="torso_plate_fixed" type="fixed">
    <parent link="torso"/><child link="plate"/><origin xyz="0 0 0.4" rpy="0.5 0 0"/>
  </joint>
  <link name="plate">
    <inertial><origin xyz="0 0.05 0" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0.001" izz="0.015"/></inertial>
  </link>
  <joint name="l_shoulder" type="revolute">
    <parent link="plate"/><child link="l_upper"/>
    <origin xyz="0 0.2 0" rpy="0 0.2 0"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
  <link name="l_upper">
    <inertial><origin xyz="0.15 0 0" rpy="0 1.0 0"/><mass value="2"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="l_slide" type="prismatic">
    <parent link="l_upper"/><child link="l_fore"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="50" velocity="1"/>
  </joint>
  <link name="l_fore">
    <inertial><origin xyz="0.1 0.01 0" rpy="0.3 0 0"/><mass value="1.2"/>
      <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.008" iyz="0" izz="0.008"/></inertial>
  </link>
  <joint name="l_wrist" type="continuous">
    <parent link="l_fore"/><child link="l_hand"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="l_hand">
    <inertial><origin xyz="0.03 0 0" rpy="0 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0006"/></inertial>
  </link>
  <joint name="r_shoulder" type="revolute">
    <parent link="plate"/><child link="r_upper"/>
    <origin xyz="0 -0.2 0" rpy="0 -0.2 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
  <link name="r_upper">
    <inertial><origin xyz="0.15 0 0" rpy="0 0 0"/><mass value="2"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="r_elbow" type="revolute">
    <parent link="r_upper"/><child link="r_fore"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 0 -1"/>
    <limit lower="-2" upper="2" effort="30" velocity="3"/>
  </joint>
  <link name="r_fore">
    <inertial><origin xyz="0.12 0 0" rpy="0 0 0"/><mass value="1.1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.007" iyz="0" izz="0.007"/></inertial>
  </link>
  <joint name="r_tool_fixed" type="fixed">
    <parent link="r_fore"/><child link="r_tool"/><origin xyz="0.25 0 0" rpy="0 0 1.0"/>
  </joint>
  <link name="r_tool">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="neck" type="revolute">
    <parent link="plate"/><child link="head"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="3"/>
  </joint>
  <link name="head">
    <inertial><origin xyz="0 0 0.08" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.003"/></inertial>
  </link>
</robot>
