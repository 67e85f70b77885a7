<?xml version="1.0"?>
<!--
  ROMRES (Oyman et al., Robotica 2021): the rig alone, for the scenarios whose limb is written
  from the scenario's [limb] and [subject] (src/human/limb.rs): the bed (the root link) and the
  two elevators with their pulleys, the hardware of urdf/romres.urdf.
  Plane: URDF x towards pulley 2, z up; the limb's joint at the origin (the limb is a tree of its
  own, written by rehabsim, its root there too).
  - Where the towers stand: the elevators' origins below only say which side of the limb's joint
    each tower is on (pulley 1 at -x, pulley 2 at +x). A [limb] scenario places them for its
    joint, its range and its splint (src/robots/romres/setup/placement.rs): each pulley's
    horizontal distance from the joint and each elevator's zero (H = 0) above it, so that the
    cable can be kept perpendicular to the limb across the exercise's range within the travel.
  - Each carriage (2.0 kg, with its drive's moving parts) runs on a vertical prismatic joint,
    its limits the elevator's travel (Table II: H1, H2 0.15-0.7 m); its pulley (0.1 kg,
    I = 1.5e-5 kg m^2, Table II) turns on it. Pulley 1 turns clockwise (axis 0 1 0) to wind
    cable 1 in, pulley 2 counter-clockwise (axis 0 -1 0) to pay cable 2 out, so that both angles
    grow as the limb flexes (Table B.1). The winding radii are in the scenarios ([model]
    pulley_radius_m).
  - Each pulley's friction (the motor, its reducer and the idle pulleys), which the controller
    does not know: Coulomb 0.04 N m (<dynamics friction>) and viscous 0.002 N m s/rad, as in
    urdf/romres.urdf.
-->
<robot name="romres_rig" xmlns:rehabsim="urn:rehabsim">
  <link name="bed"/>

  <joint name="elevator1" type="prismatic">
    <parent link="bed"/><child link="carriage1"/>
    <origin xyz="-1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.15" upper="0.7" effort="500" velocity="0.5"/>
  </joint>
  <link name="carriage1">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="pulley1" type="continuous">
    <parent link="carriage1"/><child link="pulley1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.002" friction="0.04"/>
  </joint>
  <link name="pulley1">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.1"/>
      <inertia ixx="1.5e-5" ixy="0" ixz="0" iyy="1.5e-5" iyz="0" izz="1.5e-5"/></inertial>
  </link>
  <joint name="pulley1_centre_joint" type="fixed">
    <parent link="pulley1"/><child link="pulley1_centre"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="pulley1_centre"/>

  <joint name="elevator2" type="prismatic">
    <parent link="bed"/><child link="carriage2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.15" upper="0.7" effort="500" velocity="0.5"/>
  </joint>
  <link name="carriage2">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="pulley2" type="continuous">
    <parent link="carriage2"/><child link="pulley2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <dynamics damping="0.002" friction="0.04"/>
  </joint>
  <link name="pulley2">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.1"/>
      <inertia ixx="1.5e-5" ixy="0" ixz="0" iyy="1.5e-5" iyz="0" izz="1.5e-5"/></inertial>
  </link>
  <joint name="pulley2_centre_joint" type="fixed">
    <parent link="pulley2"/><child link="pulley2_centre"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="pulley2_centre"/>
</robot>
