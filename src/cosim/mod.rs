//! The co-simulation loop every robot runs through, and the pieces every robot's run shares.
//!
//! A run is a Drake-style diagram of three parts that only meet here:
//! - the **plant** ([`Plant`]): the robot's side of the physics. It reads the sensors from the
//!   engine (with their noise and delay), applies the held command through the actuators and the
//!   body's own forces (patient, natural resistive torques, friction) every physics step, and
//!   observes (metrics, the trace);
//! - the **controller** ([`Controller`]): it sees the sensors, returns a command, and never
//!   touches the [`World`] or rapier (the trait gives it nothing else to see);
//! - the **engine**: the [`World`], stepped by [`run`].
//!
//! [`run`] steps the physics at `dt`, runs the controller every `steps_per_control` steps and
//! holds its command in between (zero-order hold), reads the joint state from the engine once
//! per step, stops a diverged run (a non-finite coordinate, or a joint faster than its bound,
//! named with its unit: rad/s for revolute, m/s for prismatic joints) and an interrupted one
//! (Ctrl-C, polled at control instants), refuses a recording that would not fit in memory,
//! hands the trace to a [`TraceSink`] in blocks while it grows, and marks a run that stopped
//! early with a final `INCOMPLETE` event.
//!
//! Shared pieces: [`noise`] (seeded Gaussian streams and delay lines), [`tracking`] (the
//! tracking-error metrics and the run's classification), [`memo`] (results kept between runs of
//! one process), [`initial`] (q0 from `[initial]`).

pub mod initial;
pub mod memo;
pub mod noise;
pub mod tap;
pub mod tracking;

use crate::error::{Error, Result};
use crate::model::{JointKind, PlanarModel};
use crate::physics::World;
use crate::scenario::{PhysicsSection, Scenario};
use crate::trace::{Trace, TraceSink, SINK_BLOCK};

/// A controller behind its port: it reads [`Controller::Sensors`] and returns a
/// [`Controller::Command`], which the loop holds until its next period. It is given nothing
/// else: no [`World`], no engine.
pub trait Controller {
    /// What it reads at a control instant.
    type Sensors;
    /// What it decides.
    type Command;
    /// One control step.
    fn update(&mut self, sensors: &Self::Sensors) -> Self::Command;
}

/// The joint coordinates and rates the loop reads from the engine (model convention, one per
/// joint of the model, rad or m and rad/s or m/s).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointState {
    /// Coordinates.
    pub q: Vec<f64>,
    /// Rates.
    pub qd: Vec<f64>,
}

impl JointState {
    fn read(&mut self, world: &World) {
        world.joint_positions(&mut self.q);
        world.joint_velocities(&mut self.qd);
    }
}

/// A control instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlInstant {
    /// Control step, from 0.
    pub k: u64,
    /// Physics step at the instant.
    pub step: u64,
    /// Time, s.
    pub t_s: f64,
    /// Whether the trace takes a sample at this instant: every
    /// [`Schedule::control_steps_per_sample`]th control step, from the first.
    pub sample: bool,
}

/// Whether the run goes on after a control instant.
#[derive(Clone, Debug, PartialEq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop here; the run is incomplete for this reason.
    Stop(String),
}

/// What the control task does at an instant (a timing fault, `crate::safety`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Timing {
    /// It runs and its command acts at once.
    OnTime,
    /// It misses the period: the controller does not run, the command in force stays.
    Missed,
    /// It runs late: its command acts from the next control instant, the one in force stays
    /// until then.
    Late,
}

/// The robot's side of the physics (see the module docs).
pub trait Plant {
    /// What its sensors deliver to the controller.
    type Sensors;
    /// What its actuators take from the controller.
    type Command;

    /// Reads the sensors at a control instant from the engine's state.
    fn sense(&mut self, world: &World, state: &JointState, at: ControlInstant) -> Self::Sensors;

    /// Takes note of the controller's new command at a control instant (before it acts):
    /// metrics, the trace sample (when `trace` is kept), events.
    fn commanded(
        &mut self,
        world: &World,
        state: &JointState,
        at: ControlInstant,
        sensors: &Self::Sensors,
        command: &Self::Command,
        trace: Option<&mut Trace>,
    ) -> Result<Flow>;

    /// Before every physics step `step` (starting at `t_s`): applies the held command through
    /// the actuators and the plant's own forces, for this step.
    fn actuate(
        &mut self,
        world: &mut World,
        state: &JointState,
        command: &Self::Command,
        step: u64,
        t_s: f64,
    );

