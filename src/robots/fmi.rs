//! The robot-facing half of the FMU (`crate::fmi` has the rest): what a robot declares in its
//! `fmi.rs` for an FMU of its plant with the host's controller ([`External`]: its inputs,
//! outputs, constants and parameters, and a run with a [`Remote`] controller behind a
//! [`Port`]), and what [`super::Prepared`] hands the FMU of its loop ([`Loop`]).

use crate::cosim::Controller;
use crate::error::Result;
use crate::model::PlanarModel;
use crate::robots::RunOutput;

/// One scalar of the FMU's interface, as a robot declares it.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// Its FMI name (structured: `cable1.tension`).
    pub name: String,
    /// Its unit (`N`, `N.m`, `rad`, `rad/s`, `m`, `m/s`, `kg`, `kg.m2`, `s`, `m/s2`; `""`:
    /// none).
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
}

/// The host's side of a [`Remote`] controller: at every control instant, the outputs (what the
/// sensors read) go out and the inputs (the next command) come back.
pub trait Port {
    /// Hands `outputs` to the host and waits for its inputs, written into `inputs` (which holds
    /// the previous ones; left as they are when the host has stopped the run).
    fn exchange(&mut self, outputs: &[f64], inputs: &mut [f64]);
}

/// A controller on the far side of a [`Port`]: the robot's sensors converted to outputs by
/// `read`, the host's inputs to the robot's command by `command`.
pub struct Remote<'p, S, C> {
    port: &'p mut dyn Port,
    outputs: Vec<f64>,
    inputs: Vec<f64>,
    read: fn(&S, &mut [f64]),
    command: fn(&[f64]) -> C,
}

impl<'p, S, C> Remote<'p, S, C> {
    /// A remote controller with `n_outputs` outputs and the inputs' start values `inputs`.
    pub fn new(
        port: &'p mut dyn Port,
        n_outputs: usize,
        inputs: Vec<f64>,
        read: fn(&S, &mut [f64]),
        command: fn(&[f64]) -> C,
    ) -> Self {
        Remote {
            port,
            outputs: vec![0.0; n_outputs],
            inputs,
            read,
            command,
        }
    }
}

impl<S, C> Controller for Remote<'_, S, C> {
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
