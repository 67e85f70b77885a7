//! The cable leg as an instance of the shared co-simulation loop ([`crate::cosim::run`]): its
//! plant (sensors, cables, the body's torques, metrics, record) and the runs a scenario makes.
//!
//! # Sensors
//! - Joint encoders: the engine's angles and rates plus the scenario's Gaussian noise.
//! - Torque meters, Eq. (16)–(17): the net torque τ_net = M(θ)θ̈ + C′(θ, θ̇)θ̇ is what the
//!   meters at hip and knee measure. It is taken from the **engine's motion**: at each control
//!   instant k, the inverse dynamics of the true leg (from the URDF) applied to the engine's
//!   velocity change over the first physics step of the period (θ̈ = Δθ̇ / dt), plus the meter
//!   noise, delivered at k + 1 (the paper's one-step delay). Everything the engine applies
//!   reaches it: the cables as the physics received them, gravity, springs and damping, the
//!   natural resistive torques, the patient, the joint limits, and every difference between the
//!   engine and the derived model.

use super::controller::resistance::ResistanceController;
use super::controller::{Case, Command, Controller, Sensors, Trajectory};
use super::metrics::Accumulator;
use super::patient::{AssistivePatient, DriveModel, DrivingPatient, EffortModel};
use super::recording::{Recorder, Sample};
use super::reference::{self, Reference};
use super::Setup;
use crate::cosim::noise::stream;
use crate::cosim::noise::Gaussian;
use crate::cosim::{self, ControlInstant, Flow, JointState, Plant};
use crate::error::Result;
use crate::human::patient::{JointInput, PatientState};
use crate::metrics::Metrics;
use crate::physics::World;
use crate::robots::RunOutput;
use crate::trace::{Trace, TraceSink};
use nalgebra::{Vector2, Vector4};

/// A run's inputs, one entry per control step.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedInputs {
    /// Cable tensions, N.
    pub forces_n: Vec<[f64; 4]>,
    /// Patient torques (hip, knee), N·m.
    pub patient_nm: Vec<[f64; 2]>,
}

/// What one simulation left.
pub(super) struct SimOut {
    pub incomplete: Option<String>,
    pub sim_time_s: f64,
    pub physics_steps: u64,
    pub metrics: Metrics,
    pub trace: Trace,
    pub inputs: RecordedInputs,
    pub per_cycle: Vec<(String, Vec<f64>)>,
}

/// A control instant's state awaiting the engine's step for the torque meters.
#[derive(Clone, Copy)]
struct MeterStart {
    q: [f64; 2],
    qd: [f64; 2],
}

/// Who moves the leg besides the cables.
enum Patient {
    /// Nobody (the passive mode).
    Passive,
    /// Appendix B's fraction of the passive run's torques, per control step.
    Assistive(AssistivePatient),
    /// The active-resistive mode's driver, per physics step.
    Driving(DrivingPatient),
}

/// The leg, its cables and the body: the plant side of the loop.
struct LegPlant<'a, 'f> {
    setup: &'a Setup,
    path: Trajectory,
    hip: usize,
    knee: usize,
    patient: Patient,
    /// Scratch for the cables' generalised forces, one per model joint.
    generalized: Vec<f64>,
    /// The patient layer's state (`[patient]`), if the scenario has one.
    body: Option<PatientState>,
    /// The patient's voluntary torques as delivered this step (θ coordinates), N·m.
    delivered: [f64; 2],
    /// The patient layer's involuntary torques (tissue, reflex, rigidity), θ coordinates, N·m.
    involuntary: [f64; 2],
    noise: Gaussian,
    /// τ_net measured in the last control period, for the controller's next step.
    meter: Option<[f64; 2]>,
    meter_start: Option<MeterStart>,
    tau_p: [f64; 2],
    applied: [f64; 4],
    acc: Accumulator,
    rec: Option<Recorder>,
    previous_case: Option<Case>,
    feed: Option<&'f mut dyn FnMut([f64; 2])>,
    log: Option<RecordedInputs>,
    /// Faults and the supervisor (`[[fault]]`, `[supervisor]`), if the scenario has either.
    safety: Option<super::safety::LegSafety>,
}

