//! ROMRES, the cable-driven rehabilitation robot of Oyman, Korkut, Yılmaz, Bayraktaroglu and
//! Arslan, *Design and control of a cable-driven rehabilitation robot for upper and lower
//! limbs* (Robotica, 2021): a 1-DOF limb moved by two cables on motorised pulleys that
//! elevators carry up and down so that the cables stay perpendicular to the limb.
//!
//! - [`geometry`]: the paper's kinematics (Eqs. 1–3, 21, 25–26) and where its printed forms
//!   disagree with the geometry;
//! - [`identify`]: Z, the elevators' zero and the pulley radii, identified from Table B.1;
//! - [`controller`]: the 10-state machine, the pulley impedance controller, the cable-tension PD,
//!   the elevator PD, the limb force calculator and the disturbance observer, behind the
//!   controller port;
//! - [`setup`], [`run`]: the scenario checked, and the plant on the shared loop;
//! - [`metrics`], [`recording`], [`validate`].

pub mod config;
pub mod controller;
pub mod geometry;
pub mod identify;
pub mod metrics;
pub mod recording;
pub mod run;
pub mod setup;
pub mod validate;

pub use setup::Setup;

use crate::error::Result;
use crate::model::PlanarModel;
use crate::robots::{Prepared, Robot, RunOutput};
use crate::scenario::Scenario;
use crate::trace::TraceSink;

/// ROMRES in the robot registry.
pub struct Romres;

impl Robot for Romres {
    fn name(&self) -> &'static str {
        "romres"
    }

    fn prepare(&self, scenario: &Scenario) -> Result<Box<dyn Prepared>> {
        Ok(Box::new(Setup::new(scenario)?))
    }

    fn has_analytic_model(&self) -> bool {
        true
    }

    fn validate(&self, scenario: &Scenario) -> Result<(crate::validate::Report, PlanarModel)> {
        validate::run(scenario)
    }
}

impl Prepared for Setup {
    fn record_by_default(&self) -> bool {
        self.file.record.enabled
    }

    fn reference(&self) -> Vec<(String, f64)> {
        crate::robots::published(&self.file.reference)
    }

    fn metric_names(&self) -> Vec<String> {
        metrics::Accumulator::new(0.0, 0.0, Vec::new())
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
