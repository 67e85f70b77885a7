//! A device described by data alone: its URDF (a planar tree, `<rehabsim:loop>` closures, and
//! the `rehabsim:` actuators and sensors of [`hardware`]) and a scenario choosing a controller
//! of the library ([`controller`]), a trajectory ([`trajectory`]) and optionally a subject's
//! arm holding it ([`crate::human::arm`], strapped by a brace, a bushing of
//! [`crate::physics::force`]). Its analytic model is the URDF's generic one
//! ([`crate::analytic::tree`], projected through the loops by [`crate::analytic::loops`]).
//! No device has code of its own here: the worked examples are files (`urdf/devices/`,
//! `scenarios/device_*.toml`).

pub mod config;
pub mod controller;
pub mod fmi;
pub mod hardware;
pub mod metrics;
pub mod recording;
pub mod run;
pub mod setup;
pub mod template;
pub mod trajectory;
pub mod validate;

pub use setup::Setup;

use crate::error::Result;
use crate::metrics::Metrics;
use crate::robots::{Prepared, RunOutput};
use crate::trace::TraceSink;

/// The name scenarios select a device by.
pub const NAME: &str = "device";

/// The device in the robot registry.
pub static ROBOT: crate::robots::Entry = crate::robots::Entry {
    name: NAME,
    prepare: |s| Ok(Box::new(Setup::new(s)?)),
    validator: Some(validate::run),
    forget_kept: || {},
};

impl Prepared for Setup {
    fn common(&self) -> crate::robots::Common<'_> {
        let f = &self.file;
        crate::robots::Common::with_fmu(f.record.enabled, &f.reference, &self.model, &self.schedule)
    }
    fn own_metric_names(&self) -> Vec<String> {
        let mut m = Metrics::default();
        run::accumulators(self).write(&mut m);
        m.rows().into_iter().map(|(k, _)| k).collect()
    }
    fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
        run::run(self, keep_trace, sink)
    }
    fn fmi_external(&self) -> Option<&dyn crate::robots::fmi::External> {
        Some(self)
    }
}
