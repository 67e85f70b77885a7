<?xml version="1.0"?>
<!--
  A starting device for rehabsim: a two-link planar arm. The plane is URDF's x-z (x forward,
  z up); revolute axes are 0 -1 0 (counter-clockwise positive) or 0 1 0.
  Bodies: links with <inertial> (mass kg, iyy kg m^2 about the centre of mass).
  Frames: massless links on fixed joints (handles, cable anchors and attachments).
  Loops: <rehabsim:loop name=".." frame1=".." frame2=".."/> pins two frames together.
  Actuators and sensors (namespace urn:rehabsim), see the README's URDF section:
    <rehabsim:motor joint=".." effort_max="N m" speed_max="rad/s" rotor_inertia="kg m^2" friction="N m"/>
    <rehabsim:cable name=".." anchor="frame" attachment="frame" f_min="N" f_max="N" rate_max="N/s"/>
    <rehabsim:encoder joint=".." counts="per revolution"/>
    <rehabsim:load_cell name=".." brace="human" noise="N" cutoff_hz="Hz"/>
    <rehabsim:inclinometer name=".." link=".." noise_deg="deg"/>
-->
<robot name="my_device" xmlns:rehabsim="urn:rehabsim">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.0" upper="3.0" effort="50" velocity="10"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0.15 0 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="10"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0.125 0 0" rpy="0 0 0"/><mass value="0.6"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
  </link>
  <joint name="link2_to_tip" type="fixed">
    <parent link="link2"/><child link="tip"/><origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>

  <rehabsim:motor joint="shoulder" effort_max="30" speed_max="10"/>
  <rehabsim:motor joint="elbow" effort_max="20" speed_max="10"/>
  <rehabsim:encoder joint="shoulder" counts="65536"/>
  <rehabsim:encoder joint="elbow" counts="65536"/>
</robot>
