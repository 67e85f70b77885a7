<?xml version="1.0"?>
<!--
  An end-effector upper-limb trainer of the MIT-Manus / InMotion class, as a rehabsim device:
  a planar five-bar on a table (the plane is the table's, so the scenario sets gravity to 0),
  two base motors 12 cm apart driving the proximal links (0.25 m), distal links (0.30 m) pinned
  together at the handle. Link masses and inertias: uniform bars (I = m l^2 / 12 about the
  centre). Motors: 20 N m peak with encoders of 2^16 counts; a load cell in the handle's brace.
  The tree: world - motor_a - prox_a - elbow_a - dist_a (handle at its end), and
  world - motor_b - prox_b - elbow_b - dist_b; the loop joint pins dist_b's end to the handle.
-->
<robot name="planar_trainer" xmlns:rehabsim="urn:rehabsim">
  <link name="table"/>

  <joint name="motor_a" type="revolute">
    <parent link="table"/><child link="prox_a"/>
    <origin xyz="-0.06 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.5" upper="3.1" effort="20" velocity="10"/>
  </joint>
  <link name="prox_a">
    <inertial><origin xyz="0.125 0 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.0052083" ixy="0" ixz="0" iyy="0.0052083" iyz="0" izz="0.0052083"/></inertial>
  </link>
  <joint name="elbow_a" type="revolute">
    <parent link="prox_a"/><child link="dist_a"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="dist_a">
    <inertial><origin xyz="0.15 0 0" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
  </link>
  <joint name="dist_a_to_handle" type="fixed">
    <parent link="dist_a"/><child link="handle"/><origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
  <link name="handle"/>

  <joint name="motor_b" type="revolute">
    <parent link="table"/><child link="prox_b"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.05" upper="2.6" effort="20" velocity="10"/>
  </joint>
  <link name="prox_b">
    <inertial><origin xyz="0.125 0 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.0052083" ixy="0" ixz="0" iyy="0.0052083" iyz="0" izz="0.0052083"/></inertial>
  </link>
  <joint name="elbow_b" type="revolute">
    <parent link="prox_b"/><child link="dist_b"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="dist_b">
    <inertial><origin xyz="0.15 0 0" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
  </link>
  <joint name="dist_b_to_pin" type="fixed">
    <parent link="dist_b"/><child link="dist_b_pin"/><origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
  <link name="dist_b_pin"/>

  <rehabsim:loop name="close_handle" frame1="handle" frame2="dist_b_pin"/>

  <rehabsim:motor joint="motor_a" effort_max="20" speed_max="10" rotor_inertia="0.002"/>
  <rehabsim:motor joint="motor_c" effort_max="20" speed_max="10" rotor_inertia="0.002"/>
  <rehabsim:encoder joint="motor_a" counts="65536"/>
  <rehabsim:encoder joint="motor_b" counts="65536"/>
  <rehabsim:load_cell name="handle_force" brace="human" noise="0.05" cutoff_hz="30"/>
</robot>
