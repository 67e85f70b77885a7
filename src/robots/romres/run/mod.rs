//! ROMRES on the shared co-simulation loop: its plant (the cables, the pulleys' motors and
//! friction, the elevator drives, the dummy arm, the sensors) and a run.
//!
//! # The plant
//! - Each cable is elastic and tension-only ([`ElasticCable`], wound on its pulley): its
//!   stiffness is EA over its free length, its free length is what the pulley has paid out
//!   (the start's, plus rᵢ times the pulley's turn in its paying-out direction), and its
//!   tension acts on the splint and, at the tangent point, on the pulley (a torque tension ×
//!   radius, and the rest on the carriage through the pulley's axle).
//! - The pulley motors are torque sources; each pulley has Coulomb and viscous friction (the
//!   URDF's `<dynamics>`, applied by the engine), which the controller does not know.
//! - The elevator drives are ideal velocity servos, as the paper treats them: each carries its
//!   carriage and pulley, the weight and the cable's pull included, to the commanded rate
//!   within a time constant of a few milliseconds.
//! - The dummy arm pushes at the splint, perpendicular to the limb, on its script; the patient
//!   who drives the limb (`run::driver`) pushes there along the motion they feel.
//! - In an active-resisted exercise, the resistance delivered is measured from the engine
//!   (`run::resistance`).
//! - Sensors: the pulley encoders (20-bit), the elevator encoders, the load cells (the cables'
//!   tensions in the physics, with noise) and the angle measurement unit (the limb's angle in
//!   the physics, delayed, with noise).

mod body;
mod book;
mod driver;
mod resistance;

use super::controller::machine::Mode;
use super::controller::{Command, Controller, Sensors};
use super::metrics::{Accumulator, AppliedPush, Body};
use super::recording::{Recorder, Sample};
use super::setup::Setup;
use crate::cosim::noise::{Delay, Gaussian};
use crate::cosim::{self, ControlInstant, Flow, JointState, Plant};
use crate::error::Result;
use crate::model::JointKind;
use crate::physics::force::{CableState, ElasticCable};
use crate::physics::World;
use crate::robots::RunOutput;
use crate::trace::{Trace, TraceSink};

/// What the plant applied at one instant, for replay and the record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AppliedLoads {
    /// Pulley motor torques, N·m.
    pub motor_nm: [f64; 2],
    /// Elevator drive forces, N.
    pub drive_n: [f64; 2],
    /// The dummy's force at the splint, N (towards flexion).
    pub patient_n: f64,
    /// The patient layer's torque on the limb joint, N·m (towards flexion).
    pub body_nm: f64,
    /// Each cable's force on the splint (world frame, N); its pulley takes the opposite.
    pub cable_on_splint_n: [[f64; 2]; 2],
    /// Where each cable leaves its pulley (the tangent point), from the pulley's centre, m.
    pub cable_lever_m: [[f64; 2]; 2],
}

/// A run's loads per physics step, for validating the analytic model open loop.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecordedLoads {
    /// The physics step the log starts at.
    pub from_step: u64,
    /// The joint state there (coordinates, rates).
    pub start: (Vec<f64>, Vec<f64>),
    /// Per physics step from there.
    pub steps: Vec<AppliedLoads>,
}

/// Physics steps between checks of the energy book against the rig's energy.
const BOOK_EVERY: u64 = 10;

/// A cable's stiffness is EA over its free length, taken as at least this, m (a cable wound
/// in to nothing would be infinitely stiff).
const MIN_FREE_LENGTH_M: f64 = 1e-3;

struct Pushing {
    push: AppliedPush,
    force_n: f64,
    along_motion: bool,
    sign: Option<f64>,
    fall_s: f64,
}

impl Pushing {
    /// The share of the force applied at `t_s`: all of it, but for a linear fall to nothing
    /// over the last `fall_s` of the push.
    fn share(&self, t_s: f64) -> f64 {
        let left = self.push.end_s - t_s;
        if self.fall_s > 0.0 && left < self.fall_s {
            left / self.fall_s
        } else {
            1.0
        }
    }
}