    /// After every physics step: the engine's new state, at `t_s` (the end of step `step`).
    fn stepped(&mut self, world: &World, state: &JointState, step: u64, t_s: f64);

    /// At a control instant, before the sensors are read: whether the control task runs on
    /// time (a plant with timing faults says otherwise). The default: always on time.
    fn timing(&mut self, _state: &JointState, _at: ControlInstant) -> Timing {
        Timing::OnTime
    }
}

/// The timing and bounds of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    /// Physics step, s.
    pub dt_s: f64,
    /// Physics steps per control period (≥ 1).
    pub steps_per_control: u64,
    /// Physics steps in the run.
    pub total_steps: u64,
    /// Control steps per trace sample (≥ 1): the loop marks every such control instant
    /// [`ControlInstant::sample`], and the memory estimate counts that many samples.
    pub control_steps_per_sample: u64,
    /// A revolute joint faster than this has diverged, rad/s (`physics.max_joint_speed_radps`).
    pub max_speed_radps: f64,
    /// A prismatic joint faster than this has diverged, m/s (`physics.max_joint_speed_mps`).
    pub max_speed_mps: f64,
}

impl Schedule {
    /// The schedule of a scenario whose controller runs every `period_s` (scenario key
    /// `period_key`), which must be a whole number of physics steps.
    pub fn from_scenario(
        scenario: &Scenario,
        physics: &PhysicsSection,
        period_s: f64,
        period_key: &str,
    ) -> Result<Schedule> {
        scenario.check_physics(physics)?;
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(scenario.error_at(
                period_key,
                format!("{period_key} must be a positive number of seconds, got {period_s}"),
            ));
        }
        let dt = physics.dt_s;
        let ratio = period_s / dt;
        if (ratio - ratio.round()).abs() > 1e-6 || ratio.round() < 1.0 {
            return Err(scenario.error_at(
                period_key,
                format!(
                    "{period_key} = {period_s} must be a whole multiple of physics.dt_s = {dt}"
                ),
            ));
        }
        Ok(Schedule {
            dt_s: dt,
            steps_per_control: ratio.round() as u64,
            total_steps: (scenario.meta.duration_s / dt).round() as u64,
            control_steps_per_sample: 1,
            max_speed_radps: physics.max_joint_speed_radps,
            max_speed_mps: physics.max_joint_speed_mps,
        })
    }

    /// The same schedule with a trace sample every `sample_period_s` (scenario key `key`),
    /// which must be a whole number of control periods.
    pub fn sampled_every(
        self,
        scenario: &Scenario,
        key: &str,
        sample_period_s: f64,
    ) -> Result<Schedule> {
        let period_s = self.dt_s * self.steps_per_control as f64;
        let ratio = sample_period_s / period_s;
        if !(ratio.is_finite() && ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-6) {
            return Err(scenario.error_at(
                key,
                format!(
                    "{key} = {sample_period_s} must be a whole multiple of the control period ({period_s} s)"
                ),
            ));
        }
        Ok(Schedule {
            control_steps_per_sample: ratio.round() as u64,
            ..self
        })
    }

    /// Control steps in the run: one at t = 0 and every period after it, before the end.
    pub fn control_steps(&self) -> u64 {
        self.total_steps.div_ceil(self.steps_per_control.max(1))
    }
}

/// The most memory a kept trace may hold, bytes.
pub const TRACE_MEMORY_LIMIT_BYTES: f64 = 4e9;

/// What a run left.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// Why it stopped early, if it did.
    pub incomplete: Option<String>,
    /// Physics steps taken.
    pub steps_run: u64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// The trace (empty when none was kept).
    pub trace: Trace,
}

/// Why a joint state is a diverged one, if it is: the joint, the quantity and its unit.
pub fn divergence(model: &PlanarModel, state: &JointState, schedule: &Schedule) -> Option<String> {
    for (j, joint) in model.joints.iter().enumerate() {
        let (q, qd) = (state.q[j], state.qd[j]);
        let (what, unit, bound, key) = match joint.kind {
            JointKind::Revolute { .. } => (
                "angle",
                "rad/s",
                schedule.max_speed_radps,
                "physics.max_joint_speed_radps",
            ),
            JointKind::Prismatic { .. } => (
                "position",
                "m/s",
                schedule.max_speed_mps,
                "physics.max_joint_speed_mps",
            ),
        };
        if !q.is_finite() {
            return Some(format!("joint '{}' {what} = {q}", joint.name));
        }
        if !qd.is_finite() || qd.abs() > bound {
            return Some(format!(
                "joint '{}' speed = {qd} {unit} (bound {key} = {bound})",
                joint.name
            ));
        }
    }
    None
}

