//! The robot-facing half of the FMU (`crate::fmi` has the rest): what a robot declares in its
//! `fmi.rs` for an FMU of its plant with the host's controller ([`External`]: its inputs,
//! outputs, constants and parameters, and a run with a [`Remote`] controller behind a
//! [`Port`]), and what [`super::Prepared`] hands the FMU of its loop ([`Loop`]).

use crate::cosim::Controller;
use crate::error::Result;
use crate::model::{JointKind, PlanarModel};
use crate::robots::RunOutput;

/// One scalar of the FMU's interface, as a robot declares it.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// Its FMI name (structured: `cable1.tension`).
    pub name: String,
    /// Its unit (one of `crate::fmi::description`'s: `N`, `N.m`, `N/m`, `N.s/m`, `rad`,
    /// `rad/s`, `m`, `m/s`, `kg`, `kg.m2`, `s`, `m/s2`, ...; `""`: none).
    pub unit: &'static str,
    /// What it is.
    pub description: String,
    /// Start value (inputs) or value (constants).
    pub start: f64,
}

impl Signal {
    /// A signal with start value 0.
    pub fn new(
        name: impl Into<String>,
        unit: &'static str,
        description: impl Into<String>,
    ) -> Self {
        Signal {
            name: name.into(),
            unit,
            description: description.into(),
            start: 0.0,
        }
    }

    /// The same with start value `start`.
    pub fn start(self, start: f64) -> Self {
        Signal { start, ..self }
    }

    /// A scenario key offered as a parameter ([`External::parameters`]): the key, and its
    /// signal of the same name with the prepared scenario's value `start`.
    pub fn parameter(
        key: &'static str,
        unit: &'static str,
        description: &str,
        start: f64,
    ) -> (&'static str, Signal) {
        (key, Signal::new(key, unit, description).start(start))
    }
}

/// A joint's units and what its coordinate is: (coordinate, rate, effort, `"angle"` or
/// `"position"`).
pub fn joint_units(kind: JointKind) -> (&'static str, &'static str, &'static str, &'static str) {
    match kind {
        JointKind::Revolute { .. } => ("rad", "rad/s", "N.m", "angle"),
        JointKind::Prismatic { .. } => ("m", "m/s", "N", "position"),
    }
}

/// A joint's coordinate and rate as the signals `<prefix>.<joint>.q` and `<prefix>.<joint>.qd`,
/// in the joint's units; `describe(what)` gives the coordinate's description from `"angle"` or
/// `"position"`, and `rate` the rate's.
pub fn joint_signals(
    prefix: &str,
    joint: &crate::model::Joint,
    describe: impl FnOnce(&str) -> String,
    rate: String,
) -> [Signal; 2] {
    let (q, qd, _, what) = joint_units(joint.kind);
    let name = identifier(&joint.name);
    [
        Signal::new(format!("{prefix}.{name}.q"), q, describe(what)),
        Signal::new(format!("{prefix}.{name}.qd"), qd, rate),
    ]
}

/// The host's side of a [`Remote`] controller: at every control instant, the outputs (what the
/// sensors read) go out and the inputs (the next command) come back.
pub trait Port {
    /// Hands `outputs` to the host and waits for its inputs, written into `inputs` (which holds
    /// the previous ones; left as they are when the host has stopped the run).
    fn exchange(&mut self, outputs: &[f64], inputs: &mut [f64]);
}

/// A controller on the far side of a [`Port`]: the robot's sensors converted to outputs by
/// `read`, the host's inputs to the robot's command by `command` (functions or closures: a
/// robot whose conversion depends on its data, as the device's motor/cable split, captures it).
pub struct Remote<'p, S, C, R, K> {
    port: &'p mut dyn Port,
    outputs: Vec<f64>,
    inputs: Vec<f64>,
    read: R,
    command: K,
    _types: std::marker::PhantomData<fn(&S) -> C>,
}

impl<'p, S, C, R, K> Remote<'p, S, C, R, K>
where
    R: FnMut(&S, &mut [f64]),
    K: FnMut(&[f64]) -> C,
{
    /// A remote controller with `n_outputs` outputs and the inputs' start values `inputs`.
    pub fn new(
        port: &'p mut dyn Port,
        n_outputs: usize,
        inputs: Vec<f64>,
        read: R,
        command: K,
    ) -> Self {
        Remote {
            port,
            outputs: vec![0.0; n_outputs],
            inputs,
            read,
            command,
            _types: std::marker::PhantomData,
        }
    }
}

impl<S, C, R, K> Controller for Remote<'_, S, C, R, K>
where
    R: FnMut(&S, &mut [f64]),
    K: FnMut(&[f64]) -> C,
{
    type Sensors = S;
    type Command = C;
    fn update(&mut self, sensors: &S) -> C {
        (self.read)(sensors, &mut self.outputs);
        self.port.exchange(&self.outputs, &mut self.inputs);
        (self.command)(&self.inputs)
    }
}

/// A robot's external-controller face (its `fmi.rs`): the FMU's inputs are its actuator
/// commands, its outputs what its controller sees.
pub trait External: Sync {
    /// The inputs, in the order [`External::run_external`]'s command conversion reads them,
    /// with their start values (what the actuators hold before the first command).
    fn inputs(&self) -> Vec<Signal>;
    /// The sensor outputs, in the order its sensor conversion writes them.
    fn outputs(&self) -> Vec<Signal>;
    /// Constants a controller written outside needs (its model estimate), as FMI calculated
    /// parameters with their values.
    fn constants(&self) -> Vec<Signal> {
        Vec::new()
    }
    /// Scenario keys offered as parameters: the dotted key, and the signal with the value the
    /// prepared scenario has (from the file or the section's default).
    fn parameters(&self) -> Vec<(&'static str, Signal)> {
        Vec::new()
    }
    /// Runs the scenario with the host's controller behind `port` (a [`Remote`] in place of the
    /// robot's own), keeping the trace when `keep_trace`.
    fn run_external(&self, port: &mut dyn Port, keep_trace: bool) -> Result<RunOutput>;
}

/// What the FMU needs of a prepared scenario's loop: the model it steps and its schedule.
#[derive(Clone, Copy)]
pub struct Loop<'a> {
    /// The planar model (its joints name the truth outputs).
    pub model: &'a PlanarModel,
    /// The run's schedule (its control period is the FMU's smallest communication step).
    pub schedule: &'a crate::cosim::Schedule,
}

impl<'a> Loop<'a> {
    /// The loop of `model` run on `schedule`.
    pub fn new(model: &'a PlanarModel, schedule: &'a crate::cosim::Schedule) -> Self {
        Loop { model, schedule }
    }
}

/// A name as an FMI structured-name identifier: letters, digits and `_`, not starting with a
/// digit.
pub fn identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.chars().next().is_none_or(|c| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}
