//! The robots, each a folder with what is its own (model assembly, controller, patient and
//! plant models, metrics, recording layout), over the shared loading, physics, co-simulation
//! loop ([`crate::cosim`]), recording and CLI.
//!
//! Every robot goes through one interface: a [`Robot`] prepares a scenario into a
//! [`Prepared`] run (model loaded, every setting checked, nothing simulated yet), which runs
//! into a trace sink; a robot with an analytic model also validates it against the physics.
//! Adding a robot is one new folder and one line in [`REGISTRY`].

pub mod cable_leg;
pub mod device;
pub mod fmi;
pub mod romres;
pub mod sixbar;
pub mod stretch_test;

use crate::error::Result;
use crate::metrics::Metrics;
use crate::model::PlanarModel;
use crate::scenario::Scenario;
use crate::trace::{Trace, TraceSink};
use crate::validate::Report;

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
    /// Quantities sampled once per whole gait cycle (name with its unit, one value per cycle),
    /// for rank-sum tests between runs: samples of a periodic signal are correlated, one value
    /// per cycle is not. Empty for a robot without cycles.
    pub per_cycle: Vec<(String, Vec<f64>)>,
}

impl RunOutput {
    /// The output of a run on the shared loop: `outcome` of [`crate::cosim::run`] on the scenario
    /// `meta` of robot `robot`, which took `physics_steps` steps and measured `metrics`;
    /// `reference` is the scenario's `[reference]`. No per-cycle quantities (add them after).
    /// A run that stopped before its end (diverged, interrupted) did not end safe: its
    /// `safety.ended_safe` reads 0 whatever the harm measured until then.
    pub fn from_outcome(
        meta: &crate::scenario::Meta,
        robot: &str,
        outcome: crate::cosim::Outcome,
        physics_steps: u64,
        mut metrics: Metrics,
        reference: &std::collections::BTreeMap<String, f64>,
    ) -> RunOutput {
        ended_unsafe_if_incomplete(&mut metrics, outcome.incomplete.is_some());
        RunOutput {
            scenario: meta.name.clone(),
            robot: robot.into(),
            sim_time_s: outcome.sim_time_s,
            physics_steps,
            metrics,
            reference: published(reference),
            trace: outcome.trace,
            incomplete: outcome.incomplete,
            per_cycle: Vec::new(),
        }
    }
}

/// A run that stopped before its end (diverged, interrupted) did not end safe: its
/// `safety.ended_safe`, when it has one, reads 0 whatever the harm measured until then.
pub fn ended_unsafe_if_incomplete(metrics: &mut Metrics, incomplete: bool) {
    if !incomplete {
        return;
    }
    for (_, v) in metrics
        .0
        .iter_mut()
        .filter(|(k, _)| k == "safety.ended_safe")
    {
        *v = crate::metrics::MetricValue::Number(0.0);
    }
}

/// A robot's validation: a `validate` scenario in, the report and the planar model out.
pub type Validator = fn(&Scenario) -> Result<(Report, PlanarModel)>;

/// A robot: what `[scenario] robot = "<name>"` selects.
pub trait Robot: Sync {
    /// The name scenarios select it by.
    fn name(&self) -> &'static str;

    /// Loads what the scenario refers to and checks every setting; no simulation yet.
    fn prepare(&self, scenario: &Scenario) -> Result<Box<dyn Prepared>>;

    /// The robot's `validate`: its analytic model against the physics, returning the report and
    /// the planar model the physics ran. `None` (the default) when it has no analytic model.
    fn validator(&self) -> Option<Validator> {
        None
    }

    /// Runs a `validate` scenario through [`Robot::validator`], or says that this robot has
    /// none.
    fn validate(&self, scenario: &Scenario) -> Result<(Report, PlanarModel)> {
        match self.validator() {
            Some(run) => run(scenario),
            None => Err(scenario.error(format!(
                "robot '{}' has no analytic model to validate against; robots with one: {}",
                self.name(),
                validatable().join(", ")
            ))),
        }
    }