struct RomresPlant<'a> {
    setup: &'a Setup,
    cables: [ElasticCable; 2],
    rest0: [f64; 2],
    psi0: [f64; 2],
    pulley_sign: [f64; 2],
    noise: Gaussian,
    inclinometer: Delay<f64>,
    pushes: Vec<Pushing>,
    patient_n: f64,
    acc: Accumulator,
    rec: Option<Recorder>,
    state_mode: Mode,
    drive_rate: [f64; 2],
    motor_nm: [f64; 2],
    loads: AppliedLoads,
    log: Option<RecordedLoads>,
    before_q: Vec<f64>,
    before_loss: Option<[f64; 2]>,
    /// The cables' state at the latest state of the physics.
    tensions: [CableState; 2],
    /// Whether `tensions` is the state after the last step.
    fresh: bool,
    book_steps: u64,
    /// The patient who drives the limb.
    driver: Option<driver::Driver>,
    /// The resistance meter of an active-resisted exercise, and what it took at the start of
    /// the step under way: θ, θ̇, the cables' torque about the joint.
    meter: Option<resistance::JointTorqueMeter>,
    step_start: Option<[f64; 3]>,
    /// The exercise's direction in the last command (±1).
    direction: f64,
    /// The patient layer's state (`[patient]`), if the scenario has one.
    body: Option<crate::human::patient::PatientState>,
    /// Faults and the supervisor (`[[fault]]`, `[supervisor]`), if the scenario has either.
    safety: Option<super::safety::RomresSafety>,
    /// Each cable's slip (m) by its faults, `None` while it carries no tension.
    slip: [Option<f64>; 2],
}

impl RomresPlant<'_> {
    /// Each cable's free length now (what its pulley has paid out), m.
    fn rest(&self, q: &[f64]) -> [f64; 2] {
        let p = &self.setup.parts;
        std::array::from_fn(|i| {
            let r = self.setup.geometry.pulley_radius_m[i];
            let slip = self.slip[i].unwrap_or(0.0);
            self.rest0[i] + r * self.pulley_sign[i] * (q[p.pulley[i]] - self.psi0[i]) + slip
        })
    }

    /// Both cables' state now: slack and tensionless when they are untied (a step test).
    fn cable_states(&self, world: &World, q: &[f64]) -> [CableState; 2] {
        if !self.setup.file.cables.attached {
            return [CableState::default(); 2];
        }
        let rest = self.rest(q);
        std::array::from_fn(|i| match self.slip[i] {
            Some(_) => self.cables[i].state(world, rest[i]),
            None => CableState::default(),
        })
    }

    fn set_stiffness(&mut self, rest: &[f64; 2]) {
        let ea = self.setup.file.cables.axial_stiffness_n;
        for (c, r) in self.cables.iter_mut().zip(rest) {
            c.stiffness_n_per_m = ea / r.max(MIN_FREE_LENGTH_M);
        }
    }

    fn splint_direction(theta: f64) -> [f64; 2] {
        [-theta.sin(), theta.cos()]
    }
}

