<?xml version="1.0"?>
<!-- Written by `rehabsim synth-sixbar` (bilateral-out): the bilateral trainer of urdf/sixbar.urdf, two copies of the linkage on one crank, the left leg 30 % of the gait cycle behind the right -->
<robot name="sixbar" xmlns:rehabsim="urn:rehabsim">
  <link name="world"/>
  <joint name="crank_joint" type="continuous">
    <parent link="world"/><child link="crank"/>
    <origin xyz="0.108424551 0 -0.225264548" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="crank">
    <inertial><origin xyz="-0.007859988 0 -0.007028622" rpy="0 0 0"/><mass value="0.058122126"/>
      <inertia ixx="5.001847659e-2" ixy="0" ixz="0" iyy="5.001847659e-2" iyz="0" izz="5.001847659e-2"/></inertial>
  </link>
  <joint name="coupler_joint_right" type="continuous">
    <parent link="crank"/><child link="coupler_right"/>
    <origin xyz="-0.035068112 0 0.007579448" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="coupler_right">
    <inertial><origin xyz="0.117135321 0 -0.054057945" rpy="0 0 0"/><mass value="0.418523349"/>
      <inertia ixx="2.326901759e-3" ixy="0" ixz="0" iyy="2.326901759e-3" iyz="0" izz="2.326901759e-3"/></inertial>
  </link>
  <joint name="rocker_joint_right" type="continuous">
    <parent link="world"/><child link="rocker_right"/>
    <origin xyz="-0.516832008 0 -0.266907952" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="rocker_right">
    <inertial><origin xyz="0.316546605 0 0.011774163" rpy="0 0 0"/><mass value="0.513160115"/>
      <inertia ixx="1.716356102e-2" ixy="0" ixz="0" iyy="1.716356102e-2" iyz="0" izz="1.716356102e-2"/></inertial>
  </link>
  <joint name="hip_joint_right" type="continuous">
    <parent link="world"/><child link="thigh_right"/>
    <origin xyz="0.000000000 0 0.000000000" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="thigh_right">
    <inertial><origin xyz="0.099676956 0 -0.190004608" rpy="0 0 0"/><mass value="0.347591930"/>
      <inertia ixx="5.334058473e-3" ixy="0" ixz="0" iyy="5.334058473e-3" iyz="0" izz="5.334058473e-3"/></inertial>
  </link>
  <joint name="knee_joint_right" type="continuous">
    <parent link="thigh_right"/><child link="shank_right"/>
    <origin xyz="0.199353912 0 -0.380009216" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="shank_right">
    <inertial><origin xyz="0.099182902 0 -0.160189127" rpy="0 0 0"/><mass value="0.822132341"/>
      <inertia ixx="1.708814692e-2" ixy="0" ixz="0" iyy="1.708814692e-2" iyz="0" izz="1.708814692e-2"/></inertial>
  </link>
  <joint name="coupler_C_right_joint" type="fixed">
    <parent link="coupler_right"/><child link="coupler_C_right"/>
    <origin xyz="0.042904763 0 -0.025674526" rpy="0 0 0"/>
  </joint>
  <link name="coupler_C_right"/>
  <joint name="coupler_E_right_joint" type="fixed">
    <parent link="coupler_right"/><child link="coupler_E_right"/>
    <origin xyz="0.235598899 0 -0.105474507" rpy="0 0 0"/>
  </joint>
  <link name="coupler_E_right"/>
  <joint name="rocker_C_right_joint" type="fixed">
    <parent link="rocker_right"/><child link="rocker_C_right"/>
    <origin xyz="0.633093210 0 0.023548326" rpy="0 0 0"/>
  </joint>
  <link name="rocker_C_right"/>
  <joint name="shank_E_right_joint" type="fixed">
    <parent link="shank_right"/><child link="shank_E_right"/>
    <origin xyz="0.109601426 0 0.056849609" rpy="0 0 0"/>
  </joint>
  <link name="shank_E_right"/>
  <joint name="ankle_right_joint" type="fixed">
    <parent link="shank_right"/><child link="ankle_right"/>
    <origin xyz="0.153982899 0 -0.402019299" rpy="0 0 0"/>
  </joint>
  <link name="ankle_right"/>
  <joint name="coupler_joint_left" type="continuous">
    <parent link="crank"/><child link="coupler_left"/>
    <origin xyz="0.003628159 0 -0.035693935" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="coupler_left">
    <inertial><origin xyz="0.021737724 0 -0.127162951" rpy="0 0 0"/><mass value="0.418523349"/>
      <inertia ixx="2.326901759e-3" ixy="0" ixz="0" iyy="2.326901759e-3" iyz="0" izz="2.326901759e-3"/></inertial>
  </link>
  <joint name="rocker_joint_left" type="continuous">
    <parent link="world"/><child link="rocker_left"/>
    <origin xyz="-0.516832008 0 -0.266907952" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="rocker_left">
    <inertial><origin xyz="0.316002239 0 -0.021976553" rpy="0 0 0"/><mass value="0.513160115"/>
      <inertia ixx="1.716356102e-2" ixy="0" ixz="0" iyy="1.716356102e-2" iyz="0" izz="1.716356102e-2"/></inertial>
  </link>
  <joint name="hip_joint_left" type="continuous">
    <parent link="world"/><child link="thigh_left"/>
    <origin xyz="0.000000000 0 0.000000000" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="thigh_left">
    <inertial><origin xyz="0.038455742 0 -0.211088613" rpy="0 0 0"/><mass value="0.347591930"/>
      <inertia ixx="5.334058473e-3" ixy="0" ixz="0" iyy="5.334058473e-3" iyz="0" izz="5.334058473e-3"/></inertial>
  </link>
  <joint name="knee_joint_left" type="continuous">
    <parent link="thigh_left"/><child link="shank_left"/>
    <origin xyz="0.076911485 0 -0.422177226" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="shank_left">
    <inertial><origin xyz="-0.131625436 0 -0.134805597" rpy="0 0 0"/><mass value="0.822132341"/>
      <inertia ixx="1.708814692e-2" ixy="0" ixz="0" iyy="1.708814692e-2" iyz="0" izz="1.708814692e-2"/></inertial>
  </link>
  <joint name="coupler_C_left_joint" type="fixed">
    <parent link="coupler_left"/><child link="coupler_C_left"/>
    <origin xyz="0.003119760 0 -0.049902576" rpy="0 0 0"/>
  </joint>
  <link name="coupler_C_left"/>
  <joint name="coupler_E_left_joint" type="fixed">
    <parent link="coupler_left"/><child link="coupler_E_left"/>
    <origin xyz="0.046404797 0 -0.253925792" rpy="0 0 0"/>
  </joint>
  <link name="coupler_E_left"/>
  <joint name="rocker_C_left_joint" type="fixed">
    <parent link="rocker_left"/><child link="rocker_C_left"/>
    <origin xyz="0.632004478 0 -0.043953106" rpy="0 0 0"/>
  </joint>
  <link name="rocker_C_left"/>
  <joint name="shank_E_left_joint" type="fixed">
    <parent link="shank_left"/><child link="shank_E_left"/>
    <origin xyz="0.081546023 0 -0.092707048" rpy="0 0 0"/>
  </joint>
  <link name="shank_E_left"/>
  <joint name="ankle_left_joint" type="fixed">
    <parent link="shank_left"/><child link="ankle_left"/>
    <origin xyz="-0.353171251 0 -0.246171317" rpy="0 0 0"/>
  </joint>
  <link name="ankle_left"/>
  <rehabsim:loop name="close_C_right" frame1="coupler_C_right" frame2="rocker_C_right"/>
  <rehabsim:loop name="close_E_right" frame1="coupler_E_right" frame2="shank_E_right"/>
  <rehabsim:loop name="close_C_left" frame1="coupler_C_left" frame2="rocker_C_left"/>
  <rehabsim:loop name="close_E_left" frame1="coupler_E_left" frame2="shank_E_left"/>
</robot>
