<?xml version="1.0"?>
<!-- Stanford manipulator, Lewis-Dawson-Abdallah Appendix C.2 [Bejczy 1974], [Paul 1981]: RRPRRR,
standard DH as in Corke's Robotics Toolbox (stanford.m), masses 9.29, 5.01, 4.25, 1.08, 0.63,
0.51 kg (links 3-6 sum to 6.47 kg: the 6.47 of the book's m12, m13, n3) and inertias from the same
table. The centres of mass of links 2, 3, 5, 6 are printed there as -1.054, -6.447, 0.566,
1.554 (not metres); we read them as decimetres (0.1054 m, 0.6447 m, ...): link 3's 0.6447 m
times 4.25 kg is the 2.74 kg m of the book's -5.47995 d3 = -2 (6.47) (0.4235) d3. Link 3's 2.51
kg m^2 is taken about the frame origin (0.7435 about the centre of mass), as C.2's m22 requires
(see tools/model/make_robots.py). Izz5 (printed 0) is
our 0.003 kg m^2 so the tensor is physical. Motor inertias (0.953, 2.193, 0.782, 0.106, 0.097,
0.020 kg m^2, direct drive) belong to the controller config. -->
<robot name="stanford">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705973" upper="2.96705973" effort="100" velocity="3"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 -0.1105 0.3945" rpy="-1.57079633 0 0"/>
      <mass value="9.29"/>
      <inertia ixx="0.276" ixy="0" ixz="0" iyy="0.255" iyz="0" izz="0.071"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.412" rpy="-1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705973" upper="2.96705973" effort="100" velocity="3"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 -6.45388863e-18 0.0486" rpy="1.57079633 0 0"/>
      <mass value="5.01"/>
      <inertia ixx="0.108" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="joint3" type="prismatic">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.154" rpy="0.785398163 1.57079633 -0.785398163"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.3048" upper="2.7432" effort="300" velocity="1"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.0203 0 -0.6447" rpy="0 0 0"/>
      <mass value="4.25"/>
      <inertia ixx="0.743538117" ixy="0" ixz="0" iyy="0.743538117" iyz="0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0203 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705973" upper="2.96705973" effort="20" velocity="5"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 -0.054 -0.092" rpy="-1.57079633 0 0"/>
      <mass value="1.08"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0" rpy="-1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57079633" upper="1.57079633" effort="20" velocity="5"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 -0.003 0.0566" rpy="1.57079633 0 0"/>
      <mass value="0.63"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705973" upper="2.96705973" effort="20" velocity="5"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.1554" rpy="0 0 0"/>
      <mass value="0.51"/>
      <inertia ixx="0.013" ixy="0" ixz="0" iyy="0.013" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link6"/>
    <child link="tool"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