impl Plant for RomresPlant<'_> {
    type Sensors = Sensors;
    type Command = Command;

    fn sense(&mut self, world: &World, state: &JointState, at: ControlInstant) -> Sensors {
        let s = &self.setup.file.sensors;
        let p = &self.setup.parts;
        let counts = std::f64::consts::TAU / s.encoder_counts_per_turn;
        let quantise = |x: f64, step: f64| (x / step).round() * step;
        // The cables' state after the last step (`stepped` keeps it), or now at the start.
        if !self.fresh {
            self.tensions = self.cable_states(world, &state.q);
        }
        let mut load = [0.0; 2];
        for i in 0..2 {
            load[i] = self
                .noise
                .add(self.tensions[i].tension_n, s.load_cell_noise_n);
        }
        let theta = self.inclinometer.push(state.q[p.limb]);
        // The dummy's pushes, signed by the motion when they start; each is an assist or a
        // spastic push by the motion it meets then.
        let t = at.t_s;
        let motion = if state.qd[p.limb] >= 0.0 { 1.0 } else { -1.0 };
        self.patient_n = 0.0;
        if let Some(d) = self.driver.as_mut() {
            self.patient_n += d.force(t, self.setup.controller.period_s, state.qd[p.limb]);
        }
        for (k, push) in self.pushes.iter_mut().enumerate() {
            if t >= push.push.start_s && t < push.push.end_s {
                let sign = match push.sign {
                    Some(sign) => sign,
                    None => {
                        let sign = if push.along_motion { motion } else { 1.0 };
                        push.sign = Some(sign);
                        self.acc.push_began(k, sign * push.force_n * motion > 0.0);
                        sign
                    }
                };
                self.patient_n += sign * push.force_n * push.share(t);
            }
        }
        let sensors = Sensors {
            t_s: t,
            pulley_rad: [
                quantise(state.q[p.pulley[0]], counts),
                quantise(state.q[p.pulley[1]], counts),
            ],
            elevator_m: [
                quantise(state.q[p.elevator[0]], s.elevator_resolution_m),
                quantise(state.q[p.elevator[1]], s.elevator_resolution_m),
            ],
            load_cell_n: load,
            inclinometer_rad: self.noise.add(theta, s.inclinometer_noise_deg.to_radians()),
        };
        self.safety.as_mut().map_or(sensors, |s| s.sensed(sensors))
    }

    fn timing(&mut self, state: &JointState, at: ControlInstant) -> cosim::Timing {
        let theta = state.q[self.setup.parts.limb];
        let on = |s: &mut super::safety::RomresSafety| s.control_instant(at.t_s, theta);
        self.safety.as_mut().map_or(cosim::Timing::OnTime, on)
    }

    fn commanded(
        &mut self,
        world: &World,
        state: &JointState,
        at: ControlInstant,
        sensors: &Sensors,
        cmd: &Command,
        mut trace: Option<&mut Trace>,
    ) -> Result<Flow> {
        if let Some(s) = self.safety.as_mut() {
            s.supervise(sensors, cmd, trace.as_deref_mut());
        }
        let p = &self.setup.parts;
        let g = &self.setup.geometry;
        let theta = state.q[p.limb];
        self.motor_nm = cmd.pulley_torque_nm;
        self.drive_rate = cmd.elevator_rate_mps;
        self.state_mode = cmd.state.mode;
        let n = Self::splint_direction(theta);
        let angle_to_normal: [f64; 2] = std::array::from_fn(|i| {
            // The cable's direction at the splint, from the physics, against the normal.
            // At the splint the cable pulls back towards its pulley: cable 1 along +n when
            // perpendicular, cable 2 along −n.
            let u = self.tensions[i].direction;
            let along = -(u[0] * n[0] + u[1] * n[1]) * if i == 0 { 1.0 } else { -1.0 };
            along.clamp(-1.0, 1.0).acos()
        });
        let h = [state.q[p.elevator[0]], state.q[p.elevator[1]]];
        let psi = [state.q[p.pulley[0]], state.q[p.pulley[1]]];
        let lead = g.jacobian(0, theta, h[0])[0].abs();
        if at.t_s >= self.setup.file.controller.calibration_s {
            if let Some(t) = self.acc.table.as_mut() {
                t.step(
                    theta,
                    [
                        h[0],
                        h[1],
                        psi[0],
                        psi[1],
                        cmd.pulley_torque_nm[0],
                        cmd.pulley_torque_nm[1],
                    ],
                );
            }
        }
        let applied_n = self.patient_n + self.body_force_n();
        self.acc
            .control_step(at.t_s, cmd, theta, psi, h, applied_n, angle_to_normal, lead);
        if let Some(b) = self.acc.body.as_mut() {
            b.control_step(at.t_s, cmd);
        }
        self.direction = cmd.state.direction.sign();
        let t = cmd.pulley_torque_nm;
        let fp = cmd.force_estimate_n.unwrap_or(f64::NAN);
        let period = self.setup.controller.period_s;
        let values = [theta.to_degrees(), psi[0], psi[1], t[0], t[1], fp];
        self.acc.control_extras(at.t_s, period, cmd, values);
        if let (Some(rec), Some(trace)) = (self.rec.as_ref(), trace) {
            if let Some((from, to)) = cmd.transition {
                trace.event(
                    at.t_s,
                    at.step as i64,
                    format!(
                        "t = {:.2} s: {} -> {} (state {} -> {}), F_p = {}",
                        at.t_s,
                        from.name(),
                        to.name(),
                        from.number(),
                        to.number(),
                        cmd.force_estimate_n
                            .map_or("calibrating".into(), |f| format!("{f:.2} N"))
                    ),
                );
            }
            if at.sample {
                let centre = |i: usize| world.frame_position(p.pulley_centre[i]);
                rec.sample(
                    trace,
                    self.setup,
                    Sample {
                        t: at.t_s,
                        step: at.step as i64,
                        theta,
                        theta_measured: sensors.inclinometer_rad,
                        psi,
                        elevator: h,
                        load_cell_n: sensors.load_cell_n,
                        applied_force_n: applied_n,
                        cmd,
                        cables: self.tensions,
                        pulley_centre: [centre(0), centre(1)],
                        splint: world.frame_position(p.splint),
                        strain: [self.tensions[0].strain(), self.tensions[1].strain()],
                        resistance_nm: self.acc.resistance_now(),
                        body: self.body.as_ref().map(|b| b.out[0]),
                        applied_nm: self.loads.motor_nm,
                    },
                );
            }
        }
        Ok(Flow::Continue)
    }

    fn actuate(
        &mut self,
        world: &mut World,
        state: &JointState,
        _cmd: &Command,
        step: u64,
        t_s: f64,
    ) {
        let setup = self.setup;
        let p = &setup.parts;
        if let Some(s) = self.safety.as_ref() {
            self.slip = [0, 1].map(|i| s.cable_rest(i, t_s, 0.0));
        }
        let rest = self.rest(&state.q);
        self.set_stiffness(&rest);
        let mut applied = [CableState::default(); 2];
        if setup.file.cables.attached {
            for i in 0..2 {
                if self.slip[i].is_some() {
                    applied[i] = self.cables[i].apply(world, rest[i]);
                }
            }
        }
        let (motor_nm, drive_rate) = self.drives(state, t_s);
        // Gravity along the elevators (the rig's y), m/s²: −g, or +g with the rig turned over.
        let g = setup.gravity_mps2[1];
        let tau_s = setup.file.elevators.servo_time_constant_s;
        for i in 0..2 {
            // The pulleys' friction is the URDF's, which the engine applies.
            world.apply_joint_effort(p.pulley[i], motor_nm[i]);
            // The ideal drive: the carriage's weight, the cable's pull on it, and what brings
            // it to the commanded rate within tau_s.
            let cable_up = applied[i].tension_n * applied[i].direction[1];
            let m = setup.elevator_mass_kg[i];
            let force = m * (-g + (drive_rate[i] - state.qd[p.elevator[i]]) / tau_s) - cable_up;
            world.apply_joint_effort(p.elevator[i], force);
            self.loads.motor_nm[i] = motor_nm[i];
            self.loads.drive_n[i] = force;
            let u = applied[i].direction;
            self.loads.cable_on_splint_n[i] =
                [-applied[i].tension_n * u[0], -applied[i].tension_n * u[1]];
            if self.log.as_ref().is_some_and(|l| step >= l.from_step) {
                let c = world.frame_position(p.pulley_centre[i]);
                let t = applied[i].from_point;
                self.loads.cable_lever_m[i] = [t[0] - c[0], t[1] - c[1]];
            }
        }
        if self.meter.is_some() {
            let s = world.frame_position(p.splint);
            let cables: f64 = (0..2)
                .map(|i| resistance::torque_about_joint(s, self.loads.cable_on_splint_n[i]))
                .sum();
            self.step_start = Some([state.q[p.limb], state.qd[p.limb], cables]);
        }
        if self.patient_n != 0.0 {
            let n = Self::splint_direction(state.q[p.limb]);
            world.apply_force_at_frame(p.splint, [self.patient_n * n[0], self.patient_n * n[1]]);
        }
        self.loads.patient_n = self.patient_n;
        self.body_torque(world, state, t_s);
        if let Some(s) = self.safety.as_mut() {
            let tension = [applied[0].tension_n, applied[1].tension_n];
            s.after_actuate(world, p.limb, state.q[p.limb], tension, motor_nm, t_s);
        }
        if let Some(log) = self.log.as_mut().filter(|l| step >= l.from_step) {
            if log.steps.is_empty() {
                log.start = (state.q.clone(), state.qd.clone());
            }
            log.steps.push(self.loads);
        }
        self.book_before(world, state, &applied);
    }

    fn stepped(&mut self, world: &World, state: &JointState, _step: u64, t_s: f64) {
        let p = &self.setup.parts;
        self.tensions = self.cable_states(world, &state.q);
        self.fresh = true;
        if let Some(judge) = self.acc.step.as_mut() {
            let step = self
                .setup
                .file
                .step
                .as_ref()
                .map_or(1.0, |s| s.step_rad.signum());
            judge.step(t_s, state.q[p.pulley[0]], world.dt_s(), step);
        }
        let strain = [self.tensions[0].strain(), self.tensions[1].strain()];
        self.acc.physics_step(
            state.q[p.limb],
            state.qd[p.pulley[0]],
            strain,
            self.state_mode == Mode::Passive,
        );
        self.extras(world.dt_s(), state, t_s);
        if let (Some(b), Some(body)) = (self.acc.body.as_mut(), self.body.as_ref()) {
            let tension = [self.tensions[0].tension_n, self.tensions[1].tension_n];
            b.physics_step(t_s, world.dt_s(), &body.out[0], tension);
        }
        self.book_after(world, state);
    }
}