    /// Forgets what runs in this process have kept for later runs (see [`crate::cosim::memo`]).
    fn forget_kept(&self) {}
}

/// What every scenario file says that the shared CLI reads: whether it records by default and
/// the published figures it lists.
pub struct Common<'a> {
    /// `[record] enabled`.
    pub record_by_default: bool,
    /// `[reference]`: published figures by metric key.
    pub reference: &'a std::collections::BTreeMap<String, f64>,
    /// The model and schedule of the scenario's loop, for an FMU of its plant
    /// ([`Prepared::fmi_loop`]); `None`: the robot offers no FMU.
    pub fmi: Option<fmi::Loop<'a>>,
}

impl<'a> Common<'a> {
    /// A robot's common part from its `[record] enabled` and `[reference]`, with the loop of
    /// `model` on `schedule` offered as an FMU.
    pub fn with_fmu(
        record_by_default: bool,
        reference: &'a std::collections::BTreeMap<String, f64>,
        model: &'a PlanarModel,
        schedule: &'a crate::cosim::Schedule,
    ) -> Self {
        Common {
            record_by_default,
            reference,
            fmi: Some(fmi::Loop::new(model, schedule)),
        }
    }
}

/// A robot described by its functions: the registry's entries (a robot needing more can
/// implement [`Robot`] itself, as `tests/toy_robot.rs` does).
pub struct Entry {
    /// The name scenarios select it by.
    pub name: &'static str,
    /// [`Robot::prepare`].
    pub prepare: fn(&Scenario) -> Result<Box<dyn Prepared>>,
    /// [`Robot::validator`].
    pub validator: Option<Validator>,
    /// [`Robot::forget_kept`].
    pub forget_kept: fn(),
}

impl Robot for Entry {
    fn name(&self) -> &'static str {
        self.name
    }
    fn prepare(&self, scenario: &Scenario) -> Result<Box<dyn Prepared>> {
        (self.prepare)(scenario)
    }
    fn validator(&self) -> Option<Validator> {
        self.validator
    }
    fn forget_kept(&self) {
        (self.forget_kept)()
    }
}

/// A scenario prepared by its robot, ready to run (any number of times; each run is fresh).
pub trait Prepared: Send + Sync {
    /// The scenario file's record default and `[reference]` table.
    fn common(&self) -> Common<'_>;

    /// Whether the scenario asks for a recording by default (`[record] enabled`).
    fn record_by_default(&self) -> bool {
        self.common().record_by_default
    }

    /// The published figures the scenario lists under `[reference]`, by metric key.
    fn reference(&self) -> Vec<(String, f64)> {
        published(self.common().reference)
    }

    /// The keys of the robot's own metrics (flattened as in the tables, `key.name` for a
    /// per-name metric), known before the run.
    fn own_metric_names(&self) -> Vec<String>;

    /// The keys of every metric a run reports: the robot's own, then the supervisor's and the
    /// faults' (`safety.*`) when the scenario has them.
    fn metric_names(&self) -> Vec<String> {
        let mut names = self.own_metric_names();
        names.extend(crate::safety::metric_names(self.safety()));
        names
    }

    /// Runs the scenario, keeping the trace when `keep_trace` or a `sink` is given; the sink
    /// receives it in blocks while the run goes.
    fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput>;

    /// Runs the scenario without a sink.
    fn simulate(&self, keep_trace: bool) -> Result<RunOutput> {
        self.run(keep_trace, None)
    }

    /// The scenario's faults and supervisor, checked (`None` when it has neither, or when
    /// the robot has no hooks for them: then [`prepare`] refuses a scenario that asks).
    fn safety(&self) -> Option<&crate::safety::Plan> {
        None
    }

    /// Whether [`Prepared::table`] makes a table of a run (`rehabsim run --table`).
    fn has_table(&self) -> bool {
        false
    }

    /// The robot's table of a run whose trace was kept, as CSV text.
    fn table(&self, _output: &RunOutput) -> Option<String> {
        None
    }

