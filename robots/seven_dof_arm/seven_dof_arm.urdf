<?xml version="1.0"?>
<!-- A 7-joint arm for the dynamics benchmark and the property tests: KUKA LBR iiwa-like geometry
(standard DH, offsets 0.34, 0.40, 0.40, 0.126 m); masses, centres of mass and inertias are
plausible values of our choice, not a vendor's. -->
<robot name="seven_dof_arm">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705973" upper="2.96705973" effort="320" velocity="1.5"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0.12 0.31" rpy="-1.57079633 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.09" iyz="0.01" izz="0.02"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.34" rpy="-1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951" upper="2.0943951" effort="320" velocity="1.5"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.0003 -0.042 0.059" rpy="1.57079633 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.018" iyz="0.002" izz="0.044"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705973" upper="2.96705973" effort="176" velocity="1.7"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 -0.13 0.43" rpy="1.57079633 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.08" ixy="0" ixz="0" iyy="0.075" iyz="0.005" izz="0.01"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.4" rpy="1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951" upper="2.0943951" effort="176" velocity="1.3"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0.034 -0.067" rpy="-1.57079633 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.01" iyz="0.002" izz="0.029"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0" rpy="-1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705973" upper="2.96705973" effort="110" velocity="2.2"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0.0001 0.076 0.379" rpy="-1.57079633 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.018" iyz="0.001" izz="0.005"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.4" rpy="-1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951" upper="2.0943951" effort="40" velocity="2.3"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 -0.0004 0.0006" rpy="1.57079633 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.0036" iyz="0" izz="0.0047"/>
    </inertial>
  </link>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619" upper="3.05432619" effort="40" velocity="2.3"/>
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="0 0 0.146" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link7"/>
    <child link="tool"/>
    <origin xyz="0 0 0.126" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