impl LegPlant<'_, '_> {
    fn q_of(&self, s: &JointState) -> ([f64; 2], [f64; 2]) {
        (
            [s.q[self.hip], s.q[self.knee]],
            [s.qd[self.hip], s.qd[self.knee]],
        )
    }

    /// The patient's voluntary torques as the body delivers them (θ coordinates): what its
    /// own model asks, through the patient layer when there is one.
    fn patient_torque(&self) -> [f64; 2] {
        if self.body.is_some() {
            self.delivered
        } else {
            self.tau_p
        }
    }

    /// One physics step of the patient layer at `t_s`: the hip's anatomical flexion is −θ₁, the
    /// knee's θ₂; its torques come back in θ coordinates.
    fn step_body(&mut self, t_s: f64, q: [f64; 2], qd: [f64; 2]) {
        let (Some(model), Some(body)) = (self.setup.patient.as_ref(), self.body.as_mut()) else {
            return;
        };
        let sign = [-1.0, 1.0];
        let inputs: [JointInput; 2] = std::array::from_fn(|j| JointInput {
            angle_rad: sign[j] * q[j],
            rate_radps: sign[j] * qd[j],
            voluntary_nm: sign[j] * self.tau_p[j],
        });
        model.step(body, t_s, self.setup.schedule.dt_s, &inputs);
        for (j, (o, s)) in body.out.iter().zip(sign).enumerate() {
            self.delivered[j] = s * o.voluntary_nm;
            self.involuntary[j] = s * (o.passive_nm + o.reflex_nm + o.rigidity_nm);
        }
        self.acc.body(&body.out);
    }

    fn resistive(&self, q: &[f64; 2], qd: &[f64; 2]) -> [f64; 2] {
        self.setup
            .resistive
            .as_ref()
            .map(|r| r.torques(q, qd))
            .unwrap_or([0.0; 2])
    }
}

impl Plant for LegPlant<'_, '_> {
    type Sensors = Sensors;
    type Command = Command;

    fn sense(&mut self, world: &World, state: &JointState, at: ControlInstant) -> Sensors {
        let (q, qd) = self.q_of(state);
        let s = &self.setup.file.sensors;
        let n = &mut self.noise;
        let sensors = Sensors {
            t_s: at.t_s,
            q: [
                n.add(q[0], s.angle_noise_rad),
                n.add(q[1], s.angle_noise_rad),
            ],
            qd: [
                n.add(qd[0], s.rate_noise_radps),
                n.add(qd[1], s.rate_noise_radps),
            ],
            torque_meter_prev: self.meter,
        };
        match self.safety.as_mut() {
            Some(leg) => {
                let c = &self.setup.cables;
                leg.sense_winches(
                    world,
                    std::array::from_fn(|i| (c[i].attachment, c[i].anchor)),
                );
                super::safety::sensed(&mut leg.safety, sensors)
            }
            None => sensors,
        }
    }

    fn timing(&mut self, state: &JointState, at: ControlInstant) -> cosim::Timing {
        let (q, _) = self.q_of(state);
        let Some(leg) = self.safety.as_mut() else {
            return cosim::Timing::OnTime;
        };
        super::safety::control_instant(&mut leg.safety, &self.path, at.t_s, q)
    }

