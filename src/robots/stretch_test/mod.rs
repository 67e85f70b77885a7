//! A clinical stretch test, as clinicians grade spasticity (Tardieu's protocol): one joint of a
//! subject's limb moved through its range at several speeds by a torque-controlled motor, and
//! the resistance the rig reads against angle at each speed.
//!
//! - [`config`]: the scenario's sections;
//! - [`setup`]: the subject's limb ([`crate::human::limb`], de Leva-scaled) on one revolute
//!   joint as a URDF, the patient ([`crate::human::patient`], resolved for that one joint), the
//!   profile, every check ([`Setup`]);
//! - [`protocol`]: the stretch profile: from the stretched group's short end to its long end at
//!   each speed (V1 slow … V3 fast), with rests and slow returns;
//! - [`controller`]: the motor (a stiff PD plus the limb's inverse dynamics from the
//!   controller's model) and the rig's resistance reading (the motor's torque less the limb's
//!   inertial torque from the encoder's differenced, filtered acceleration);
//! - [`run`]: the plant on the shared loop (encoder, motor, the patient model's torques);
//! - [`metrics`], [`recording`]: the catch, the rise of the resistance with speed, the peaks,
//!   the model's reflex onsets, the tracking; the recording and the PNG.
//!
//! # The posture
//! `[rig] posture = "horizontal"` (the default) is the clinical test's gravity-eliminated
//! posture: the plane of motion is horizontal, the limb on a support, and the engine and the
//! controller's model run without gravity whatever `physics.gravity_mps2` says;
//! `"vertical"` applies `physics.gravity_mps2` along the URDF's −z, the limb horizontal at the
//! joint's zero.

pub mod config;
pub mod controller;
pub mod metrics;
pub mod protocol;
pub mod recording;
pub mod run;
pub mod setup;

pub use setup::Setup;

use crate::error::Result;
use crate::robots::{Prepared, RunOutput};
use crate::trace::TraceSink;

/// The name scenarios select the stretch test by (`[scenario] robot`).
pub const NAME: &str = "stretch_test";

/// The stretch test in the robot registry.
pub static ROBOT: crate::robots::Entry = crate::robots::Entry {
    name: NAME,
    prepare: |s| Ok(Box::new(Setup::new(s)?)),
    validator: None,
    forget_kept: || {},
};

impl Prepared for Setup {
    fn common(&self) -> crate::robots::Common<'_> {
        let f = &self.file;
        crate::robots::Common::with_fmu(f.record.enabled, &f.reference, &self.model, &self.schedule)
    }

    fn own_metric_names(&self) -> Vec<String> {
        metrics::Accumulator::new(self)
            .finish()
            .rows()
            .into_iter()
            .map(|(k, _)| k)
            .collect()
    }

    fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
        Setup::run(self, keep_trace, sink)
    }
}
