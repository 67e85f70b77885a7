//! The device's plant: its sensors read from the engine (encoders quantise, load cells add
//! noise and a first-order filter, on the scenario's seeded streams), its actuators (motors
//! with effort and speed limits and Coulomb friction; cables with their tension range and
//! rate limit), the brace between the human's hand and the held frame; and the run.

use super::controller::{Command, Sensors};
use super::hardware::LoadPath;
use super::metrics::Accumulators;
use super::recording::{self, Ids};
use super::setup::Setup;
use super::trajectory::Trajectory;
use crate::cosim::noise::{self, Gaussian};
use crate::cosim::tracking::{Channel, TrackingErrors};
use crate::cosim::{self, ControlInstant, Flow, JointState, Plant};
use crate::error::Result;
use crate::metrics::Metrics;
use crate::model::JointKind;
use crate::physics::force::Bushing;
use crate::physics::World;
use crate::robots::RunOutput;
use crate::trace::{Trace, TraceSink};

/// The plant of a run.
pub struct DevicePlant<'a> {
    setup: &'a Setup,
    brace: Option<Bushing>,
    /// The tensions acting (after the range and rate limits), N.
    tension: Vec<f64>,
    /// The brace's force on the device, N, filtered as its load cell reads it.
    brace_reading: [f64; 2],
    /// The brace's force on the device now, N.
    brace_force: [f64; 2],
    noise: Gaussian,
    /// The accumulators.
    pub acc: Accumulators,
    ids: Option<Ids>,
    desired: Vec<f64>,
    last_effort: Vec<f64>,
}

/// The controlled coordinates' names and units.
pub fn channels(setup: &Setup) -> Vec<(String, String)> {
    match &setup.controller.law {
        super::controller::Law::Joint { joints, .. } => joints
            .iter()
            .map(|&j| {
                let jt = &setup.device.joints[j];
                let unit = match jt.kind {
                    JointKind::Revolute { .. } => "deg",
                    JointKind::Prismatic { .. } => "mm",
                };
                (jt.name.clone(), unit.to_string())
            })
            .collect(),
        super::controller::Law::Task { .. } => {
            vec![("x".into(), "mm".into()), ("z".into(), "mm".into())]
        }
    }
}

/// Fresh accumulators for a setup.
pub fn accumulators(setup: &Setup) -> Accumulators {
    let ch = channels(setup)
        .iter()
        .map(|(n, u)| {
            if u == "deg" {
                Channel::angle_deg(n)
            } else {
                Channel::length_mm(n)
            }
        })
        .collect();
    let protocol = matches!(setup.controller.law, super::controller::Law::Task { .. })
        && setup.controller.trajectory.movement(0.0).is_some();
    Accumulators::new(
        TrackingErrors::new(ch, setup.file.metrics.steady_state_from_s),
        protocol,
        setup.human.is_some(),
        !setup.device.loops.is_empty(),
        1.0 / setup.schedule.dt_s,
        setup.file.metrics.speed_threshold.unwrap_or(0.05),
    )
}

impl DevicePlant<'_> {
    /// The controlled coordinates now, in SI.
    fn controlled(&self, world: &World, state: &JointState) -> (Vec<f64>, Vec<f64>) {
        match &self.setup.controller.law {
            super::controller::Law::Joint { joints, .. } => (
                joints.iter().map(|&j| state.q[j]).collect(),
                joints.iter().map(|&j| state.qd[j]).collect(),
            ),
            super::controller::Law::Task { link, point, .. } => {
                let pose = world.link_pose(*link);
                let x = pose.transform_point(*point);
                let v = world.velocity_at_point(*link, x);
                (x.to_vec(), v.to_vec())
            }
        }
    }

    fn motor_effort(&self, k: usize, cmd: f64, qd: f64) -> (f64, bool) {
        let m = &self.setup.hardware.motors[k];
        let mut e = cmd.clamp(-m.effort_max, m.effort_max);
        let mut saturated = cmd.abs() > m.effort_max;
        if qd.abs() > m.speed_max && e * qd > 0.0 {
            e = 0.0;
            saturated = true;
        }
        if m.friction > 0.0 && qd != 0.0 {
            e -= m.friction * qd.signum();
        }
        (e, saturated)
    }
}

