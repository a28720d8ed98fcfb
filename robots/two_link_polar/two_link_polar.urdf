<?xml version="1.0"?>
<!-- Two-link polar (RP) arm, Lewis-Dawson-Abdallah Example 3.2-1 (Fig. 3.2.3): joint 1 turns the arm
in the vertical x-z plane (theta from the horizontal +x, axis 0 -1 0), joint 2 slides the point
mass m = 2.0 kg out to radius r in [0.1, 1] m. The book's arm has no other inertia; ours adds
J = 0.05 kg m^2 about the joint-1 axis (mass 0.5 kg on the axis), so M = diag(J + m r^2, m)
stays positive definite at r = 0; the closed form used in tests adds J to m11 of (11). -->
<robot name="two_link_polar">
  <link name="base"/>
  <joint name="theta" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="100" velocity="5"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <joint name="r" type="prismatic">
    <parent link="arm"/>
    <child link="mass"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.1" upper="1" effort="200" velocity="2"/>
  </joint>
  <link name="mass">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
