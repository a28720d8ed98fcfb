<?xml version="1.0"?>
<!-- SCARA arm, Lewis-Dawson-Abdallah Appendix C.1 (AdeptOne/AdeptTwo layout), q = [q1 q2 q3 q4]:
two revolute joints about vertical axes (links L1 = 0.425 m, L2 = 0.375 m, centres of mass at
mid-link), a prismatic quill q3 (positive up, so n3 = (m3 + m4) g) and the tool roll q4, all axes
parallel to +z. The book gives symbols only; masses m = 12.0, 8.0, 2.0, 1.0 kg and
Izz = 0.25, 0.12, 0.008, 0.004 kg m^2 (about each centre of mass) are our choice. -->
<robot name="scara">
  <link name="base"/>
  <joint name="q1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.877" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="200" velocity="3"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.2125 0 0" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.25" iyz="0" izz="0.25"/>
    </inertial>
  </link>
  <joint name="q2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="100" velocity="3"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.1875 0 0" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.0024" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.12"/>
    </inertial>
  </link>
  <joint name="q3" type="prismatic">
    <parent link="link2"/>
    <child link="quill"/>
    <origin xyz="0.375 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.2" upper="0" effort="300" velocity="1"/>
  </joint>
  <link name="quill">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <joint name="q4" type="revolute">
    <parent link="quill"/>
    <child link="tool"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="20" velocity="6"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/>
    </inertial>
  </link>
</robot>
