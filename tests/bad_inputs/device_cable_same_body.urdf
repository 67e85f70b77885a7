<?xml version="1.0"?>
<!--
  The 2-DOF leg and the four cable anchors of Rezvani, Mohammadi Daniali and Javanshir,
  "A Novel Switching Control Scheme for Rehabilitation of the Lower Limbs of a Human Body".
  Table 1: masses, COM distances c1 c2, inertia m R^2 about the COM, lengths l1 l2,
  damping C1 C2 (<dynamics damping>), springs K1 K2 (<rehabsim:spring>, N m/rad).
  Table 2: cuffs at d along the segment and w across it (w > 0 behind), anchors (Px, Py).

  Axes: URDF x forward, z up; the paper's x points down and its y backwards, so
    x_urdf = -y_paper, z_urdf = -x_paper   (hip at the origin).
  A cuff (d, w) is at xyz = (-w, 0, -d) in its segment frame; an anchor (Px, Py) at
  xyz = (-Py, 0, -Px). The paper's positive theta is a right-handed rotation about +y.
  Limits: Table A-2's range of motion (theta_min, theta_max).

  As a rehabsim device (urdf/cable_leg.urdf with the rehabsim:cable elements below, for
  scenarios/device_cable_leg_passive.toml): four ideal tension cables, Table 3's limits
  f_min 0.1 N, f_max 100 N, delta f_max 2 N per control step of T = 10 ms, i.e. 200 N/s.
-->
<robot name="cable_leg" xmlns:rehabsim="urn:rehabsim">
  <link name="world"/>

  <joint name="hip" type="revolute">
    <parent link="world"/>
    <child link="thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="0.3490658503988659" effort="300" velocity="20"/>
    <dynamics damping="0.2" friction="0"/>
    <rehabsim:spring stiffness="1.0" reference="0"/>
  </joint>
  <link name="thigh">
    <inertial>
      <origin xyz="0 0 -0.189" rpy="0 0 0"/>
      <mass value="6.8"/>
      <!-- iyy = m1 R1^2 = 6.8 * 0.132^2 -->
      <inertia ixx="0.1184832" ixy="0" ixz="0" iyy="0.1184832" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.236" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.472"/></geometry>
    </visual>
  </link>

  <joint name="knee" type="revolute">
    <parent link="thigh"/>
    <child link="shank"/>
    <origin xyz="0 0 -0.472" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.08726646259971647" upper="2.0943951023931953" effort="200" velocity="20"/>
    <dynamics damping="0.2" friction="0"/>
    <rehabsim:spring stiffness="1.0" reference="0"/>
  </joint>
  <link name="shank">
    <inertial>
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <mass value="3.6"/>
      <!-- iyy = m2 R2^2 = 3.6 * 0.121^2 -->
      <inertia ixx="0.0527076" ixy="0" ixz="0" iyy="0.0527076" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.233" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.466"/></geometry>
    </visual>
  </link>

  <!-- Distal end of the shank (l2 = 0.466 m), for drawing. -->
  <joint name="shank_to_ankle" type="fixed">
    <parent link="shank"/><child link="ankle"/>
    <origin xyz="0 0 -0.466" rpy="0 0 0"/>
  </joint>
  <link name="ankle"/>

  <!-- Cuffs (Table 2): cable 1 behind the thigh, 2 in front; 3 behind the shank, 4 in front. -->
  <joint name="thigh_to_cuff_1" type="fixed">
    <parent link="thigh"/><child link="cuff_1"/>
    <origin xyz="-0.0472 0 -0.157" rpy="0 0 0"/>
  </joint>
  <link name="cuff_1"/>
  <joint name="thigh_to_cuff_2" type="fixed">
    <parent link="thigh"/><child link="cuff_2"/>
    <origin xyz="0.0472 0 -0.314" rpy="0 0 0"/>
  </joint>
  <link name="cuff_2"/>
  <joint name="shank_to_cuff_3" type="fixed">
    <parent link="shank"/><child link="cuff_3"/>
    <origin xyz="-0.0466 0 -0.155" rpy="0 0 0"/>
  </joint>
  <link name="cuff_3"/>
  <joint name="shank_to_cuff_4" type="fixed">
    <parent link="shank"/><child link="cuff_4"/>
    <origin xyz="0.0466 0 -0.31" rpy="0 0 0"/>
  </joint>
  <link name="cuff_4"/>

  <!-- World anchors (Table 2): P1 (0.1, 2), P2 (-1, -2), P3 (0.4, 2), P4 (1, -2). -->
  <joint name="world_to_anchor_1" type="fixed">
    <parent link="world"/><child link="anchor_1"/>
    <origin xyz="-2 0 -0.1" rpy="0 0 0"/>
  </joint>
  <link name="anchor_1"/>
  <joint name="world_to_anchor_2" type="fixed">
    <parent link="world"/><child link="anchor_2"/>
    <origin xyz="2 0 1" rpy="0 0 0"/>
  </joint>
  <link name="anchor_2"/>
  <joint name="world_to_anchor_3" type="fixed">
    <parent link="world"/><child link="anchor_3"/>
    <origin xyz="-2 0 -0.4" rpy="0 0 0"/>
  </joint>
  <link name="anchor_3"/>
  <joint name="world_to_anchor_4" type="fixed">
    <parent link="world"/><child link="anchor_4"/>
    <origin xyz="2 0 -1" rpy="0 0 0"/>
  </joint>
  <link name="anchor_4"/>

  <!-- The actuators: Table 3's tension range and rate limit (2 N per 10 ms = 200 N/s). -->
  <rehabsim:cable name="cable1" anchor="anchor_1" attachment="cuff_1" f_min="0.1" f_max="100" rate_max="200"/>
  <rehabsim:cable name="cable2" anchor="cuff_1" attachment="cuff_2" f_min="0.1" f_max="100" rate_max="200"/>
  <rehabsim:cable name="cable3" anchor="anchor_3" attachment="cuff_3" f_min="0.1" f_max="100" rate_max="200"/>
  <rehabsim:cable name="cable4" anchor="anchor_4" attachment="cuff_4" f_min="0.1" f_max="100" rate_max="200"/>
</robot>
