<?xml version="1.0"?>
<!-- Three-link cylindrical arm, Lewis-Dawson-Abdallah Exercise 3.2-3 (Fig. 3.2.5), q = [theta h r]:
a column turning about the vertical (inertia J = 0.2 kg m^2 about its axis, 5 kg on the axis),
a carriage sliding up it (point mass m1 = 3.0 kg on the axis) and a hand sliding out radially
(point mass m2 = 2.0 kg at radius r). (2): M = diag(J + m2 r^2, m1 + m2, m2). -->
<robot name="three_link_cylindrical">
  <link name="base"/>
  <joint name="theta" type="revolute">
    <parent link="base"/>
    <child link="column"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="100" velocity="3"/>
  </joint>
  <link name="column">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
  </link>
  <joint name="h" type="prismatic">
    <parent link="column"/>
    <child link="carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.1" upper="1" effort="200" velocity="1"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="r" type="prismatic">
    <parent link="carriage"/>
    <child link="hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.1" upper="0.8" effort="200" velocity="1"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
