//! The robots, each a module with its model assembly, controller, patient model and metrics,
//! over the shared loading, physics, recording and CLI. Adding a robot is one new folder and one
//! line in [`simulate`].

pub mod cable_leg;

use crate::error::Result;
use crate::metrics::Metrics;
use crate::scenario::Scenario;
use crate::trace::{Trace, TraceSink};

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// Scenario name.
    pub scenario: String,
    /// Robot module.
    pub robot: String,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Physics steps taken in the reported run.
    pub physics_steps: u64,
    /// Metrics, in the robot's order.
    pub metrics: Metrics,
    /// Published figures to print beside the metrics: (metric key, value).
    pub reference: Vec<(String, f64)>,
    /// The recorded signals.
    pub trace: Trace,
    /// Why the run stopped before its end (divergence, Ctrl-C); `None` when it completed.
    pub incomplete: Option<String>,
}

/// Names of the robots this build knows.
pub const ROBOTS: &[&str] = &["cable_leg"];

/// A scenario, prepared by its robot module (model loaded, settings checked), ready to run.
pub enum Prepared {
    /// The 2-DOF cable leg.
    CableLeg(Box<cable_leg::Setup>),
}

/// Loads what the scenario refers to and checks it; no simulation yet.
pub fn prepare(scenario: &Scenario) -> Result<Prepared> {
    match scenario.meta.robot.as_str() {
        "cable_leg" => Ok(Prepared::CableLeg(Box::new(cable_leg::Setup::new(
            scenario,
        )?))),
        other => Err(scenario.error(format!(
            "scenario.robot = \"{other}\" is not a known robot; expected one of: {}",
            ROBOTS.join(", ")
        ))),
    }
}

impl Prepared {
    /// Whether the scenario asks for a recording by default.
    pub fn record_by_default(&self) -> bool {
        match self {
            Prepared::CableLeg(s) => s.record_by_default(),
        }
    }

    /// Runs the simulation; `trace` selects whether signals are kept for recording.
    pub fn simulate(&self, trace: bool) -> Result<RunOutput> {
        self.simulate_into(trace, None)
    }

    /// Runs the simulation, handing the trace to `sink` in blocks while it runs.
    pub fn simulate_into(
        &self,
        trace: bool,
        sink: Option<&mut dyn TraceSink>,
    ) -> Result<RunOutput> {
        match self {
            Prepared::CableLeg(s) => s.run(trace, sink),
        }
    }
}

/// Prepares and runs a scenario in one call.
pub fn simulate(scenario: &Scenario, trace: bool) -> Result<RunOutput> {
    prepare(scenario)?.simulate(trace)
}

/// Forgets what runs in this process have kept for later runs (the cable leg's passive
/// references), so that the next run costs what it costs in a fresh process.
pub fn forget_kept() {
    cable_leg::references::forget();
}

/// Robots with an analytic model that `rehabsim validate` can compare against the physics.
pub const VALIDATABLE: &[&str] = &["cable_leg"];

/// Runs a validate scenario; returns the report and the planar model it ran.
pub fn validate(
    scenario: &Scenario,
) -> Result<(crate::validate::Report, crate::model::PlanarModel)> {
    match scenario.meta.robot.as_str() {
        "cable_leg" => cable_leg::validate::run(scenario),
        other if ROBOTS.contains(&other) => Err(scenario.error(format!(
            "robot '{other}' has no analytic model to validate against; robots with one: {}",
            VALIDATABLE.join(", ")
        ))),
        other => Err(scenario.error(format!(
            "scenario.robot = \"{other}\" is not a known robot; robots with an analytic model: {}",
            VALIDATABLE.join(", ")
        ))),
    }
}
