//! # rehabsim
//!
//! Rehabilitation robots and the human limbs they move, simulated together on a rigid-body
//! engine (rapier), driven by the controllers their papers publish, recorded to Rerun, and
//! checked against the papers' analytic models.
//!
//! Layers, each a module:
//! - [`model`]: URDF → immutable planar model (bodies, joints, frames). The `mjModel`.
//! - [`physics`]: the run's state, a rapier multibody world built from the model. The `mjData`.
//! - [`scenario`]: TOML scenario files, shared sections and `--set` overrides.
//! - [`cosim`]: the co-simulation loop every robot runs through (physics, sensors, a
//!   controller behind its port, zero-order hold), and what every robot's run shares.
//! - [`robots`]: one module per robot (model assembly, controller, patient, metrics), behind
//!   one interface ([`robots::Robot`]).
//! - [`trace`], [`metrics`], [`record`]: observers of a run and their file writers.
//! - [`analytic`]: integrators for the papers' models, independent of rapier.
//! - [`validate`]: analytic models against the physics, robot-generic.
//! - [`study`], [`plot`]: scenario comparisons, parameter sweeps and their PNG plots.
//! - [`fmi`]: the FMI 2.0 co-simulation face of a scenario (the `fmu/` crate's C functions).
//! - [`cli`]: the command line on top.
#![warn(missing_docs)]

pub mod analytic;
pub mod cli;
pub mod cohort;
pub mod cosim;
pub mod error;
pub mod fault_sections;
pub mod faults;
pub mod fmi;
pub mod human;
pub mod interrupt;
pub mod linkage;
pub mod metrics;
pub mod model;
pub mod nn;
pub mod optim;
pub mod physics;
pub mod plot;
pub mod record;
pub mod robots;
pub mod safety;
pub mod scenario;
pub mod stats;
pub mod study;
pub mod sweep;
pub mod trace;
pub mod validate;

pub use error::{Error, Result};
