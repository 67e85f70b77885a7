//! The FMI 2.0 co-simulation face of a scenario: what an FMU of the plant offers an importing
//! tool (Simulink, OpenModelica, Dymola, FMPy), and the pieces the C functions of the `fmu/`
//! crate call.
//!
//! An FMU instance runs the robot's normal loop ([`crate::cosim::run`]) in a coroutine of
//! its own ([`instance`]), so a run driven through the FMU is the built-in run, step for step:
//! - **external controller** (the default): the robot's controller is replaced by a [`Remote`],
//!   a [`crate::cosim::Controller`] whose `update` hands the sensors to the host through a
//!   [`Port`] and waits for the host's next command (the FMU's inputs). The robot says, in its
//!   own folder (`src/robots/<robot>/fmi.rs`, an [`External`]), which inputs its actuators take,
//!   which outputs its sensors give and how they convert;
//! - **controller inside** (`rehabsim fmu --controller-inside`): the robot's own run, paced by
//!   the host's `doStep` through the loop's tap ([`crate::cosim::tap`]). Any robot has it.
//!
//! Both add the truth a researcher logs, marked as such: every joint's coordinate and rate from
//! the engine (`truth.<joint>.q`, `truth.<joint>.qd`), read by the tap at each control instant.
//! Parameters are scenario keys ([`External::parameters`]): set before the end of
//! initialisation, they become `--set` overrides of the scenario in the FMU's resources.
//!
//! `fmi2GetFMUstate` is not offered (`canGetAndSetFMUstate="false"`): rapier's sets are `Clone`,
//! but a run's state is not only the engine's: it is every robot plant's and controller's
//! state (noise streams, delay lines, filters, accumulators, the trace), held in the loop's
//! frame on the run's own stack, and none of those types is `Clone` through the robot interface.

pub mod description;
pub mod export;
pub mod instance;
pub mod zip;

pub use crate::robots::fmi::{identifier, External, Loop, Port, Remote, Signal};

use crate::error::Result;
use crate::model::PlanarModel;
use crate::scenario::Scenario;

/// The FMU's model identifier: its binary is `binaries/linux64/rehabsim_fmu.so`.
pub const MODEL_IDENTIFIER: &str = "rehabsim_fmu";

/// The name of the FMU's manifest inside `resources/`.
pub const MANIFEST: &str = "fmu.toml";

/// Who controls the plant of an FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The host, through the inputs.
    External,
    /// The robot's own controller (the FMU has no inputs).
    Inside,
}

impl Mode {
    /// The manifest's word for it.
    pub fn word(self) -> &'static str {
        match self {
            Mode::External => "external",
            Mode::Inside => "inside",
        }
    }
}

/// What a variable is to the importer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the host every step.
    Input,
    /// A sensor the controller may read.
    Output,
    /// Truth from the engine, for logging (an output, described as truth).
    Truth,
    /// A constant the FMU computes (the controller's model estimate).
    Constant,
    /// A scenario key, set before the end of initialisation.
    Parameter,
}

/// One real variable of the FMU, with its value reference (its index).
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// The signal.
    pub signal: Signal,
    /// What it is to the importer.
    pub causality: Causality,
    /// For a parameter: its scenario key.
    pub key: Option<&'static str>,
}

/// The FMU's variables for a prepared scenario in a mode, in value-reference order: inputs,
/// sensor outputs, truth, constants, parameters. Plus one string parameter, `rrd` (value
/// reference 0 among strings): the recording the FMU writes when it terminates.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Every real variable; its index is its value reference.
    pub reals: Vec<Variable>,
    /// Control period, s: every communication step is a whole number of them.
    pub period_s: f64,
    /// The mode.
    pub mode: Mode,
}

impl Layout {
    /// The layout of `scenario` prepared as `prepared`, in `mode`; an error when the robot has no
    /// face for that mode.
    pub fn of(
        scenario: &Scenario,
        prepared: &dyn crate::robots::Prepared,
        mode: Mode,
    ) -> Result<Layout> {
        let robot = &scenario.meta.robot;
        let lp = prepared
            .fmi_loop()
            .ok_or_else(|| scenario.error(format!("robot '{robot}' offers no FMU of its plant")))?;
        let mut reals = Vec::new();
        let mut push = |signals: Vec<Signal>, causality| {
            reals.extend(signals.into_iter().map(|signal| Variable {
                signal,
                causality,
                key: None,
            }))
        };
        let external = prepared.fmi_external();
        match (mode, external) {
            (Mode::External, Some(ext)) => {
                push(ext.inputs(), Causality::Input);
                push(ext.outputs(), Causality::Output);
            }
            (Mode::External, None) => {
                return Err(scenario.error(format!(
                    "robot '{robot}' has no external-controller FMU yet; export it with its controller inside (rehabsim fmu --controller-inside)"
                )))
            }
            (Mode::Inside, _) => {}
        }
        push(truth_signals(lp.model), Causality::Truth);
        if let Some(ext) = external {
            if mode == Mode::External {
                push(ext.constants(), Causality::Constant);
            }
            for (key, signal) in ext.parameters() {
                reals.push(Variable {
                    signal,
                    causality: Causality::Parameter,
                    key: Some(key),
                });
            }
        }
        let s = lp.schedule;
        Ok(Layout {
            reals,
            period_s: s.dt_s * s.steps_per_control as f64,
            mode,
        })
    }

    /// The value references of the variables of one causality, in order.
    pub fn refs(&self, causality: Causality) -> Vec<usize> {
        (0..self.reals.len())
            .filter(|&i| self.reals[i].causality == causality)
            .collect()
    }
}

/// The truth outputs of a model: every joint's coordinate and rate, from the engine.
pub fn truth_signals(model: &PlanarModel) -> Vec<Signal> {
    model
        .joints
        .iter()
        .flat_map(|j| {
            crate::robots::fmi::joint_signals(
                "truth",
                j,
                |what| format!("Truth (engine, no noise): joint '{}' {what}", j.name),
                format!("Truth (engine, no noise): joint '{}' rate", j.name),
            )
        })
        .collect()
}
