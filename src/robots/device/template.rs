//! `rehabsim new-device DIR`: a commented starting URDF and scenario that run as written (a
//! two-link arm with a motor and an encoder at each joint, joint impedance with gravity
//! compensation along a minimum-jerk movement).

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The starting URDF.
pub const URDF: &str = r#"<?xml version="1.0"?>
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
"#;

/// The starting scenario.
pub const SCENARIO: &str = r#"# A starting device scenario: the two-link arm of my_device.urdf moves from hanging down to
# a raised pose and back by minimum-jerk movements under joint impedance with gravity
# compensation. Run it: rehabsim run scenario.toml ; validate it: rehabsim validate scenario.toml

[scenario]
name = "my_device"
robot = "device"
description = "Two-link arm, joint impedance, minimum-jerk movements"
seed = 1
duration_s = 4.0

[physics]
dt_s = 0.001

[record]
enabled = true

[model]
urdf = "my_device.urdf"

[controller]
kind = "joint_impedance"     # joint_impedance, task_impedance, admittance, assist_as_needed
period_s = 0.001
stiffness = 100.0            # N m/rad
damping = 2.0                # N m s/rad (D T / I well below 2: a discrete loop stays stable)
gravity_compensation = true
inverse_dynamics = true      # adds the model's M qdd_d + C
model_error = 0.0            # relative error of the controller's masses

[trajectory]
kind = "minimum_jerk"        # also: sine, ramp, csv, hold; centre_out in task space
points_deg = [[30.0, 45.0], [-90.0, 0.0]]   # via points after the start, one value per joint
move_s = 1.5
hold_s = 0.5

[initial]
shoulder_deg = -90.0
elbow_deg = 0.0

[metrics]
steady_state_from_s = 0.0

[validate]                   # rehabsim validate: a free swing of the generic model against rapier
initial = { shoulder_deg = -60.0, elbow_deg = 30.0 }
"#;

/// Writes `my_device.urdf` and `scenario.toml` into `dir` (created if needed; existing files
/// are not overwritten). Returns the two paths.
pub fn write(dir: &Path) -> Result<[PathBuf; 2]> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let files = [dir.join("my_device.urdf"), dir.join("scenario.toml")];
    for (path, text) in files.iter().zip([URDF, SCENARIO]) {
        if path.exists() {
            return Err(Error::Simulation(format!(
                "{} exists: new-device does not overwrite",
                path.display()
            )));
        }
        std::fs::write(path, text).map_err(|e| Error::Write {
            path: path.clone(),
            message: e.to_string(),
        })?;
    }
    Ok(files)
}

/// Arguments of `new-device`.
#[derive(Debug, clap::Args)]
pub struct NewDeviceArgs {
    /// The folder to write `my_device.urdf` and `scenario.toml` into.
    pub dir: PathBuf,
}

/// `rehabsim new-device DIR`.
pub fn command(args: &NewDeviceArgs) -> Result<()> {
    let [urdf, scenario] = write(&args.dir)?;
    println!("wrote {} and {}", urdf.display(), scenario.display());
    println!("run it: rehabsim run {}", scenario.display());
    Ok(())
}
