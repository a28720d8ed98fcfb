<?xml version="1.0"?>
<!-- Two-link planar elbow arm of Lewis, Dawson & Abdallah, Example 3.2-2 (Fig. 3.2.4):
     point masses m1 = m2 = 1 kg at the link ends, link lengths a1 = a2 = 1 m, moving in the
     vertical x-z plane (gravity -z, g = 9.8 in the controller YAML). Joint angles are measured
     from the horizontal +x axis, counter-clockwise seen from +y looking back (axis 0 -1 0), so
     G(q) = [(m1+m2) g a1 cos q1 + m2 g a2 cos(q1+q2), m2 g a2 cos(q1+q2)] as in (15).
     A point mass has no rotational inertia; URDF and Bullet need a positive one, so each link
     carries 1e-6 kg m^2 about its centre of mass (adds 2e-6 kg m^2 to M11, 1e-6 to M22:
     below 1e-6 relative to the book's M at any q).
     The book's arm is frictionless; the small joint damping (0.05 N m s/rad) and Coulomb
     friction (0.02 N m) are ours, so the plant has the losses a real joint has. -->
<robot name="two_link_planar">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="80" velocity="20"/>
    <dynamics damping="0.05" friction="0.02"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="80" velocity="20"/>
    <dynamics damping="0.05" friction="0.02"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
  </link>
  <!-- the tool point at the end of link 2 -->
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
