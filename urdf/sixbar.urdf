<?xml version="1.0"?>
<!-- Written by `rehabsim synth-sixbar` (seed 1, 8 starts per case, 1000 generations): case cw C+ H-, thigh RMS 3.17 deg / max 5.44, knee RMS 2.71 / max 5.75 -->
<robot name="sixbar" xmlns:rehabsim="urn:rehabsim">
  <link name="world"/>
  <joint name="crank_joint" type="continuous">
    <parent link="world"/><child link="crank"/>
    <origin xyz="0.108424551 0 -0.225264548" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="crank">
    <inertial><origin xyz="-0.017534056 0 0.003789724" rpy="0 0 0"/><mass value="0.029061063"/>
      <inertia ixx="5.000311733e-2" ixy="0" ixz="0" iyy="5.000311733e-2" iyz="0" izz="5.000311733e-2"/></inertial>
  </link>
  <joint name="coupler_joint" type="continuous">
    <parent link="crank"/><child link="coupler"/>
    <origin xyz="-0.035068112 0 0.007579448" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="coupler">
    <inertial><origin xyz="0.117135320 0 -0.054057945" rpy="0 0 0"/><mass value="0.418523348"/>
      <inertia ixx="2.326901749e-3" ixy="0" ixz="0" iyy="2.326901749e-3" iyz="0" izz="2.326901749e-3"/></inertial>
  </link>
  <joint name="rocker_joint" type="continuous">
    <parent link="world"/><child link="rocker"/>
    <origin xyz="-0.516832008 0 -0.266907952" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="rocker">
    <inertial><origin xyz="0.316546605 0 0.011774163" rpy="0 0 0"/><mass value="0.513160115"/>
      <inertia ixx="1.716356100e-2" ixy="0" ixz="0" iyy="1.716356100e-2" iyz="0" izz="1.716356100e-2"/></inertial>
  </link>
  <joint name="hip_joint" type="continuous">
    <parent link="world"/><child link="thigh"/>
    <origin xyz="0.000000000 0 0.000000000" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="thigh">
    <inertial><origin xyz="0.099676956 0 -0.190004608" rpy="0 0 0"/><mass value="0.347591931"/>
      <inertia ixx="5.334058482e-3" ixy="0" ixz="0" iyy="5.334058482e-3" iyz="0" izz="5.334058482e-3"/></inertial>
  </link>
  <joint name="knee_joint" type="continuous">
    <parent link="thigh"/><child link="shank"/>
    <origin xyz="0.199353912 0 -0.380009216" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="shank">
    <inertial><origin xyz="0.099182902 0 -0.160189126" rpy="0 0 0"/><mass value="0.822132341"/>
      <inertia ixx="1.708814695e-2" ixy="0" ixz="0" iyy="1.708814695e-2" iyz="0" izz="1.708814695e-2"/></inertial>
  </link>
  <joint name="coupler_C_joint" type="fixed">
    <parent link="coupler"/><child link="coupler_C"/>
    <origin xyz="0.042904763 0 -0.025674526" rpy="0 0 0"/>
  </joint>
  <link name="coupler_C"/>
  <joint name="coupler_E_joint" type="fixed">
    <parent link="coupler"/><child link="coupler_E"/>
    <origin xyz="0.235598899 0 -0.105474507" rpy="0 0 0"/>
  </joint>
  <link name="coupler_E"/>
  <joint name="rocker_C_joint" type="fixed">
    <parent link="rocker"/><child link="rocker_C"/>
    <origin xyz="0.633093210 0 0.023548325" rpy="0 0 0"/>
  </joint>
  <link name="rocker_C"/>
  <joint name="shank_E_joint" type="fixed">
    <parent link="shank"/><child link="shank_E"/>
    <origin xyz="0.109601426 0 0.056849609" rpy="0 0 0"/>
  </joint>
  <link name="shank_E"/>
  <joint name="ankle_joint" type="fixed">
    <parent link="shank"/><child link="ankle"/>
    <origin xyz="0.153982899 0 -0.402019299" rpy="0 0 0"/>
  </joint>
  <link name="ankle"/>
  <rehabsim:loop name="close_C" frame1="coupler_C" frame2="rocker_C"/>
  <rehabsim:loop name="close_E" frame1="coupler_E" frame2="shank_E"/>
</robot>