    /// The model and schedule of the scenario's loop, for an FMU of its plant with the robot's
    /// controller inside (`rehabsim fmu --controller-inside`): [`Common::fmi`].
    fn fmi_loop(&self) -> Option<fmi::Loop<'_>> {
        self.common().fmi
    }

    /// The robot's external-controller face for an FMU (`src/robots/<robot>/fmi.rs`); `None`:
    /// the FMU can only run the robot's own controller.
    fn fmi_external(&self) -> Option<&dyn fmi::External> {
        None
    }
}

/// A scenario's `[reference]` table (published figures by metric key) as [`Prepared::reference`]
/// returns it.
pub fn published(reference: &std::collections::BTreeMap<String, f64>) -> Vec<(String, f64)> {
    reference.iter().map(|(k, v)| (k.clone(), *v)).collect()
}

/// Every robot this build knows: one line per robot.
pub static REGISTRY: &[&dyn Robot] = &[
    &cable_leg::ROBOT,
    &device::ROBOT,
    &romres::ROBOT,
    &sixbar::ROBOT,
    &stretch_test::ROBOT,
];

/// Robots a program using rehabsim as a library added to the registry ([`register`]).
static ADDED: std::sync::RwLock<Vec<&'static dyn Robot>> = std::sync::RwLock::new(Vec::new());

/// Adds a robot defined outside this crate to the registry of this process, so that every
/// shared entry point (`prepare`, `validate`, `compare`, `sweep`, the CLI's functions) finds it
/// by its name, as it finds the built-in ones. A name already taken is an error.
pub fn register(robot: &'static dyn Robot) -> Result<()> {
    let mut added = ADDED.write().unwrap_or_else(|e| e.into_inner());
    if REGISTRY
        .iter()
        .chain(added.iter())
        .any(|r| r.name() == robot.name())
    {
        return Err(crate::error::Error::Simulation(format!(
            "a robot named '{}' is already registered",
            robot.name()
        )));
    }
    added.push(robot);
    Ok(())
}

/// Every robot of this process: the built-in ones, then those [`register`]ed.
pub fn all() -> Vec<&'static dyn Robot> {
    let added = ADDED.read().unwrap_or_else(|e| e.into_inner());
    REGISTRY
        .iter()
        .copied()
        .chain(added.iter().copied())
        .collect()
}

/// Names of the robots this build knows.
pub fn names() -> Vec<&'static str> {
    all().iter().map(|r| r.name()).collect()
}

/// Names of the robots with an analytic model for `rehabsim validate`.
pub fn validatable() -> Vec<&'static str> {
    all()
        .iter()
        .filter(|r| r.validator().is_some())
        .map(|r| r.name())
        .collect()
}

/// The robot a scenario selects.
pub fn robot(scenario: &Scenario) -> Result<&'static dyn Robot> {
    let name = scenario.meta.robot.as_str();
    all().into_iter().find(|r| r.name() == name).ok_or_else(|| {
        scenario.error_at(
            "scenario.robot",
            format!(
                "scenario.robot = \"{name}\" is not a known robot; expected one of: {}",
                names().join(", ")
            ),
        )
    })
}

/// Prepares a scenario with its robot, and checks that every `[reference]` key names one of
/// the run's metrics (a typo there would otherwise print nothing beside the results). A
/// scenario with `[[fault]]` or `[supervisor]` on a robot without hooks for them is refused;
/// one with an acting supervisor is first run healthy (without its faults, no recording): a
/// supervisor that trips on the healthy run is mis-configured, and the error names the limit
/// it broke and when.
pub fn prepare(scenario: &Scenario) -> Result<Box<dyn Prepared>> {
    let (prepared, healthy) = prepare_checked(scenario)?;
    if let Some(healthy) = healthy {
        run_healthy(scenario, &healthy)?;
    }
    Ok(prepared)
}

