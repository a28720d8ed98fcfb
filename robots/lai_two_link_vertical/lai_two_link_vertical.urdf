<?xml version="1.0"?>
<!-- Two-link vertical arm of Lai, Ohkawa & Jin, "A new discrete-time robot model and its validity
test", Table 1: m = 3.0, 0.6 kg, l = 0.35, 0.28 m, inertia 0.262, 0.0313 (the table says
"kg-m"; we read kg m^2, about each centre of mass and the joint axis), viscous friction
0.2 N m s/rad per joint (URDF <dynamics damping>). The paper leaves out the centres of mass:
we put them at mid-link (lg = l/2) and say so. Angles from the horizontal +x in the vertical x-z
plane (axis 0 -1 0), as in the book's Example 3.2-2. The two inertia moments perpendicular to
the joint axis do not enter the planar dynamics; they are our choice (half of the axial one,
plus a little, so the tensor is physical). -->
<robot name="lai_two_link_vertical">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="50" velocity="10"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.132" ixy="0" ixz="0" iyy="0.262" iyz="0" izz="0.132"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="10"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.14 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.01575" ixy="0" ixz="0" iyy="0.0313" iyz="0" izz="0.01575"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.28 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
