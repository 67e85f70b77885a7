//! The six-bar gait trainer of Kapsalyamov, Hussain, Jamwal et al., *Stiffness control of a
//! Stephenson III six-bar gait rehabilitation robot with a learned human-torque estimator*:
//! one crank motor at the hip moves a thigh link GH and a shank link HEK through a Stephenson
//! III linkage (the paper's Fig. 2).
//!
//! - [`geometry`]: the position analysis and its kinematic coefficients;
//! - [`synthesis`]: the linkage's dimensions chosen to follow normative gait (`synth-sixbar`);
//! - [`urdf`]: the design written as a URDF spanning tree with two `<rehabsim:loop>` pins;
//! - [`model`]: the design read back from a URDF, and the analytic 1-DOF model (Eqs. 6–8).

pub mod command;
pub mod geometry;
pub mod model;
pub mod synthesis;
pub mod urdf;
