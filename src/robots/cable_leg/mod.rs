//! The 2-DOF lower-limb cable robot of *A Novel Switching Control Scheme for Rehabilitation of
//! the Lower Limbs* (thigh and shank in the sagittal plane, four cables, one active per segment).
//!
//! - [`dynamics`]: the paper's Lagrangian model, derived from its energies; the controller's
//!   estimate and the plant-side torque meter use it.
//! - [`controller`]: switching impedance control (section 4).
//! - [`resistive`], [`patient`]: the body's torques (Appendices A and B).
//! - [`setup`]: model assembly from URDF and scenario, and every check ([`Setup`]).
//! - [`run`]: the plant on the shared co-simulation loop: sensors (encoders, and torque meters
//!   that read the engine's motion), cables, the body's torques.
//! - [`reference`](mod@reference): the passive reference of an active-assistive run.
//! - [`metrics`], [`recording`]: what a run reports and what its recording shows.
//! - [`validate`]: the analytic model against the physics.
//! - [`fmi`](mod@fmi): the FMU face with an external controller (cable tensions in).
//!
//! # The co-simulation loop
//! Physics steps at `physics.dt_s` (1 ms by default); the controller runs every
//! `controller.period_s` (T = 10 ms, Table 3) and its cable tensions are **held** until the next
//! control instant (zero-order hold). Every physics step re-applies each tension along the
//! *current* cuff → anchor line (tension only, on the cuff and on the anchor), the natural
//! resistive torques of the current state, and the patient's torque (held per control step,
//! like the controller), all as equal-and-opposite joint couples. Springs and damping are
//! rapier's implicit joint springs and damping, from the URDF.
//!
//! # The active-assistive reference
//! Appendix B needs the cable torques of a passive run. An active-assistive scenario runs itself
//! in passive mode too (same model, controller and seed, nothing recorded), on a second thread
//! in lockstep, streaming τ_d(k) = B f of every control step to the patient (see
//! [`reference`](mod@reference)).

pub mod config;
pub mod controller;
pub mod dynamics;
pub mod fmi;
pub mod metrics;
pub mod patient;
pub mod recording;
pub mod reference;
pub use crate::human::resistive;
pub mod run;
pub mod safety;
pub mod setup;
pub mod validate;

pub use reference as references;
pub use run::RecordedInputs;
pub use setup::{analytic_model, CableRef, Setup};

use crate::error::Result;
use crate::robots::{Prepared, RunOutput};
use crate::trace::TraceSink;

/// The name scenarios select the cable leg by (`[scenario] robot`).
pub const NAME: &str = "cable_leg";

/// The cable leg in the robot registry.
pub static ROBOT: crate::robots::Entry = crate::robots::Entry {
    name: NAME,
    prepare: |s| Ok(Box::new(Setup::new(s)?)),
    validator: Some(validate::run),
    forget_kept: reference::forget,
};

impl Prepared for Setup {
    fn common(&self) -> crate::robots::Common<'_> {
        let f = &self.file;
        crate::robots::Common::with_fmu(f.record.enabled, &f.reference, &self.model, &self.schedule)
    }

    fn own_metric_names(&self) -> Vec<String> {
        metrics::Accumulator::new(self)
            .finish(self)
            .rows()
            .into_iter()
            .map(|(k, _)| k)
            .collect()
    }

    fn safety(&self) -> Option<&crate::safety::Plan> {
        self.safety.as_ref()
    }

    fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
        Setup::run(self, keep_trace, sink)
    }

    fn fmi_external(&self) -> Option<&dyn crate::robots::fmi::External> {
        Some(self)
    }
}