impl Plant for DevicePlant<'_> {
    type Sensors = Sensors;
    type Command = Command;

    fn sense(&mut self, _world: &World, state: &JointState, at: ControlInstant) -> Sensors {
        let n = self.setup.device.ndofs();
        let mut q = state.q[..n].to_vec();
        for e in &self.setup.hardware.encoders {
            let step = match self.setup.device.joints[e.joint].kind {
                JointKind::Revolute { .. } => std::f64::consts::TAU / e.counts,
                JointKind::Prismatic { .. } => 1.0 / e.counts,
            };
            q[e.joint] = (q[e.joint] / step).round() * step;
        }
        let brace_force_n = self.brace.as_ref().map(|_| self.brace_reading);
        Sensors {
            t_s: at.t_s,
            q,
            qd: state.qd[..n].to_vec(),
            brace_force_n,
        }
    }

    fn commanded(
        &mut self,
        world: &World,
        state: &JointState,
        at: ControlInstant,
        _s: &Sensors,
        cmd: &Command,
        trace: Option<&mut Trace>,
    ) -> Result<Flow> {
        if cmd.desired.is_empty() {
            self.desired = self.setup.controller.trajectory.at(at.t_s).x;
        } else {
            self.desired.clone_from(&cmd.desired);
        }
        let (Some(t), Some(ids)) = (trace, self.ids.as_ref()) else {
            return Ok(Flow::Continue);
        };
        if !at.sample {
            return Ok(Flow::Continue);
        }
        t.begin_sample(at.t_s, at.step as i64);
        let (x, _) = self.controlled(world, state);
        for (i, (a, d)) in ids.coords.iter().enumerate() {
            let k = if matches!(
                self.setup.controller.law,
                super::controller::Law::Task { .. }
            ) {
                1000.0
            } else {
                match self.setup.device.joints.get(i).map(|j| j.kind) {
                    Some(JointKind::Prismatic { .. }) => 1000.0,
                    _ => 180.0 / std::f64::consts::PI,
                }
            };
            t.push(*a, k * x[i]);
            t.push(*d, k * self.desired.get(i).copied().unwrap_or(f64::NAN));
        }
        for (id, e) in ids.motors.iter().zip(&self.last_effort) {
            t.push(*id, *e);
        }
        for (id, f) in ids.cables.iter().zip(&self.tension) {
            t.push(*id, *f);
        }
        if let Some(id) = ids.interaction {
            t.push(id, self.brace_force[0].hypot(self.brace_force[1]));
        }
        let pts: Vec<[f64; 2]> = ids
            .segments
            .iter()
            .flat_map(|&((la, pa), (lb, pb))| {
                [
                    world.link_pose(la).transform_point(pa),
                    world.link_pose(lb).transform_point(pb),
                ]
            })
            .collect();
        t.push_points(ids.body, &pts);
        Ok(Flow::Continue)
    }

    fn actuate(
        &mut self,
        world: &mut World,
        state: &JointState,
        cmd: &Command,
        _step: u64,
        _t_s: f64,
    ) {
        let mut saturated = false;
        for (k, m) in self.setup.hardware.motors.iter().enumerate() {
            let (e, sat) = self.motor_effort(
                k,
                cmd.motor.get(k).copied().unwrap_or(0.0),
                state.qd[m.joint],
            );
            saturated |= sat;
            self.acc.peak_motor_effort = self.acc.peak_motor_effort.max(e.abs());
            world.apply_joint_effort(m.joint, e);
            self.last_effort[k] = e;
        }
        let dt = self.setup.schedule.dt_s;
        for (i, c) in self.setup.hardware.cables.iter().enumerate() {
            let want = cmd.tension.get(i).copied().unwrap_or(c.f_min);
            let step = c.rate_max * dt;
            let f = want
                .clamp(self.tension[i] - step, self.tension[i] + step)
                .clamp(c.f_min, c.f_max);
            saturated |= (f - want).abs() > 1e-9;
            self.tension[i] = f;
            self.acc.peak_tension_n = self.acc.peak_tension_n.max(f);
            world.apply_cable_tension(c.anchor, c.attachment, f);
        }
        if let Some(b) = &self.brace {
            let s = b.apply(world);
            self.brace_force = s.force_on_a_n;
        }
        self.acc.saturated_steps += saturated as u64;
    }

    fn stepped(&mut self, world: &World, state: &JointState, _step: u64, t_s: f64) {
        self.acc.steps += 1;
        let (x, v) = self.controlled(world, state);
        let d = self.setup.controller.trajectory.at(t_s);
        let target = if self.desired.len() == x.len() {
            self.desired.clone()
        } else {
            d.x.clone()
        };
        let e: Vec<f64> = x.iter().zip(&target).map(|(a, b)| b - a).collect();
        let ed: Vec<f64> = v.iter().zip(&d.xd).map(|(a, b)| b - a).collect();
        self.acc.tracking.push(t_s, &e, &ed);
        if let (Some(m), true) = (
            self.setup.controller.trajectory.movement(t_s),
            self.acc.protocol,
        ) {
            self.acc
                .task_sample(t_s, &m, [x[0], x[1]], v[0].hypot(v[1]));
        }
        if let Some(g) = self.acc.loop_gap_m.as_mut() {
            for i in 0..self.setup.device.loops.len() {
                *g = g.max(world.loop_gap_m(i));
            }
        }
        if self.brace.is_some() {
            let f = self.brace_force;
            self.acc.interaction.push(f[0].hypot(f[1]));
            let cell = self
                .setup
                .hardware
                .load_cells
                .iter()
                .find(|l| l.path == LoadPath::Brace);
            let (sd, w) = cell.map_or((0.0, 1.0), |c| {
                let w = if c.cutoff_hz > 0.0 {
                    noise::low_pass_weight(
                        self.setup.schedule.dt_s,
                        1.0 / (std::f64::consts::TAU * c.cutoff_hz),
                    )
                } else {
                    1.0
                };
                (c.noise, w)
            });
            for (r, fk) in self.brace_reading.iter_mut().zip(f) {
                let read = self.noise.add(fk, sd);
                *r += w * (read - *r);
            }
        }
    }
}

