<?xml version="1.0"?>
<!--
  ROMRES (Oyman et al., Robotica 2021): the motorised dummy arm of section 5.2 (left shoulder flexion-extension).
  Plane: URDF x towards pulley 2, z up; the limb joint at the origin; theta (joint 'limb',
  axis 0 -1 0) counter-clockwise from +x, so 60-120 deg points the limb up between the pulleys.
  - Table II: L = 0.46 m (the splint), X = 2.53 m (between the pulleys), I_p = 1.5e-5 kg m^2.
  - Identified from Table B.1 (src/robots/romres/identify.rs; tests/romres.rs checks these
    numbers against the fit): Z = 1.738 m (the limb joint to pulley 2), and each elevator's
    zero (H = 0) 0.1956 m and 0.1820 m above the limb joint.
  - The limb: a forearm-sized dummy: a male forearm of de Leva (1996) for a 75 kg body
    (1.62 % of the mass = 1.215 kg, COM at 45.74 % and radius of gyration 27.6 % of its length)
    scaled to L = 0.46 m: COM 0.2104 m from the joint, I_com = 1.215 (0.276 x 0.46)^2
    = 0.019584 kg m^2 (assets/anthropometry_de_leva_1996.csv).
  - Each carriage (2.0 kg, with its drive's moving parts) runs on a vertical prismatic joint,
    its limits the elevator's travel (Table II: H1, H2 0.15-0.7 m); its pulley (0.1 kg,
    I = 1.5e-5 kg m^2) turns on it. Pulley 1 turns clockwise (axis 0 1 0) to wind cable 1 in,
    pulley 2 counter-clockwise (axis 0 -1 0) to pay cable 2 out, so that both angles grow as
    the limb flexes (Table B.1). The winding radii are in the scenarios ([model] pulley_radius_m).
  - Each pulley's friction (the motor, its reducer and the idle pulleys), which the controller
    does not know: Coulomb 0.04 N m (<dynamics friction>: enough that a 2 N push at the splint
    cannot turn both pulleys, section 5.2.4) and viscous 0.002 N m s/rad.
-->
<robot name="romres" xmlns:rehabsim="urn:rehabsim">
  <link name="bed"/>

  <joint name="limb" type="revolute">
    <parent link="bed"/><child link="limb"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.5235987755982988" upper="2.6179938779914944" effort="50" velocity="5"/>
    <dynamics damping="0.005"/>
  </joint>
  <link name="limb">
    <inertial>
      <origin xyz="0.2104 0 0" rpy="0 0 0"/>
      <mass value="1.215"/>
      <inertia ixx="0.019584" ixy="0" ixz="0" iyy="0.019584" iyz="0" izz="0.019584"/>
    </inertial>
  </link>
  <joint name="limb_splint" type="fixed">
    <parent link="limb"/><child link="splint"/>
    <origin xyz="0.46 0 0" rpy="0 0 0"/>
  </joint>
  <link name="splint"/>

  <joint name="elevator1" type="prismatic">
    <parent link="bed"/><child link="carriage1"/>
    <origin xyz="-0.792 0 0.1956" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="1.0" upper="1.1" effort="500" velocity="0.5"/>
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
    <origin xyz="1.738 0 0.1820" rpy="0 0 0"/>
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