/// The prepared scenario with its `[reference]` checked, and the healthy variant its
/// supervisor must pass, not yet run ([`prepare`] runs it first, [`prepare_concurrent`]
/// beside the faulted run).
fn prepare_checked(scenario: &Scenario) -> Result<(Box<dyn Prepared>, Option<Scenario>)> {
    let prepared = robot(scenario)?.prepare(scenario)?;
    check_reference(scenario, prepared.as_ref())?;
    let healthy = healthy_variant(scenario, prepared.as_ref())?;
    Ok((prepared, healthy))
}

/// The healthy scenario a supervised one must pass (`None`: no acting supervisor, nothing to
/// run); the error of faults or a supervisor on a robot without hooks for them.
fn healthy_variant(scenario: &Scenario, prepared: &dyn Prepared) -> Result<Option<Scenario>> {
    let Some(plan) = prepared.safety() else {
        if crate::safety::declared(scenario) {
            return Err(scenario.error(format!(
                "robot '{}' has no fault or supervisor hooks: remove [[fault]] and [supervisor]",
                scenario.meta.robot
            )));
        }
        return Ok(None);
    };
    match plan.limits.enabled {
        true => crate::safety::without_faults(scenario).map(Some),
        false => Ok(None),
    }
}

/// Runs `healthy`, the healthy variant of `scenario`: the error of its supervisor's trip.
fn run_healthy(scenario: &Scenario, healthy: &Scenario) -> Result<()> {
    let out = robot(healthy)?.prepare(healthy)?.simulate(false)?;
    crate::safety::healthy_trip(scenario, &out.metrics)
}

/// The healthy run of a supervised scenario on a thread of its own, while the faulted run goes
/// on ([`prepare_concurrent`]); the two share nothing, so each is what it would be alone.
pub struct HealthyCheck(std::thread::JoinHandle<Result<()>>);

impl HealthyCheck {
    /// Waits for the healthy run: the error of a supervisor that tripped on it.
    pub fn wait(self) -> Result<()> {
        self.0.join().unwrap_or_else(|panic| {
            let why = (panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(crate::error::Error::Simulation(format!(
                "the healthy run's thread panicked: {why}"
            )))
        })
    }
}

/// [`prepare`], with the healthy run of an acting supervisor started on a thread of its own
/// instead of before: its check, returned, must be waited for before the faulted run's
/// outputs are kept (on two cores a faulted scenario then takes about one run's time, not two).
pub fn prepare_concurrent(
    scenario: &Scenario,
) -> Result<(Box<dyn Prepared>, Option<HealthyCheck>)> {
    let (prepared, healthy) = prepare_checked(scenario)?;
    let check = healthy.map(|healthy| {
        let scenario = scenario.clone();
        HealthyCheck(std::thread::spawn(move || run_healthy(&scenario, &healthy)))
    });
    Ok((prepared, check))
}

/// Checks the `[reference]` keys of a prepared scenario against its metrics.
pub fn check_reference(scenario: &Scenario, prepared: &dyn Prepared) -> Result<()> {
    let known = prepared.metric_names();
    for (key, _) in prepared.reference() {
        if !known.contains(&key) {
            return Err(scenario.error_at(
                &format!("reference.{key}"),
                format!(
                    "reference.{key} names no metric of robot '{}' (a key meant for another section must come before [reference]); its metrics: {}",
                    scenario.meta.robot,
                    known.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

/// Prepares and runs a scenario in one call.
pub fn simulate(scenario: &Scenario, trace: bool) -> Result<RunOutput> {
    prepare(scenario)?.simulate(trace)
}

/// Forgets what runs in this process have kept for later runs (the cable leg's passive
/// references), so that the next run costs what it costs in a fresh process.
pub fn forget_kept() {
    for r in all() {
        r.forget_kept();
    }
}

/// Runs a validate scenario with its robot; returns the report and the planar model it ran.
pub fn validate(scenario: &Scenario) -> Result<(Report, PlanarModel)> {
    let name = scenario.meta.robot.as_str();
    match all().into_iter().find(|r| r.name() == name) {
        Some(r) => r.validate(scenario),
        None => Err(scenario.error(format!(
            "scenario.robot = \"{name}\" is not a known robot; robots with an analytic model: {}",
            validatable().join(", ")
        ))),
    }
}
