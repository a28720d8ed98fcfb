<?xml version="1.0"?>
<!-- PUMA 560, Lewis-Dawson-Abdallah Appendix C.3 [Armstrong, Khatib & Burdick 1986]. Kinematics
(standard DH, Paul & Zhang) and link masses, centres of mass and inertias of links 2-6 are
Armstrong's as tabulated in Corke's Robotics Toolbox (puma560.m), except Izz3: Armstrong's
0.0125 kg m^2 violates the triangle inequality (Iyy3 0.086 > Ixx3 0.066 + Izz3), which no rigid
body can, so the model refuses it; we use 0.020, the smallest physical value. Link 1: Armstrong give only
Izz1 = 0.35 kg m^2 about the joint axis; its mass (10 kg, on the axis) and its other two moments
(0.2 kg m^2) do not enter the dynamics and are our choice. Armstrong's effective motor
inertias (1.14, 4.71, 0.827, 0.2, 0.179, 0.193 kg m^2, joint side) are not in the URDF: they
belong to the controller config (gear ratio, rotor inertia); see README.md. -->
<robot name="puma560">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7925268" upper="2.7925268" effort="97.6" velocity="8"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.35" iyz="0" izz="0.2"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.92699082" upper="0.785398163" effort="186.4" velocity="8"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.068 0.006 0.2275" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4318 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398163" upper="3.92699082" effort="89.4" velocity="8"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.07 0.16415" rpy="-1.57079633 0 0"/>
      <mass value="4.8"/>
      <inertia ixx="0.066" ixy="0" ixz="0" iyy="0.086" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.91986218" upper="2.96705973" effort="24.2" velocity="10"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 1.16341446e-18 0.4508" rpy="1.57079633 0 0"/>
      <mass value="0.82"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0018"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.4318" rpy="1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.74532925" upper="1.74532925" effort="20.1" velocity="10"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0" rpy="-1.57079633 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0" rpy="-1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.64257581" upper="4.64257581" effort="21.3" velocity="10"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.032" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="4e-05"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link6"/>
    <child link="tool"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
