//! The six-bar gait trainer of Kapsalyamov, Hussain, Goecke, Brown and Jamwal, *Customized
//! stiffness control strategy for a six-bar linkage-based gait rehabilitation robot* (Robotica):
//! one crank motor at the hip moves a thigh link GH and a shank link HEK through a Stephenson
//! III linkage (the paper's Fig. 2).
//!
//! - [`config`]: every section of the six-bar's files, as read;
//! - [`geometry`]: the position analysis and its kinematic coefficients;
//! - [`gait`]: the normative gait, the synthesis' target and the runs' reference;
//! - [`synthesis`]: the linkage's dimensions chosen to follow normative gait (`synth-sixbar`);
//! - [`urdf`]: the design written as a URDF spanning tree with two `<rehabsim:loop>` pins;
//! - [`model`]: the design read back from a URDF, and the analytic 1-DOF model (Eqs. 6–8);
//! - [`setup`], [`controller`], [`run`], [`metrics`], [`recording`]: the scenario checked, the
//!   crank controller behind the controller port, the plant on the shared loop measuring the
//!   engine, the run's metrics over whole gait cycles, and what a recording shows;
//! - [`validate`]: the 1-DOF model against the engine, and I(q) identified from it;
//! - [`human`]: the subject's leg strapped in by two braces, with load cells (part 2);
//! - [`patient`]: the shared patient layer (`[patient]`: weakness, spasticity, fatigue, …)
//!   in the leg(s), and what a run measures of it;
//! - [`estimator`], [`training`]: the human-torque estimator h of Eqs. 9–12 and
//!   `rehabsim train-estimator`;
//! - [`command`]: `rehabsim synth-sixbar`;
//! - [`bilateral`], [`bilateral_metrics`], [`bilateral_recording`]: the paper's bilateral
//!   trainer (Section 2.1, Fig. 1a), two linkages on one crank, a leg in each: its two sides
//!   read from its URDF and checked, its metrics (the crank's and each side's), what its
//!   recording shows.
//!
//! The modules import one another without a cycle: `config`, `gait`, `geometry` and
//! `metrics` import none of the others; `model` and `urdf` the geometry; `synthesis` the gait
//! and the geometry; `estimator` the config; the `controller` the config, the estimator and
//! the model; `human` the config, gait, geometry and model; `patient` the config; `bilateral` the config, geometry,
//! model and urdf; `bilateral_metrics` the metrics; `setup` the bilateral, config, controller,
//! estimator, gait, human, model, patient and urdf; `recording` and `bilateral_recording` the
//! controller, geometry and setup (the bilateral's also the recording and its metrics' side
//! names); `run`, `validate`, `training` and `command` sit on top.

pub mod bilateral;
pub mod bilateral_metrics;
pub mod bilateral_recording;
pub mod command;
pub mod config;
pub mod controller;
pub mod estimator;
pub mod fmi;
pub mod gait;
pub mod geometry;
pub mod human;
pub mod metrics;
pub mod model;
pub mod patient;
pub mod recording;
pub mod run;
pub mod safety;
pub mod setup;
mod side;
pub mod synthesis;
pub mod training;
pub mod urdf;
pub mod validate;

pub use setup::Setup;

use crate::error::Result;
use crate::robots::{Prepared, RunOutput};
use crate::trace::TraceSink;

/// The robot's name: what `[scenario] robot = "sixbar"` selects, what its runs and
/// validations report, the root of its recordings' entities.
pub const NAME: &str = "sixbar";

/// The six-bar gait trainer in the robot registry.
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
        let (human, estimator) = (self.human.is_some(), self.estimator.is_some());
        let mut names = match self.left {
            None => metrics::metric_names(human, estimator),
            Some(_) => bilateral_metrics::metric_names(human, estimator),
        };
        if self.has_patient() {
            names.extend(patient::METRICS.iter().map(|k| k.to_string()));
        }
        names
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