impl RomresPlant<'_> {
    /// After a step of `dt_s` ending at `t_s`: the cables' tensions, and in an active-resisted
    /// exercise the resistance delivered over it (against the exercise's direction, see
    /// [`resistance`]) and the patient's work.
    fn extras(&mut self, dt_s: f64, state: &JointState, t_s: f64) {
        let p = &self.setup.parts;
        let tension = [self.tensions[0].tension_n, self.tensions[1].tension_n];
        let (mut delivered, mut work) = (0.0, 0.0);
        if let (Some(m), Some([theta, rate, cables])) = (&self.meter, self.step_start.take()) {
            let need = m.needed(theta, rate, state.qd[p.limb], dt_s);
            delivered = -self.direction * (cables - need);
            let turned = state.q[p.limb] - self.before_q[p.limb];
            work = self.loads.patient_n * self.setup.geometry.limb_length_m * turned;
        }
        self.acc.physics_extras(t_s, dt_s, tension, delivered, work);
    }
}

impl Setup {
    /// The dummy's scripted pushes, not yet signed.
    fn pushes(&self) -> Vec<Pushing> {
        let scripted = self.file.scripted.push.iter();
        scripted
            .map(|push| Pushing {
                push: AppliedPush {
                    start_s: push.start_s,
                    end_s: push.start_s + push.duration_s,
                    assist: None,
                },
                force_n: push.force_n,
                along_motion: push.along_motion,
                sign: None,
                fall_s: push.fall_s,
            })
            .collect()
    }