/// Refuses a trace that would not fit in memory, before the run.
pub fn check_trace_memory(trace: &Trace, schedule: &Schedule) -> Result<()> {
    let samples = schedule.control_steps() / schedule.control_steps_per_sample.max(1) + 1;
    let bytes = samples as f64 * trace.bytes_per_sample();
    if bytes > TRACE_MEMORY_LIMIT_BYTES {
        return Err(Error::Simulation(format!(
            "recording {samples} samples would hold about {:.1} GB in memory (limit {:.0} GB): shorten scenario.duration_s, lengthen the control period, or run without a recording (--no-rrd)",
            bytes / 1e9,
            TRACE_MEMORY_LIMIT_BYTES / 1e9
        )));
    }
    Ok(())
}

/// Runs `plant` and `controller` on `world` (already in its initial state) for
/// `schedule.total_steps` physics steps; keeps `trace` when given one (declared, empty) and
/// hands it to `sink` in blocks as it grows.
pub fn run<P, C>(
    model: &PlanarModel,
    world: &mut World,
    schedule: &Schedule,
    plant: &mut P,
    controller: &mut C,
    mut trace: Option<Trace>,
    mut sink: Option<&mut dyn TraceSink>,
) -> Result<Outcome>
where
    P: Plant,
    C: Controller<Sensors = P::Sensors, Command = P::Command>,
{
    if let Some(t) = &trace {
        check_trace_memory(t, schedule)?;
    }
    let n = model.ndofs();
    let mut state = JointState {
        q: vec![0.0; n],
        qd: vec![0.0; n],
    };
    state.read(world);
    let dt = schedule.dt_s;
    let spc = schedule.steps_per_control.max(1);
    let mut held: Option<C::Command> = None;
    let mut pending: Option<C::Command> = None;
    let mut sent = 0usize;
    let mut incomplete = None;
    let mut steps_run = 0u64;
    for step in 0..schedule.total_steps {
        let t = step as f64 * dt;
        if let Some(why) = divergence(model, &state, schedule) {
            incomplete = Some(format!("diverged at t = {t:.4} s: {why}"));
            break;
        }
        if step.is_multiple_of(spc) {
            if crate::interrupt::requested() {
                incomplete = Some(format!("interrupted (Ctrl-C) at t = {t:.4} s"));
                break;
            }
            let k = step / spc;
            let at = ControlInstant {
                k,
                step,
                t_s: t,
                sample: k.is_multiple_of(schedule.control_steps_per_sample.max(1)),
            };
            if let Flow::Stop(why) = tap::at_instant(&state, at) {
                incomplete = Some(format!("{why} (at t = {t:.4} s)"));
                break;
            }
            let timing = plant.timing(&state, at);
            if let Some(late) = pending.take() {
                held = Some(late);
            }
            let sensors = plant.sense(world, &state, at);
            let flow = match timing {
                Timing::Missed => Flow::Continue,
                Timing::OnTime | Timing::Late => {
                    let command = controller.update(&sensors);
                    let flow =
                        plant.commanded(world, &state, at, &sensors, &command, trace.as_mut())?;
                    match (timing, held.is_some()) {
                        (Timing::Late, true) => pending = Some(command),
                        _ => held = Some(command),
                    }
                    flow
                }
            };
            if let (Some(t), Some(sink)) = (trace.as_ref(), sink.as_deref_mut()) {
                if t.len() - sent >= SINK_BLOCK {
                    sink.samples(t, sent..t.len())?;
                    sent = t.len();
                }
            }
            if let Flow::Stop(why) = flow {
                incomplete = Some(format!("{why} (at t = {t:.4} s)"));
                break;
            }
        }
        steps_run = step + 1;
        if let Some(command) = held.as_ref() {
            plant.actuate(world, &state, command, step, t);
        }
        world.step();
        state.read(world);
        plant.stepped(world, &state, step, (step + 1) as f64 * dt);
    }
    let kept = trace.is_some();
    let mut trace = trace.unwrap_or_default();
    if let (Some(why), true) = (&incomplete, kept) {
        let t = steps_run as f64 * dt;
        trace.event(
            t,
            steps_run as i64,
            format!("INCOMPLETE: the run stopped early, {why}"),
        );
    }
    Ok(Outcome {
        incomplete,
        steps_run,
        sim_time_s: steps_run as f64 * dt,
        trace,
    })
}