    fn commanded(
        &mut self,
        world: &World,
        state: &JointState,
        at: ControlInstant,
        sensors: &Sensors,
        cmd: &Command,
        trace: Option<&mut Trace>,
    ) -> Result<Flow> {
        let (q, qd) = self.q_of(state);
        if let Some(leg) = self.safety.as_mut() {
            super::safety::supervise(&mut leg.safety, &self.path, sensors, cmd, &self.setup.truth);
            leg.check_lengths(sensors.t_s, &sensors.q);
        }
        let period = self.setup.schedule.dt_s * self.setup.schedule.steps_per_control as f64;
        if let Patient::Assistive(p) = &mut self.patient {
            self.tau_p = match p.torque(at.k as usize, period) {
                Ok(tau) => tau,
                Err(why) => return Ok(Flow::Stop(why)),
            };
        }
        // The cable torques of the commanded tensions: App. B's τ_d = B f of a passive run.
        let b = self.setup.truth.cable_jacobian(&q);
        let q_cable = b * Vector4::from(cmd.forces_n);
        let cable_torque = [q_cable.x, q_cable.y];
        if let Some(feed) = self.feed.as_mut() {
            feed(cable_torque);
        }
        let tau_p = self.patient_torque();
        if let Some(log) = self.log.as_mut() {
            log.forces_n.push(cmd.forces_n);
            log.patient_nm.push(tau_p);
        }
        let first_singular = cmd.allocation.singular_cases > 0 && self.acc.singular() == 0;
        self.acc
            .control_step(cmd, cable_torque, self.patient_torque());
        self.meter_start = Some(MeterStart { q, qd });
        let switched = self
            .previous_case
            .filter(|&prev| prev != cmd.allocation.case);
        self.previous_case = Some(cmd.allocation.case);
        if let (Some(rec), Some(trace)) = (self.rec.as_ref(), trace) {
            let (t, step) = (at.t_s, at.step as i64);
            if let Some(leg) = self.safety.as_mut() {
                for (te, text) in leg.safety.take_events() {
                    trace.event(te, (te / self.setup.schedule.dt_s).round() as i64, text);
                }
            }
            if first_singular {
                trace.event(
                    t,
                    step,
                    format!(
                        "t = {t:.2} s: {} cable case(s) skipped, singular Jacobian (a cable through a joint)",
                        cmd.allocation.singular_cases
                    ),
                );
            }
            if let Some(prev) = switched {
                trace.event(t, step, switch_text(prev, cmd.allocation.case, t));
            }
            let tau_m = self.resistive(&q, &qd);
            let tau_m = [
                tau_m[0] + self.involuntary[0],
                tau_m[1] + self.involuntary[1],
            ];
            let tau_p = self.patient_torque();
            rec.sample(
                trace,
                self.setup,
                world,
                Sample {
                    t,
                    step,
                    q,
                    qd,
                    path: &self.path,
                    cmd,
                    cable_torque,
                    tau_p,
                    tau_m,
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
        step: u64,
        t_s: f64,
    ) {
        let (q, qd) = self.q_of(state);
        let tau_m = self.resistive(&q, &qd);
        let felt = if let Patient::Driving(p) = &mut self.patient {
            // The cables' generalised force as the engine receives it, at its configuration:
            // what the leg feels, and the resistance delivered.
            self.generalized.fill(0.0);
            for (c, &f) in self.setup.cables.iter().zip(&cmd.forces_n) {
                world.add_cable_generalized_force(c.attachment, c.anchor, f, &mut self.generalized);
            }
            let cables = [self.generalized[self.hip], self.generalized[self.knee]];
            self.tau_p = p.torque(t_s, q, qd, cables, tau_m);
            Some(cables)
        } else {
            None
        };
        self.step_body(t_s, q, qd);
        if let Some(cables) = felt {
            let delivered = self.patient_torque();
            self.acc
                .resisted(t_s, cables, cmd.requested, delivered, qd, world.dt_s());
        }
        let forces = match self.safety.as_mut() {
            Some(leg) => {
                let s = self.setup;
                let frames = std::array::from_fn(|i| (s.cables[i].attachment, s.cables[i].anchor));
                super::safety::tensions(leg, world, frames, &s.limits, cmd.forces_n, t_s)
            }
            None => cmd.forces_n,
        };
        for (i, (c, &f)) in self.setup.cables.iter().zip(&forces).enumerate() {
            self.applied[i] = world.apply_cable_tension(c.attachment, c.anchor, f);
        }
        let first = step.is_multiple_of(self.setup.schedule.steps_per_control);
        self.acc.applied(&self.applied, first);
        let (tau_p, mut body) = (self.patient_torque(), self.involuntary);
        if let Some(leg) = self.safety.as_ref() {
            for (j, b) in body.iter_mut().enumerate() {
                *b += leg.safety.faults.patient_torque(j, t_s);
            }
        }
        world.apply_joint_effort(self.hip, tau_m[0] + tau_p[0] + body[0]);
        world.apply_joint_effort(self.knee, tau_m[1] + tau_p[1] + body[1]);
    }

    fn stepped(&mut self, world: &World, state: &JointState, _step: u64, t_s: f64) {
        let (q, qd) = self.q_of(state);
        if let Some(start) = self.meter_start.take() {
            // Eq. (16): τ_net = M(θ)θ̈ + C′(θ, θ̇)θ̇, from the engine's motion over this step.
            let m = &self.setup.truth;
            let dt = world.dt_s();
            let acc = Vector2::new((qd[0] - start.qd[0]) / dt, (qd[1] - start.qd[1]) / dt);
            let net = m.mass_matrix(&start.q) * acc + m.coriolis(&start.q, &start.qd);
            let sd = self.setup.file.sensors.torque_noise_nm;
            self.meter = Some([self.noise.add(net.x, sd), self.noise.add(net.y, sd)]);
        }
        self.acc.physics_step(t_s, q, qd, &self.path);
        if let Some(leg) = self.safety.as_mut() {
            let b = self.setup.truth.cable_jacobian(&q) * Vector4::from(self.applied);
            leg.safety.measure(&q, &self.applied, &[b.x, b.y]);
        }
    }
}

fn switch_text(from: Case, to: Case, t: f64) -> String {
    format!(
        "t = {t:.2} s: case {} -> {} (active cables {} & {} -> {} & {})",
        from.number(),
        to.number(),
        from.thigh + 1,
        from.shank + 1,
        to.thigh + 1,
        to.shank + 1
    )
}

impl Setup {
    /// Runs the scenario (and, in active-assistive mode, its passive reference beside it),
    /// keeping the trace when `keep_trace` or a `sink` is given.
    pub fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
        let out = match self.resistance_controller() {
            Some(c) => self.simulate_mode(c, keep_trace, sink, false)?,
            None => self.simulate_mode(self.controller(), keep_trace, sink, false)?,
        };
        Ok(self.output(out))
    }

    /// Runs the scenario with another controller in place of the paper's (a test plants one
    /// that breaks a cable limit); the passive reference of an active-assistive run keeps the
    /// scenario's own controller.
    pub fn run_with<C>(&self, controller: C, keep_trace: bool) -> Result<RunOutput>
    where
        C: cosim::Controller<Sensors = Sensors, Command = Command>,
    {
        let out = self.simulate_mode(controller, keep_trace, None, false)?;
        Ok(self.output(out))
    }

    fn output(&self, out: SimOut) -> RunOutput {
        let mut metrics = out.metrics;
        crate::robots::ended_unsafe_if_incomplete(&mut metrics, out.incomplete.is_some());
        RunOutput {
            scenario: self.file.scenario.name.clone(),
            robot: super::NAME.into(),
            sim_time_s: out.sim_time_s,
            physics_steps: out.physics_steps,
            metrics,
            reference: crate::robots::published(&self.file.reference),
            trace: out.trace,
            incomplete: out.incomplete,
            per_cycle: out.per_cycle,
        }
    }

    /// Runs the scenario and returns its inputs per control step: the cable tensions and the
    /// patient's torques (for replaying them open loop).
    pub fn record_inputs(&self) -> Result<RecordedInputs> {
        let out = match self.resistance_controller() {
            Some(c) => self.simulate_mode(c, false, None, true)?,
            None => self.simulate_mode(self.controller(), false, None, true)?,
        };
        Ok(out.inputs)
    }

    /// The active-resistive mode's controller (`[resistance]`), in that mode.
    pub fn resistance_controller(&self) -> Option<ResistanceController> {
        self.resistance.map(|law| {
            ResistanceController::new(law, self.estimate(), self.limits, self.initial_forces())
        })
    }

    /// The paper's controller with the scenario's settings and its model estimate.
    pub fn controller(&self) -> Controller {
        Controller::new(
            self.controller_settings(),
            self.estimate(),
            self.trajectory(),
            self.initial_forces(),
        )
    }

    /// The scenario in its mode: alone when passive, with its passive reference when
    /// active-assistive.
    fn simulate_mode<C>(
        &self,
        controller: C,
        keep_trace: bool,
        sink: Option<&mut dyn TraceSink>,
        log: bool,
    ) -> Result<SimOut>
    where
        C: cosim::Controller<Sensors = Sensors, Command = Command>,
    {
        match self.file.exercise.mode {
            super::config::Mode::Passive | super::config::Mode::ActiveResistive => self.simulate(
                controller,
                None,
                keep_trace || sink.is_some(),
                sink,
                None,
                log,
            ),
            super::config::Mode::ActiveAssistive => reference::with_reference(self, |r| {
                self.simulate(
                    controller,
                    Some(r),
                    keep_trace || sink.is_some(),
                    sink,
                    None,
                    log,
                )
            }),
        }
    }

    /// The scenario in passive mode with the paper's controller, handing its cable torques,
    /// control step by control step, to `feed` (a passive reference for an active-assistive
    /// run).
    pub(super) fn simulate_passive(
        &self,
        feed: Option<&mut dyn FnMut([f64; 2])>,
    ) -> Result<SimOut> {
        self.simulate(self.controller(), None, false, None, feed, false)
    }

    /// One simulation. `reference`: the passive run's cable torques (active-assistive mode).
    fn simulate<C>(
        &self,
        mut controller: C,
        reference: Option<Reference>,
        keep_trace: bool,
        sink: Option<&mut dyn TraceSink>,
        feed: Option<&mut dyn FnMut([f64; 2])>,
        log: bool,
    ) -> Result<SimOut>
    where
        C: cosim::Controller<Sensors = Sensors, Command = Command>,
    {
        let mut world = World::new(&self.model, &self.file.physics.settings())?;
        world.set_state(&self.q0, &self.qd0)?;
        let seed = self.file.scenario.seed;
        let p = &self.file.exercise;
        let patient = match (reference, p.mode) {
            (Some(r), _) => Patient::Assistive(AssistivePatient::new(
                EffortModel {
                    fraction_min: p.fraction_min,
                    fraction_max: p.fraction_max,
                    rate_max_nm_per_s: p.rate_max_nm_per_s,
                },
                r,
                cosim::noise::rng(seed, stream::PATIENT),
            )),
            (None, super::config::Mode::ActiveResistive) => Patient::Driving(DrivingPatient::new(
                DriveModel {
                    kp_nm_per_rad: p.kp_nm_per_rad,
                    kd_nms_per_rad: p.kd_nms_per_rad,
                    max_torque_nm: p.max_torque_nm,
                    feel_delay_steps: (p.feel_delay_s / self.schedule.dt_s).round() as usize,
                },
                self.truth.clone(),
                self.trajectory(),
            )),
            (None, _) => Patient::Passive,
        };
        let (rec, trace) = keep_trace.then(|| Recorder::declare(self)).unzip();
        let [hip, knee] = self.joint_index;
        let mut plant = LegPlant {
            setup: self,
            path: self.trajectory(),
            hip,
            knee,
            patient,
            generalized: vec![0.0; self.model.ndofs()],
            body: self
                .patient
                .as_ref()
                .map(|m| m.start(seed, &[-self.q0[hip], self.q0[knee]], self.schedule.dt_s)),
            delivered: [0.0; 2],
            involuntary: [0.0; 2],
            noise: Gaussian::new(seed, stream::SENSORS),
            meter: None,
            meter_start: None,
            tau_p: [0.0; 2],
            applied: [0.0; 4],
            acc: Accumulator::new(self),
            rec,
            previous_case: None,
            feed,
            log: log.then(|| RecordedInputs {
                forces_n: Vec::new(),
                patient_nm: Vec::new(),
            }),
            safety: self.safety.as_ref().map(|p| {
                super::safety::LegSafety::new(p.start(seed)).with_winches(
                    self.estimate(),
                    seed,
                    self.file.sensors.cable_length_noise_m,
                )
            }),
        };
        let outcome = cosim::run(
            &self.model,
            &mut world,
            &self.schedule,
            &mut plant,
            &mut controller,
            trace,
            sink,
        )?;
        let inputs = plant.log.take().unwrap_or(RecordedInputs {
            forces_n: Vec::new(),
            patient_nm: Vec::new(),
        });
        let per_cycle = plant.acc.per_cycle(self);
        let mut metrics = plant.acc.finish(self);
        if let Some(leg) = plant.safety.as_ref() {
            leg.safety.finish(&mut metrics);
        }
        Ok(SimOut {
            incomplete: outcome.incomplete,
            sim_time_s: outcome.sim_time_s,
            physics_steps: world.steps(),
            per_cycle,
            metrics,
            trace: outcome.trace,
            inputs,
        })
    }
}