    /// Runs the scenario.
    pub fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
        let (out, _) = self.simulate(keep_trace || sink.is_some(), sink, None)?;
        Ok(out)
    }

    /// Runs the scenario and returns the loads it applied at every physics step from
    /// `from_s` on, with the state there.
    pub fn record_loads(&self, from_s: f64) -> Result<(RunOutput, RecordedLoads)> {
        let from = (from_s / self.schedule.dt_s).round() as u64;
        self.simulate(false, None, Some(from))
    }

    fn simulate(
        &self,
        keep_trace: bool,
        sink: Option<&mut dyn TraceSink>,
        log_from: Option<u64>,
    ) -> Result<(RunOutput, RecordedLoads)> {
        let mut settings = self.file.physics.settings();
        settings.gravity_mps2 = self.gravity_mps2;
        let mut world = World::new(&self.model, &settings)?;
        let (q0, qd0) = self.initial_state();
        world.set_state(&q0, &qd0)?;
        let p = &self.parts;
        let cab = &self.file.cables;
        let mut cables = [0, 1].map(|i| {
            ElasticCable::wound(
                &world,
                p.pulley_centre[i],
                p.splint,
                self.geometry.pulley_radius_m[i],
                1.0,
                cab.axial_stiffness_n,
                cab.damping_ns_per_m,
            )
        });
        // The free length that leaves each cable at its initial tension.
        let rest0 = [0, 1].map(|i| {
            let length = cables[i].state(&world, 0.0).length_m;
            length / (1.0 + cab.initial_tension_n / cab.axial_stiffness_n)
        });
        for (c, r) in cables.iter_mut().zip(&rest0) {
            c.stiffness_n_per_m = cab.axial_stiffness_n / r;
        }
        let pulley_sign = [0, 1].map(|i| match self.model.joints[p.pulley[i]].kind {
            JointKind::Revolute { planar_sign } => planar_sign,
            JointKind::Prismatic { .. } => 0.0,
        });
        let seed = self.file.scenario.seed;
        let period = self.schedule.dt_s * self.schedule.steps_per_control as f64;
        let delay = (self.file.sensors.inclinometer_delay_s / period).round() as usize;
        let pushes = self.pushes();
        let (rec, trace) = keep_trace.then(|| Recorder::declare(self)).unzip();
        let mut plant = RomresPlant {
            setup: self,
            cables,
            rest0,
            psi0: [q0[p.pulley[0]], q0[p.pulley[1]]],
            pulley_sign,
            noise: Gaussian::new(seed, crate::cosim::noise::stream::SENSORS),
            inclinometer: Delay::new(delay),
            acc: Accumulator::new(&self.file, pushes.iter().map(|p| p.push).collect()),
            pushes,
            patient_n: 0.0,
            rec,
            state_mode: Mode::Passive,
            drive_rate: [0.0; 2],
            motor_nm: [0.0; 2],
            loads: AppliedLoads::default(),
            log: log_from.map(|from_step| RecordedLoads {
                from_step,
                ..RecordedLoads::default()
            }),
            before_q: vec![0.0; self.model.ndofs()],
            before_loss: None,
            tensions: [CableState::default(); 2],
            fresh: false,
            book_steps: 0,
            driver: self.file.scripted.drive.as_ref().map(|d| {
                let end = d.end_s.unwrap_or(f64::INFINITY);
                let speed = self.file.exercise.speed_deg_per_s.to_radians();
                driver::Driver::new(d.start_s, end, d.force_n, d.reaction_s, speed)
            }),
            meter: None,
            step_start: None,
            direction: 1.0,
            body: self.patient_state(&q0),
            safety: (self.safety.as_ref()).map(|p| {
                let c = &self.file.cables;
                let model = super::safety::CableModel {
                    geometry: self.geometry,
                    ea_n: c.axial_stiffness_n,
                    pretension_n: c.initial_tension_n,
                };
                super::safety::RomresSafety::new(p.start(seed), model, self.schedule.dt_s)
            }),
            slip: [Some(0.0); 2],
        };
        if self.patient.is_some() {
            let c = &self.file.controller;
            let l = self.geometry.limb_length_m;
            plant.acc.body = Some(Body::new(l, c.f_sa_n, c.calibration_s));
        }
        if plant.acc.resisted() {
            let link = &self.model.links[self.model.joints[p.limb].child];
            plant.meter = Some(resistance::JointTorqueMeter::new(
                link.mass_kg,
                link.com_in_link,
                link.inertia_kgm2,
                world.joint_damping(p.limb),
                self.gravity_mps2,
            ));
        }
        if let Some(l) = &self.limb {
            let pl = &l.placement;
            plant.acc.placement = Some([pl.pulley_x_m, pl.zero_above_joint_m]);
        }
        if let Some(st) = &self.file.step {
            plant.acc.step = Some(super::metrics::StepJudge::new(
                q0[p.pulley[0]] + st.step_rad,
                st,
                self.schedule.total_steps as f64 * self.schedule.dt_s,
            ));
        }
        let mut controller = Controller::new(
            self.controller,
            [q0[p.pulley[0]], q0[p.pulley[1]]],
            q0[p.limb],
        );
        let outcome = cosim::run(
            &self.model,
            &mut world,
            &self.schedule,
            &mut plant,
            &mut controller,
            trace,
            sink,
        )?;
        let mut metrics = plant.acc.finish();
        if let Some(s) = plant.safety.as_ref() {
            s.safety.finish(&mut metrics);
        }
        Ok((
            RunOutput::from_outcome(
                &self.file.scenario,
                super::config::NAME,
                outcome,
                world.steps(),
                metrics,
                &self.file.reference,
            ),
            plant.log.take().unwrap_or_default(),
        ))
    }
}
