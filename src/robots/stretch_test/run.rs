//! The stretch test as an instance of the shared co-simulation loop ([`crate::cosim::run`]):
//! its plant and the run.
//!
//! # The plant
//! - The encoder: the engine's joint angle plus the scenario's Gaussian noise
//!   (`sensors.angle_noise_rad`, stream [`stream::SENSORS`]).
//! - The motor: a torque source at the joint, the command clipped to `motor.max_torque_nm`;
//!   it reports the torque it delivered over the last period to the controller.
//! - The body: the patient model ([`crate::human::patient`]) stepped every physics step with
//!   the joint's anatomical angle and rate (the URDF's joint coordinate is the anatomical
//!   angle: flexion, at the ankle dorsiflexion, positive) and no voluntary torque (relaxed),
//!   its total applied as a joint effort beside the motor's.

use super::controller::{Command, Controller, Measured, Sensors};
use super::metrics::{Accumulator, Pass};
use super::recording::{self, Recorder, Sample};
use super::Setup;
use crate::cosim::noise::{stream, Gaussian};
use crate::cosim::{self, ControlInstant, Flow, JointState, Plant};
use crate::error::Result;
use crate::human::patient::{JointInput, PatientModel, PatientState};
use crate::physics::World;
use crate::robots::RunOutput;
use crate::trace::{Trace, TraceSink};

/// The limb, the motor and the body: the plant side of the loop.
struct StretchPlant<'a> {
    setup: &'a Setup,
    patient: Option<(&'a PatientModel, PatientState)>,
    noise: Gaussian,
    delivered_nm: Option<f64>,
    acc: Accumulator,
    rec: Option<Recorder>,
    /// The latest reading and the pass it belongs to.
    latest: Option<(Option<usize>, Measured)>,
}

impl Plant for StretchPlant<'_> {
    type Sensors = Sensors;
    type Command = Command;

    fn sense(&mut self, _world: &World, state: &JointState, at: ControlInstant) -> Sensors {
        let sd = self.setup.file.sensors.angle_noise_rad;
        Sensors {
            t_s: at.t_s,
            angle_rad: self.noise.add(state.q[0], sd),
            delivered_nm: self.delivered_nm,
        }
    }

    fn commanded(
        &mut self,
        _world: &World,
        state: &JointState,
        at: ControlInstant,
        _sensors: &Sensors,
        cmd: &Command,
        trace: Option<&mut Trace>,
    ) -> Result<Flow> {
        if let Some(m) = cmd.measured {
            let pass = self.acc.measured(&m);
            if let (Some(i), Some(rec)) = (pass, self.rec.as_mut()) {
                rec.reading(i, &m);
            }
            self.latest = Some((pass, m));
        }
        if let (Some(rec), Some(trace), true) = (self.rec.as_ref(), trace, at.sample) {
            rec.sample(
                trace,
                Sample {
                    t: at.t_s,
                    step: at.step as i64,
                    q: state.q[0],
                    cmd,
                    delivered_nm: self.delivered_nm.unwrap_or(0.0),
                    reading: self.latest,
                    patient: self.patient.as_ref().map(|(_, s)| &s.out[0]),
                },
            );
        }
        Ok(Flow::Continue)
    }

    fn actuate(
        &mut self,
        world: &mut World,
        state: &JointState,
        cmd: &Command,
        _step: u64,
        t_s: f64,
    ) {
        let max = self.setup.file.motor.max_torque_nm;
        let delivered = cmd.torque_nm.clamp(-max, max);
        let body = match self.patient.as_mut() {
            Some((model, st)) => {
                let dt = self.setup.schedule.dt_s;
                let input = JointInput {
                    angle_rad: state.q[0],
                    rate_radps: state.qd[0],
                    voluntary_nm: 0.0,
                };
                model.step(st, t_s, dt, &[input]);
                let out = st.out[0];
                self.acc.model_reflex(t_s, state.q[0], out.reflex_active);
                out.total_nm()
            }
            None => 0.0,
        };
        world.apply_joint_effort(0, delivered + body);
        self.delivered_nm = Some(delivered);
        self.acc.motor(delivered);
    }

    fn stepped(&mut self, _world: &World, state: &JointState, _step: u64, t_s: f64) {
        let desired = self.setup.protocol.desired(t_s);
        self.acc.physics_step(t_s, desired, state.q[0], state.qd[0]);
    }
}

/// What one simulation left.
struct SimOut {
    outcome: cosim::Outcome,
    physics_steps: u64,
    acc: Accumulator,
}

impl Setup {
    /// Runs the scenario, keeping the trace when `keep_trace` or a `sink` is given; with a sink
    /// (the run writes a recording), also writes `record.png` when the scenario names one, in
    /// the recording's folder.
    pub fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
        let png = match (&sink, &self.file.record.png) {
            (Some(s), Some(name)) => Some(s.beside(std::path::Path::new(name))),
            _ => None,
        };
        let recording = sink.is_some();
        let out = self.simulate(keep_trace || recording, sink)?;
        if let Some(png) = png {
            recording::write_png(self, out.acc.passes(), out.acc.catch_rad(), &png)?;
        }
        Ok(self.output(out))
    }

    /// Runs the scenario without a recording and returns, beside its output, every pass's
    /// readings (the resistance against angle the metrics are made of).
    pub fn run_passes(&self) -> Result<(RunOutput, Vec<Pass>)> {
        let out = self.simulate(false, None)?;
        let passes = out.acc.passes().to_vec();
        Ok((self.output(out), passes))
    }

    fn output(&self, out: SimOut) -> RunOutput {
        RunOutput::from_outcome(
            &self.file.scenario,
            super::NAME,
            out.outcome,
            out.physics_steps,
            out.acc.finish(),
            &self.file.reference,
        )
    }

    /// The controller with the scenario's settings and its model of the limb.
    pub fn controller(&self) -> Controller {
        Controller::new(
            self.controller_settings(),
            self.limb_model,
            self.protocol.clone(),
        )
    }

    fn simulate(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<SimOut> {
        let mut world = World::new(&self.model, &self.physics_settings())?;
        let q0 = self.protocol.desired(0.0).0;
        world.set_state(&[q0], &[0.0])?;
        let seed = self.file.scenario.seed;
        let (rec, trace) = keep_trace.then(|| Recorder::declare(self)).unzip();
        let mut plant = StretchPlant {
            setup: self,
            patient: self
                .patient
                .as_ref()
                .map(|p| (p, p.start(seed, &[q0], self.schedule.dt_s))),
            noise: Gaussian::new(seed, stream::SENSORS),
            delivered_nm: None,
            acc: Accumulator::new(self),
            rec,
            latest: None,
        };
        let mut controller = self.controller();
        let outcome = cosim::run(
            &self.model,
            &mut world,
            &self.schedule,
            &mut plant,
            &mut controller,
            trace,
            sink,
        )?;
        Ok(SimOut {
            outcome,
            physics_steps: world.steps(),
            acc: plant.acc,
        })
    }
}
