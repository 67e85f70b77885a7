<?xml version="1.0"?>
<!-- Written by `rehabsim synth-sixbar` (seed 1, 8 starts per case, 1000 generations): case cw C+ H-, thigh RMS 3.18 deg / max 5.45, knee RMS 2.40 / max 4.59 -->
<robot name="sixbar" xmlns:rehabsim="urn:rehabsim">
  <link name="world"/>
  <joint name="crank_joint" type="continuous">
    <parent link="world"/><child link="crank"/>
    <origin xyz="0.126170144 0 -0.215826539" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="crank">
    <inertial><origin xyz="-0.019940111 0 0.004668898" rpy="0 0 0"/><mass value="0.033176660"/>
      <inertia ixx="5.000463817e-2" ixy="0" ixz="0" iyy="5.000463817e-2" iyz="0" izz="5.000463817e-2"/></inertial>
  </link>
  <joint name="coupler_joint" type="continuous">
    <parent link="crank"/><child link="coupler"/>
    <origin xyz="-0.039880222 0 0.009337796" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="coupler">
    <inertial><origin xyz="0.107059648 0 -0.036493982" rpy="0 0 0"/><mass value="0.368763717"/>
      <inertia ixx="1.588837949e-3" ixy="0" ixz="0" iyy="1.588837949e-3" iyz="0" izz="1.588837949e-3"/></inertial>
  </link>
  <joint name="rocker_joint" type="continuous">
    <parent link="world"/><child link="rocker"/>
    <origin xyz="-0.050762389 0 -0.255058017" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="rocker">
    <inertial><origin xyz="0.090667262 0 0.010936844" rpy="0 0 0"/><mass value="0.147945713"/>
      <inertia ixx="4.112973121e-4" ixy="0" ixz="0" iyy="4.112973121e-4" iyz="0" izz="4.112973121e-4"/></inertial>
  </link>
  <joint name="hip_joint" type="continuous">
    <parent link="world"/><child link="thigh"/>
    <origin xyz="0.000000000 0 0.000000000" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="thigh">
    <inertial><origin xyz="0.087284191 0 -0.168764836" rpy="0 0 0"/><mass value="0.307800426"/>
      <inertia ixx="3.703875394e-3" ixy="0" ixz="0" iyy="3.703875394e-3" iyz="0" izz="3.703875394e-3"/></inertial>
  </link>
  <joint name="knee_joint" type="continuous">
    <parent link="thigh"/><child link="shank"/>
    <origin xyz="0.174568382 0 -0.337529673" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="shank">
    <inertial><origin xyz="0.101184111 0 -0.155469075" rpy="0 0 0"/><mass value="0.843512248"/>
      <inertia ixx="1.832929596e-2" ixy="0" ixz="0" iyy="1.832929596e-2" iyz="0" izz="1.832929596e-2"/></inertial>
  </link>
  <joint name="coupler_C_joint" type="fixed">
    <parent link="coupler"/><child link="coupler_C"/>
    <origin xyz="0.044282213 0 -0.026695586" rpy="0 0 0"/>
  </joint>
  <link name="coupler_C"/>
  <joint name="coupler_E_joint" type="fixed">
    <parent link="coupler"/><child link="coupler_E"/>
    <origin xyz="0.216469756 0 -0.067217774" rpy="0 0 0"/>
  </joint>
  <link name="coupler_E"/>
  <joint name="rocker_C_joint" type="fixed">
    <parent link="rocker"/><child link="rocker_C"/>
    <origin xyz="0.181334523 0 0.021873689" rpy="0 0 0"/>
  </joint>
  <link name="rocker_C"/>
  <joint name="shank_E_joint" type="fixed">
    <parent link="shank"/><child link="shank_E"/>
    <origin xyz="0.128191296 0 0.063823156" rpy="0 0 0"/>
  </joint>
  <link name="shank_E"/>
  <joint name="ankle_joint" type="fixed">
    <parent link="shank"/><child link="ankle"/>
    <origin xyz="0.147374924 0 -0.403956225" rpy="0 0 0"/>
  </joint>
  <link name="ankle"/>
  <rehabsim:loop name="close_C" frame1="coupler_C" frame2="rocker_X"/>
  <rehabsim:loop name="close_E" frame1="coupler_E" frame2="shank_E"/>
</robot>