/// Runs a prepared device scenario with its controller of the library.
pub fn run(setup: &Setup, keep: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
    run_controlled(setup, setup.controller(), keep, sink)
}

/// Runs a prepared device scenario with `controller` in place of the scenario's (the FMU's
/// external one). A command without a desired state (`Command::desired` empty) is measured
/// and drawn against the scenario's trajectory at its control instant.
pub fn run_controlled<C>(
    setup: &Setup,
    mut controller: C,
    keep: bool,
    sink: Option<&mut dyn TraceSink>,
) -> Result<RunOutput>
where
    C: cosim::Controller<Sensors = Sensors, Command = Command>,
{
    let mut world = World::new(&setup.model, &setup.file.physics.settings())?;
    world.set_state(&setup.q0, &setup.qd0)?;
    let keep = keep || sink.is_some();
    let mut trace = Trace::default();
    let ids = keep.then(|| recording::declare(setup, &mut trace, &channels(setup)));
    let brace = setup.human.as_ref().map(|h| {
        Bushing::new(
            &world,
            h.brace.0,
            h.brace.1,
            h.brace_gains.0,
            h.brace_gains.1,
        )
    });
    let mut plant = DevicePlant {
        setup,
        brace,
        tension: setup.hardware.cables.iter().map(|c| c.f_min).collect(),
        brace_reading: [0.0; 2],
        brace_force: [0.0; 2],
        noise: Gaussian::new(setup.file.scenario.seed, noise::stream::SENSORS),
        acc: accumulators(setup),
        ids,
        desired: Vec::new(),
        last_effort: vec![0.0; setup.hardware.motors.len()],
    };
    let out = cosim::run(
        &setup.model,
        &mut world,
        &setup.schedule,
        &mut plant,
        &mut controller,
        keep.then_some(trace),
        sink,
    )?;
    let mut metrics = Metrics::default();
    plant.acc.write(&mut metrics);
    Ok(RunOutput::from_outcome(
        &setup.file.scenario,
        super::NAME,
        out,
        world.steps(),
        metrics,
        &setup.file.reference,
    ))
}

/// Whether a trajectory is a movement protocol (for the metrics' names).
pub fn is_protocol(t: &Trajectory) -> bool {
    t.movement(0.0).is_some()
}
