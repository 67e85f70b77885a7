//! The 2-DOF lower-limb cable robot of *A Novel Switching Control Scheme for Rehabilitation of
//! the Lower Limbs* (thigh and shank in the sagittal plane, four cables, one active per segment).
//!
//! - [`dynamics`]: the paper's Lagrangian model, derived from its energies; the controller's
//!   estimate and the plant-side torque meter use it.
//! - [`controller`]: switching impedance control (section 4).
//! - [`resistive`], [`patient`]: the body's torques (Appendices A and B).
//! - [`Setup`]: model assembly from URDF and scenario, and the co-simulation loop on rapier.
//!
//! # The co-simulation loop
//! Physics steps at `physics.dt_s` (1 ms by default); the controller runs every
//! `controller.period_s` (T = 10 ms, Table 3) and its cable tensions are **held** until the next
//! control instant (zero-order hold). Every physics step re-applies each tension along the
//! *current* cuff → anchor line (tension only), the natural resistive torques of the current
//! state, and the patient's torque (held per control step, like the controller), all as
//! equal-and-opposite joint couples. Springs and damping are rapier's implicit joint springs and
//! damping, from the URDF.
//!
//! # The active-assistive reference
//! Appendix B needs the cable torques of a passive run. An active-assistive scenario runs itself
//! in passive mode too (same model, controller and seed, nothing recorded), on a second thread
//! in lockstep: it streams τ_d(k) = B f of every control step to the patient of Appendix B, who
//! needs τ_d(k) and τ_d(k − 1) only. The results are those of running the two one after the
//! other; the wall time is that of one run on a 2-core machine.
//!
//! The passive run reads nothing of `[patient]`, so the runs of a sweep or comparison that differ
//! only there (patients, efforts) share one: each reference simulated in full is kept in memory
//! (the last [`references::KEPT`]), keyed by the rest of the scenario and the model, and a later
//! run with the same key replays it instead of simulating it again. The passive run is
//! deterministic in its key, so a replayed reference is bit-identical to a simulated one.

pub mod config;
pub mod controller;
pub mod dynamics;
pub mod patient;
pub mod resistive;
pub mod validate;

use crate::error::{Error, Result};
use crate::metrics::Metrics;
use crate::model::{JointKind, PlanarModel};
use crate::physics::{PhysicsSettings, World};
use crate::robots::RunOutput;
use crate::scenario::Scenario;
use crate::trace::{rgb, GeometryKind, Layout, SeriesId, Trace, TraceSink, TrackId, SINK_BLOCK};
use config::{CableLegFile, Derivatives, Mode};
use controller::{
    CableLimits, Command, Controller, ControllerSettings, DesiredDerivatives, Sensors, Trajectory,
};
use dynamics::{paper_to_plane, CableGeometry, LegModel, LegParams, Segment};
use nalgebra::{Vector2, Vector4};
use patient::{AssistivePatient, EffortModel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use resistive::ResistiveParams;

/// One cable: its frames in the model.
#[derive(Clone, Debug)]
pub struct CableRef {
    /// Name from the scenario.
    pub name: String,
    /// Frame index of the cuff.
    pub attachment: usize,
    /// Frame index of the anchor.
    pub anchor: usize,
}

/// A cable-leg scenario, loaded and checked: the model (immutable) and the run settings.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The scenario file as parsed.
    pub file: CableLegFile,
    /// The planar model from the URDF.
    pub model: PlanarModel,
    /// The true analytic model of the leg (from the URDF), used by the plant's torque meters.
    pub truth: LegModel,
    /// Joint indices of hip and knee in the model.
    pub joint_index: [usize; 2],
    /// Cables in scenario order (two on the thigh, then two on the shank).
    pub cables: Vec<CableRef>,
    /// Limits per cable.
    pub limits: [CableLimits; 4],
    /// Physics settings.
    pub physics: PhysicsSettings,
    /// Physics steps per control period.
    pub steps_per_control: u64,
    /// Physics steps in the run.
    pub total_steps: u64,
    /// Frame of the shank's distal end, for drawing, if the URDF has one.
    pub ankle_frame: Option<usize>,
}

const TOL: f64 = 1e-9;

/// Memory a recorded control step holds (31 series, 26 points, 8 styles, and the forces and
/// patient logs), bytes, with room to spare.
const TRACE_BYTES_PER_SAMPLE: f64 = 900.0;
/// The most memory a recording may hold, bytes.
const TRACE_MEMORY_LIMIT_BYTES: f64 = 4e9;

impl Setup {
    /// Loads the URDF and checks every setting.
    pub fn new(scenario: &Scenario) -> Result<Self> {
        let file: CableLegFile = scenario.parse()?;
        scenario.check_physics(&file.physics)?;
        let bad = |m: String| scenario.error(m);
        let bad_at = |key: &str, m: String| scenario.error_at(key, m);
        let model = crate::model::urdf::load_file(&scenario.resolve(&file.model.urdf))?;
        let physics = file.physics.settings();

        // Control period: a whole number of physics steps.
        let c = &file.controller;
        if !(c.period_s.is_finite() && c.period_s > 0.0) {
            return Err(bad_at(
                "controller.period_s",
                format!(
                    "controller.period_s must be a positive number of seconds, got {}",
                    c.period_s
                ),
            ));
        }
        let ratio = c.period_s / physics.dt_s;
        if (ratio - ratio.round()).abs() > 1e-6 || ratio.round() < 1.0 {
            return Err(bad_at(
                "controller.period_s",
                format!(
                    "controller.period_s = {} must be a whole multiple of physics.dt_s = {}",
                    c.period_s, physics.dt_s
                ),
            ));
        }
        for (key, v) in [("md", c.md.get()), ("cd", c.cd.get()), ("kd", c.kd.get())] {
            if v.iter().any(|x| !x.is_finite() || *x <= 0.0) {
                return Err(bad_at(
                    &format!("controller.{key}"),
                    format!(
                    "controller.{key} must be positive (a positive-definite diagonal), got {v:?}"
                ),
                ));
            }
        }
        if !(c.estimate_tolerance.is_finite() && (0.0..0.5).contains(&c.estimate_tolerance)) {
            return Err(bad_at(
                "controller.estimate_tolerance",
                format!(
                    "controller.estimate_tolerance must be a fraction in [0, 0.5), got {}",
                    c.estimate_tolerance
                ),
            ));
        }
        let steps_per_control = ratio.round() as u64;
        let total_steps = (scenario.meta.duration_s / physics.dt_s).round() as u64;

        // Joints.
        let joint = |name: &str| -> Result<usize> {
            let j = model.joint_index(name).ok_or_else(|| Error::Urdf {
                file: model.source.clone(),
                message: format!("the cable leg needs a joint named '{name}'"),
            })?;
            match model.joints[j].kind {
                JointKind::Revolute { planar_sign } if planar_sign < 0.0 => Ok(j),
                _ => Err(Error::Urdf {
                    file: model.source.clone(),
                    message: format!(
                        "joint '{name}' must be revolute about +y (axis 0 1 0), the paper's positive θ"
                    ),
                }),
            }
        };
        let hip = joint("hip")?;
        let knee = joint("knee")?;
        let thigh = model.joints[hip].child;
        let shank = model.joints[knee].child;
        if model.joints[hip].parent != 0 || model.joints[knee].parent != thigh {
            return Err(Error::Urdf {
                file: model.source.clone(),
                message: "expected the chain world -hip-> thigh -knee-> shank".into(),
            });
        }

        // Cables.
        if file.cables.len() != 4 {
            return Err(bad_at(
                "cables",
                format!(
                    "expected 4 [[cables]] (two on the thigh, then two on the shank), got {}",
                    file.cables.len()
                ),
            ));
        }
        let mut cables = Vec::new();
        let mut limits = [CableLimits {
            f_min_n: 0.0,
            f_max_n: 0.0,
            df_max_n: 0.0,
        }; 4];
        for (i, cs) in file.cables.iter().enumerate() {
            let key = format!("cables[{i}] ('{}')", cs.name);
            let frame = |what: &str, name: &str| -> Result<usize> {
                model.frame_index(name).ok_or_else(|| {
                    bad_at(&format!("cables[{i}].{what}"), format!(
                        "{key}.{what} = \"{name}\" is not a frame (a massless link on a fixed joint) in {}",
                        model.source
                    ))
                })
            };
            let attachment = frame("attachment", &cs.attachment)?;
            let anchor = frame("anchor", &cs.anchor)?;
            let want_body = if i < 2 { thigh } else { shank };
            if model.frames[attachment].link != want_body {
                return Err(bad_at(&format!("cables[{i}].attachment"), format!(
                    "{key}.attachment = \"{}\" must be on link '{}' (cables 1-2 on the thigh, 3-4 on the shank)",
                    cs.attachment, model.links[want_body].name
                )));
            }
            if model.frames[anchor].link != 0 {
                return Err(bad_at(
                    &format!("cables[{i}].anchor"),
                    format!(
                        "{key}.anchor = \"{}\" must be fixed to the world link '{}'",
                        cs.anchor, model.links[0].name
                    ),
                ));
            }
            let (lo, hi, d) = (cs.f_min_n, cs.f_max_n, cs.df_max_n);
            if !(lo.is_finite() && hi.is_finite() && d.is_finite()) || lo < 0.0 || d <= 0.0 {
                let which = if lo < 0.0 || !lo.is_finite() {
                    "f_min_n"
                } else {
                    "df_max_n"
                };
                return Err(bad_at(&format!("cables[{i}].{which}"), format!(
                    "{key}: f_min_n must be >= 0 and df_max_n > 0, got f_min_n = {lo}, df_max_n = {d}"
                )));
            }
            if lo > hi {
                return Err(bad_at(
                    &format!("cables[{i}].f_min_n"),
                    format!("{key}: f_min_n = {lo} N is greater than f_max_n = {hi} N"),
                ));
            }
            limits[i] = CableLimits {
                f_min_n: lo,
                f_max_n: hi,
                df_max_n: d,
            };
            cables.push(CableRef {
                name: cs.name.clone(),
                attachment,
                anchor,
            });
        }
        let init = &file.initial;
        if let Some((i, l)) = limits
            .iter()
            .enumerate()
            .find(|(_, l)| init.cable_force_n < l.f_min_n || init.cable_force_n > l.f_max_n)
        {
            return Err(bad_at("initial.cable_force_n", format!(
                "initial.cable_force_n = {} N is outside [f_min_n, f_max_n] = [{}, {}] of cable '{}'",
                init.cable_force_n, l.f_min_n, l.f_max_n, file.cables[i].name
            )));
        }
        let p = &file.patient;
        if !(0.0..=1.0).contains(&p.fraction_min)
            || !(0.0..=1.0).contains(&p.fraction_max)
            || p.fraction_min > p.fraction_max
        {
            return Err(bad_at("patient.fraction_max", format!(
                "patient.fraction_min <= patient.fraction_max must both lie in [0, 1], got {} and {}",
                p.fraction_min, p.fraction_max
            )));
        }
        if p.rate_max_nm_per_s
            .iter()
            .any(|r| !r.is_finite() || *r <= 0.0)
        {
            return Err(bad_at(
                "patient.rate_max_nm_per_s",
                "patient.rate_max_nm_per_s must be positive".into(),
            ));
        }
        if !(file.trajectory.period_s.is_finite() && file.trajectory.period_s > 0.0) {
            return Err(bad_at(
                "trajectory.period_s",
                format!(
                    "trajectory.period_s must be positive, got {}",
                    file.trajectory.period_s
                ),
            ));
        }
        if !(file.resistive.scale.is_finite() && file.resistive.scale >= 0.0) {
            return Err(bad_at(
                "resistive.scale",
                "resistive.scale must be >= 0".into(),
            ));
        }
        let s = &file.sensors;
        if [s.angle_noise_rad, s.rate_noise_radps, s.torque_noise_nm]
            .iter()
            .any(|x| !x.is_finite() || *x < 0.0)
        {
            return Err(bad("sensors.*: noise levels must be >= 0".into()));
        }
        let frames: Vec<(usize, usize)> = cables.iter().map(|c| (c.attachment, c.anchor)).collect();
        let truth = analytic_model(&model, &frames, file.physics.gravity_mps2)?;
        let ankle_frame = model
            .frame_index("ankle")
            .filter(|&f| model.frames[f].link == shank);
        Ok(Self {
            file,
            model,
            truth,
            joint_index: [hip, knee],
            cables,
            limits,
            physics,
            steps_per_control,
            total_steps,
            ankle_frame,
        })
    }

    /// `[record] enabled`.
    pub fn record_by_default(&self) -> bool {
        self.file.record.enabled
    }

    fn rng(&self, stream: u64) -> ChaCha8Rng {
        let mut r = ChaCha8Rng::seed_from_u64(self.file.scenario.seed);
        r.set_stream(stream);
        r
    }

    /// The controller's settings from the scenario.
    pub fn controller_settings(&self) -> ControllerSettings {
        let c = &self.file.controller;
        ControllerSettings {
            period_s: c.period_s,
            md: c.md.get(),
            cd: c.cd.get(),
            kd: c.kd.get(),
            derivatives: match c.derivatives {
                Derivatives::ForwardDifference => DesiredDerivatives::ForwardDifference,
                Derivatives::Analytic => DesiredDerivatives::Analytic,
            },
            hold_compensation: c.hold_compensation,
            estimate_extrapolation: c.estimate_extrapolation,
            limits: self.limits,
        }
    }

    /// The desired path.
    pub fn trajectory(&self) -> Trajectory {
        let t = &self.file.trajectory;
        Trajectory {
            amplitude_rad: [
                t.hip_amplitude_deg.to_radians(),
                t.knee_amplitude_deg.to_radians(),
            ],
            omega_radps: 2.0 * std::f64::consts::PI / t.period_s,
        }
    }

    /// The controller's model estimate: the truth with the configured tolerance.
    pub fn estimate(&self) -> LegModel {
        let tol = self.file.controller.estimate_tolerance;
        if tol == 0.0 {
            return self.truth.clone();
        }
        let mut rng = self.rng(3);
        self.truth
            .perturbed(|| tol * (2.0 * rng.random::<f64>() - 1.0))
    }

    /// Runs the scenario (and, in active-assistive mode, its passive reference first), keeping
    /// the trace when `keep_trace` or a `sink` is given; the sink gets it in blocks as it grows.
    pub fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
        if keep_trace || sink.is_some() {
            let samples = self.control_steps();
            let bytes = samples as f64 * TRACE_BYTES_PER_SAMPLE;
            if bytes > TRACE_MEMORY_LIMIT_BYTES {
                return Err(Error::Simulation(format!(
                    "recording {samples} control steps would hold about {:.1} GB in memory (limit {:.0} GB): shorten scenario.duration_s, lengthen controller.period_s, or run without a recording (--no-rrd)",
                    bytes / 1e9,
                    TRACE_MEMORY_LIMIT_BYTES / 1e9
                )));
            }
        }
        let out = self.simulate_mode(keep_trace, sink)?;
        Ok(RunOutput {
            scenario: self.file.scenario.name.clone(),
            robot: "cable_leg".into(),
            sim_time_s: out.sim_time_s,
            physics_steps: out.physics_steps,
            metrics: out.metrics,
            reference: self
                .file
                .reference
                .iter()
                .map(|(k, v)| (k.clone(), *v))
                .collect(),
            trace: out.trace,
            incomplete: out.incomplete,
        })
    }

    /// Runs the scenario and returns its inputs per control step: the cable tensions and the
    /// patient's torques (for replaying them open loop).
    pub fn record_inputs(&self) -> Result<RecordedInputs> {
        let out = self.simulate_mode(false, None)?;
        Ok(RecordedInputs {
            forces_n: out.forces,
            patient_nm: out.patient,
        })
    }

    /// The scenario in its mode: alone when passive, with its passive reference when
    /// active-assistive.
    fn simulate_mode(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<SimOut> {
        match self.file.patient.mode {
            Mode::Passive => self.simulate(None, keep_trace, sink),
            Mode::ActiveAssistive => {
                self.with_streamed_reference(|r| self.simulate(Some(r), keep_trace, sink))
            }
        }
    }

    /// Runs `main` with the passive reference of this scenario: replayed if this process has
    /// simulated it already (see the module notes), otherwise streamed from the passive run going
    /// on another thread, one control step at a time, so that the two runs overlap on two cores
    /// (the patient at step k needs the reference at k and k − 1 only).
    fn with_streamed_reference(
        &self,
        main: impl FnOnce(patient::Reference) -> Result<SimOut>,
    ) -> Result<SimOut> {
        let key = self.reference_key();
        if let Some(known) = references::get(&key) {
            return main(patient::Reference::recorded(known.to_vec()));
        }
        std::thread::scope(|scope| {
            let (tx, rx) = std::sync::mpsc::channel();
            let passive = scope.spawn(move || {
                let mut fed = Vec::with_capacity(self.control_steps());
                let mut feed = |v: [f64; 2]| {
                    fed.push(v);
                    // A closed receiver means the main run stopped; it reports why.
                    let _ = tx.send(v);
                };
                let out = self.simulate_feeding(None, false, None, Some(&mut feed))?;
                Ok::<_, Error>((out.incomplete.is_none(), fed))
            });
            let out = main(patient::Reference::streamed(rx));
            match passive.join() {
                Ok(Ok((complete, fed))) => {
                    if complete {
                        references::put(key, fed);
                    }
                    out
                }
                Ok(Err(e)) => Err(e),
                Err(_) => Err(Error::Simulation(
                    "the passive reference run panicked".into(),
                )),
            }
        })
    }

    /// What the passive reference run depends on: every setting but `[patient]`, and the
    /// model (Rust's `Debug` prints every number so that it reads back exactly).
    fn reference_key(&self) -> String {
        let mut file = self.file.clone();
        file.patient = config::PatientSection::default();
        format!("{file:?}\n{:?}", self.model)
    }

    /// Control steps in the run.
    fn control_steps(&self) -> usize {
        (self.total_steps / self.steps_per_control.max(1)) as usize + 1
    }

    /// One simulation. `reference`: the passive run's cable torques (active-assistive mode).
    fn simulate(
        &self,
        reference: Option<patient::Reference>,
        keep_trace: bool,
        sink: Option<&mut dyn TraceSink>,
    ) -> Result<SimOut> {
        self.simulate_feeding(reference, keep_trace, sink, None)
    }

    /// One simulation that also hands its cable torques, control step by control step, to
    /// `feed` (a passive reference for an active-assistive run).
    fn simulate_feeding(
        &self,
        reference: Option<patient::Reference>,
        keep_trace: bool,
        mut sink: Option<&mut dyn TraceSink>,
        mut feed: Option<&mut dyn FnMut([f64; 2])>,
    ) -> Result<SimOut> {
        let mut world = World::new(&self.model, &self.physics)?;
        let init = &self.file.initial;
        let nj = self.model.ndofs();
        let mut q0 = vec![0.0; nj];
        let mut qd0 = vec![0.0; nj];
        let [hip, knee] = self.joint_index;
        q0[hip] = init.hip_deg.to_radians();
        q0[knee] = init.knee_deg.to_radians();
        qd0[hip] = init.hip_rate_deg_per_s.to_radians();
        qd0[knee] = init.knee_rate_deg_per_s.to_radians();
        world.set_state(&q0, &qd0)?;

        let f0 = [init.cable_force_n; 4];
        let settings = self.controller_settings();
        let path = self.trajectory();
        let mut controller = Controller::new(settings.clone(), self.estimate(), path, f0);
        let resistive = self
            .file
            .resistive
            .enabled
            .then(|| ResistiveParams::paper().scaled(self.file.resistive.scale));
        let mut patient = reference.map(|r| {
            let p = &self.file.patient;
            AssistivePatient::new(
                EffortModel {
                    fraction_min: p.fraction_min,
                    fraction_max: p.fraction_max,
                    rate_max_nm_per_s: p.rate_max_nm_per_s,
                },
                r,
                self.rng(2),
            )
        });
        let mut noise = Noise {
            rng: self.rng(1),
            angle: self.file.sensors.angle_noise_rad,
            rate: self.file.sensors.rate_noise_radps,
            torque: self.file.sensors.torque_noise_nm,
        };
        let mut rec = (keep_trace || sink.is_some()).then(|| Recorder::new(self));
        let mut sent = 0usize;
        let mut acc = Accumulator::new(self);

        let period = settings.period_s;
        let dt = self.physics.dt_s;
        let mut qbuf = vec![0.0; nj];
        let mut qdbuf = vec![0.0; nj];
        let read = |w: &World, qb: &mut [f64], qdb: &mut [f64]| -> ([f64; 2], [f64; 2]) {
            w.joint_positions(qb);
            w.joint_velocities(qdb);
            ([qb[hip], qb[knee]], [qdb[hip], qdb[knee]])
        };
        let mut meter_prev: Option<[f64; 2]> = None;
        let mut forces = f0;
        let mut tau_p = [0.0; 2];
        let mut previous_case = None;
        let mut forces_log = Vec::new();
        let mut patient_log = Vec::new();
        let mut incomplete = None;
        let speed_bound = self.file.physics.max_joint_speed_radps;
        let mut steps_run = 0;
        // The state after each step is the state at the start of the next: read once per step.
        let (mut q, mut qd) = read(&world, &mut qbuf, &mut qdbuf);
        for step in 0..self.total_steps {
            if let Some(why) = divergence(&q, &qd, speed_bound) {
                incomplete = Some(format!("diverged at t = {:.4} s: {why}", step as f64 * dt));
                break;
            }
            if step % self.steps_per_control == 0 && crate::interrupt::requested() {
                incomplete = Some(format!(
                    "interrupted (Ctrl-C) at t = {:.4} s",
                    step as f64 * dt
                ));
                break;
            }
            steps_run = step + 1;
            let tau_m = resistive
                .as_ref()
                .map(|r| r.torques(&q, &qd))
                .unwrap_or([0.0; 2]);
            if step % self.steps_per_control == 0 {
                let k = (step / self.steps_per_control) as usize;
                let t = k as f64 * period;
                let sensors = Sensors {
                    t_s: t,
                    q: [
                        q[0] + noise.draw(noise.angle),
                        q[1] + noise.draw(noise.angle),
                    ],
                    qd: [
                        qd[0] + noise.draw(noise.rate),
                        qd[1] + noise.draw(noise.rate),
                    ],
                    torque_meter_prev: meter_prev,
                };
                let cmd = controller.update(&sensors);
                let before = forces;
                forces = cmd.forces_n;
                tau_p = patient
                    .as_mut()
                    .map(|p| p.torque(k, period))
                    .unwrap_or([0.0; 2]);
                // Torque meters, Eq. (17), sampled now, delivered at the next control step.
                let m = &self.truth;
                let b = m.cable_jacobian(&q);
                let q_cable = b * Vector4::from(forces);
                let tau = Vector2::new(tau_m[0] + tau_p[0], tau_m[1] + tau_p[1]);
                let net = -m.damping(&qd) - m.spring(&q) - m.gravity(&q) + q_cable + tau;
                meter_prev = Some([
                    net.x + noise.draw(noise.torque),
                    net.y + noise.draw(noise.torque),
                ]);
                if let Some(feed) = feed.as_mut() {
                    feed([q_cable.x, q_cable.y]);
                }
                forces_log.push(forces);
                patient_log.push(tau_p);
                acc.control_step(&before, &cmd, &q_cable, &tau_p);
                if cmd.allocation.singular_cases > 0 && acc.singular == 0 {
                    if let Some(rec) = rec.as_mut() {
                        rec.trace.event(
                            t,
                            step as i64,
                            format!(
                                "t = {t:.2} s: {} cable case(s) skipped, singular Jacobian (a cable through a joint)",
                                cmd.allocation.singular_cases
                            ),
                        );
                    }
                }
                if previous_case != Some(cmd.allocation.case) {
                    if let (Some(rec), Some(prev)) = (rec.as_mut(), previous_case) {
                        rec.trace
                            .event(t, step as i64, switch_text(prev, cmd.allocation.case, t));
                    }
                    previous_case = Some(cmd.allocation.case);
                }
                if let Some(rec) = rec.as_mut() {
                    rec.sample(
                        self,
                        &world,
                        Sample {
                            t,
                            step: step as i64,
                            q,
                            qd,
                            path: &path,
                            cmd: &cmd,
                            cable_torque: [q_cable.x, q_cable.y],
                            tau_p,
                            tau_m,
                        },
                    );
                    let n = rec.trace.len();
                    if let Some(sink) = sink.as_deref_mut() {
                        if n - sent >= SINK_BLOCK {
                            sink.samples(&rec.trace, sent..n)?;
                            sent = n;
                        }
                    }
                }
            }
            for (c, &f) in self.cables.iter().zip(&forces) {
                world.apply_cable_tension(c.attachment, c.anchor, f);
            }
            world.apply_joint_effort(hip, tau_m[0] + tau_p[0]);
            world.apply_joint_effort(knee, tau_m[1] + tau_p[1]);
            world.step();
            (q, qd) = read(&world, &mut qbuf, &mut qdbuf);
            acc.physics_step((step + 1) as f64 * dt, &q, &qd, &path);
        }
        if let (Some(why), Some(rec)) = (&incomplete, rec.as_mut()) {
            let t = steps_run as f64 * dt;
            rec.trace.event(
                t,
                steps_run as i64,
                format!("INCOMPLETE: the run stopped early, {why}"),
            );
        }
        let metrics = acc.finish(self);
        Ok(SimOut {
            incomplete,
            sim_time_s: steps_run as f64 * dt,
            physics_steps: world.steps(),
            metrics,
            trace: rec.map(|r| r.trace).unwrap_or_default(),
            forces: forces_log,
            patient: patient_log,
        })
    }
}

/// A run's inputs, one entry per control step.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedInputs {
    /// Cable tensions, N.
    pub forces_n: Vec<[f64; 4]>,
    /// Patient torques (hip, knee), N·m.
    pub patient_nm: Vec<[f64; 2]>,
}

struct SimOut {
    incomplete: Option<String>,
    sim_time_s: f64,
    physics_steps: u64,
    metrics: Metrics,
    trace: Trace,
    forces: Vec<[f64; 4]>,
    patient: Vec<[f64; 2]>,
}

/// Why a joint state is a diverged one, if it is.
fn divergence(q: &[f64; 2], qd: &[f64; 2], max_speed: f64) -> Option<String> {
    let names = ["hip", "knee"];
    for j in 0..2 {
        if !q[j].is_finite() {
            return Some(format!("{} angle = {}", names[j], q[j]));
        }
        if !qd[j].is_finite() || qd[j].abs() > max_speed {
            return Some(format!(
                "{} speed = {} rad/s (bound physics.max_joint_speed_radps = {max_speed})",
                names[j], qd[j]
            ));
        }
    }
    None
}

fn switch_text(from: controller::Case, to: controller::Case, t: f64) -> String {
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

/// Builds the paper's analytic model from a planar model with joints `hip` and `knee` and the
/// given cables as `(cuff frame, anchor frame)` indices, checking that the model has the paper's
/// shape (see [`dynamics`] for the axis mapping). `gravity` in m/s².
pub fn analytic_model(
    model: &PlanarModel,
    cables: &[(usize, usize)],
    gravity: f64,
) -> Result<LegModel> {
    let err = |m: String| Error::Urdf {
        file: model.source.clone(),
        message: m,
    };
    let find = |name: &str| {
        model
            .joint_index(name)
            .ok_or_else(|| err(format!("the cable leg needs a joint named '{name}'")))
    };
    let (hip, knee) = (find("hip")?, find("knee")?);
    // The analytic model's coordinates are (hip, knee) in the model's joint order.
    if model.ndofs() != 2 || hip != 0 || knee != 1 {
        return Err(err(format!(
            "the cable leg has exactly two moving joints, 'hip' then 'knee'; this model has {}: {}",
            model.ndofs(),
            model
                .joints
                .iter()
                .map(|j| j.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let hj = &model.joints[hip];
    let kj = &model.joints[knee];
    let (thigh, shank) = (&model.links[hj.child], &model.links[kj.child]);
    let on_axis = |what: &str, p: [f64; 2]| -> Result<f64> {
        if p[0].abs() > TOL || p[1] > 0.0 {
            return Err(err(format!(
                "{what} must lie on the segment axis, straight below its joint (x = 0, z <= 0), got x = {}, z = {}",
                p[0], p[1]
            )));
        }
        Ok(-p[1])
    };
    if hj.parent_from_joint.angle.abs() > TOL || kj.parent_from_joint.angle.abs() > TOL {
        return Err(err(
            "joints 'hip' and 'knee' must have no rpy rotation".into()
        ));
    }
    let l1 = on_axis("joint 'knee' origin", kj.parent_from_joint.translation)?;
    let c1 = on_axis(
        &format!("link '{}' centre of mass", thigh.name),
        thigh.com_in_link,
    )?;
    let c2 = on_axis(
        &format!("link '{}' centre of mass", shank.name),
        shank.com_in_link,
    )?;
    let spring = |j: &crate::model::Joint| j.spring.map(|s| s.stiffness).unwrap_or(0.0);
    for j in [hj, kj] {
        if j.spring.is_some_and(|s| s.reference.abs() > TOL) {
            return Err(err(format!(
                "joint '{}': the paper's springs rest at 0 (Eq. 4)",
                j.name
            )));
        }
    }
    let params = LegParams {
        mass_kg: [thigh.mass_kg, shank.mass_kg],
        thigh_length_m: l1,
        com_m: [c1, c2],
        inertia_kgm2: [thigh.inertia_kgm2, shank.inertia_kgm2],
        stiffness_nm_per_rad: [spring(hj), spring(kj)],
        damping_nms_per_rad: [hj.damping, kj.damping],
        gravity_mps2: gravity,
    };
    let hip_at = hj.parent_from_joint.translation;
    let geometry = cables
        .iter()
        .map(|&(attachment, anchor)| {
            let a = &model.frames[attachment];
            let [x, z] = a.point_in_link;
            let anchor = model.frames[anchor].point_in_link;
            CableGeometry {
                segment: if a.link == hj.child {
                    Segment::Thigh
                } else {
                    Segment::Shank
                },
                d_m: -z,
                w_m: -x,
                anchor_m: paper_to_plane([anchor[0] - hip_at[0], anchor[1] - hip_at[1]]),
            }
        })
        .collect();
    Ok(LegModel {
        params,
        cables: geometry,
    })
}

struct Noise {
    rng: ChaCha8Rng,
    angle: f64,
    rate: f64,
    torque: f64,
}

impl Noise {
    /// A zero-mean Gaussian draw (Box–Muller); no draw at all when `std` is 0, so that
    /// noise-free runs do not depend on the generator.
    fn draw(&mut self, std: f64) -> f64 {
        if std == 0.0 {
            return 0.0;
        }
        let u1: f64 = self.rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2: f64 = self.rng.random();
        std * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// Metrics gathered while the run goes.
struct Accumulator {
    ss_from: f64,
    sign: [i8; 3],
    crossings: [u64; 3],
    max_ss: [f64; 3],
    max_ss_rate: [f64; 3],
    max_all: [f64; 3],
    sum_sq: [f64; 3],
    n_ss: u64,
    violations: u64,
    infeasible: u64,
    singular: u64,
    switches: u64,
    last_case: Option<controller::Case>,
    peak: [f64; 4],
    at_min: [u64; 4],
    controls: u64,
    patient_abs: f64,
    cable_abs: f64,
    limits: [CableLimits; 4],
}

impl Accumulator {
    fn new(setup: &Setup) -> Self {
        Self {
            ss_from: setup.file.metrics.steady_state_from_s,
            sign: [0; 3],
            crossings: [0; 3],
            max_ss: [0.0; 3],
            max_ss_rate: [0.0; 3],
            max_all: [0.0; 3],
            sum_sq: [0.0; 3],
            n_ss: 0,
            violations: 0,
            infeasible: 0,
            singular: 0,
            switches: 0,
            last_case: None,
            peak: [0.0; 4],
            at_min: [0; 4],
            controls: 0,
            patient_abs: 0.0,
            cable_abs: 0.0,
            limits: setup.limits,
        }
    }

    fn physics_step(&mut self, t: f64, q: &[f64; 2], qd: &[f64; 2], path: &Trajectory) {
        let (d, dv) = (path.position(t), path.velocity(t));
        let e = [d[0] - q[0], d[1] - q[1], d[0] + d[1] - q[0] - q[1]];
        let ev = [dv[0] - qd[0], dv[1] - qd[1], dv[0] + dv[1] - qd[0] - qd[1]];
        for i in 0..3 {
            let a = e[i].to_degrees().abs();
            self.max_all[i] = self.max_all[i].max(a);
            if t >= self.ss_from - 1e-12 {
                // Sign changes of the error, with a 1e-3 deg dead band against numerical noise.
                let d = e[i].to_degrees();
                let s = if d > 1e-3 {
                    1
                } else if d < -1e-3 {
                    -1
                } else {
                    0
                };
                if s != 0 {
                    if self.sign[i] != 0 && s != self.sign[i] {
                        self.crossings[i] += 1;
                    }
                    self.sign[i] = s;
                }
                self.max_ss[i] = self.max_ss[i].max(a);
                self.max_ss_rate[i] = self.max_ss_rate[i].max(ev[i].to_degrees().abs());
                self.sum_sq[i] += a * a;
            }
        }
        if t >= self.ss_from - 1e-12 {
            self.n_ss += 1;
        }
    }

    fn control_step(
        &mut self,
        before: &[f64; 4],
        cmd: &Command,
        q_cable: &Vector2<f64>,
        tau_p: &[f64; 2],
    ) {
        self.controls += 1;
        let eps = 1e-9;
        let mut bad = false;
        for (i, (&f, l)) in cmd.forces_n.iter().zip(&self.limits).enumerate() {
            if f < l.f_min_n - eps
                || f > l.f_max_n + eps
                || (f - before[i]).abs() > l.df_max_n + eps
            {
                bad = true;
            }
            self.peak[i] = self.peak[i].max(f);
            if (f - l.f_min_n).abs() <= eps {
                self.at_min[i] += 1;
            }
        }
        self.violations += u64::from(bad);
        self.infeasible += u64::from(!cmd.allocation.acceptable);
        self.singular += u64::from(cmd.allocation.singular_cases > 0);
        if let Some(c) = self.last_case {
            if c != cmd.allocation.case {
                self.switches += 1;
            }
        }
        self.last_case = Some(cmd.allocation.case);
        self.patient_abs += tau_p[0].abs() + tau_p[1].abs();
        self.cable_abs += q_cable.x.abs() + q_cable.y.abs();
    }

    fn finish(self, setup: &Setup) -> Metrics {
        let mut m = Metrics::default();
        let names = ["thigh", "knee", "shank_abs"];
        for (i, n) in names.iter().enumerate() {
            m.number(&format!("ss_max_abs_err_{n}_deg"), self.max_ss[i]);
        }
        let n = self.n_ss.max(1) as f64;
        for (i, name) in names.iter().enumerate() {
            m.number(&format!("rms_err_{name}_deg"), (self.sum_sq[i] / n).sqrt());
        }
        for (i, name) in names.iter().enumerate() {
            m.number(&format!("max_abs_err_{name}_deg"), self.max_all[i]);
        }
        for (i, name) in names.iter().enumerate() {
            m.number(
                &format!("ss_max_abs_rate_err_{name}_deg_s"),
                self.max_ss_rate[i],
            );
        }
        m.number("cable_limit_violations", self.violations as f64);
        m.number("infeasible_control_steps", self.infeasible as f64);
        m.number("singular_control_steps", self.singular as f64);
        m.number("case_switches", self.switches as f64);
        let names: Vec<String> = setup.cables.iter().map(|c| c.name.clone()).collect();
        m.by_name(
            "peak_force_n",
            names.iter().cloned().zip(self.peak).collect(),
        );
        let controls = self.controls.max(1) as f64;
        m.by_name(
            "time_at_f_min_fraction",
            names
                .iter()
                .cloned()
                .zip(self.at_min.iter().map(|&c| c as f64 / controls))
                .collect(),
        );
        let total = self.patient_abs + self.cable_abs;
        m.number(
            "patient_torque_share",
            if total > 0.0 {
                self.patient_abs / total
            } else {
                0.0
            },
        );
        let cfg = &setup.file.metrics;
        let periods = ((setup.total_steps as f64 * setup.physics.dt_s - self.ss_from)
            / setup.file.trajectory.period_s)
            .max(1e-9);
        let per_period = self.crossings.iter().copied().max().unwrap_or(0) as f64 / periods;
        m.number("error_crossings_per_period", per_period);
        let worst = self.max_ss.iter().copied().fold(0.0, f64::max);
        m.text(
            "classification",
            if per_period > cfg.oscillation_crossings_per_period {
                "oscillating"
            } else if worst > cfg.reach_tolerance_deg {
                "not_reaching"
            } else {
                "stable"
            },
        );
        m.number("steady_state_from_s", self.ss_from);
        m
    }
}

struct Sample<'a> {
    t: f64,
    step: i64,
    q: [f64; 2],
    qd: [f64; 2],
    path: &'a Trajectory,
    cmd: &'a Command,
    cable_torque: [f64; 2],
    tau_p: [f64; 2],
    tau_m: [f64; 2],
}

/// Declares and fills the cable leg's trace.
struct Recorder {
    trace: Trace,
    angle: [[SeriesId; 2]; 3],
    rate: [[SeriesId; 2]; 3],
    err: [SeriesId; 3],
    rate_err: [SeriesId; 3],
    force: Vec<SeriesId>,
    case: SeriesId,
    torque: [[SeriesId; 2]; 4],
    segments: TrackId,
    joints: TrackId,
    cuffs: TrackId,
    cables: TrackId,
    pulls: TrackId,
    f_max: f64,
}

/// Length of the cable stubs drawn in the close-up view, m.
const PULL_STUB_M: f64 = 0.3;
const BLUE: u32 = rgb(31, 119, 180);
const ORANGE: u32 = rgb(255, 127, 14);
const GREEN: u32 = rgb(44, 160, 44);
const RED: u32 = rgb(214, 39, 40);
const PURPLE: u32 = rgb(148, 103, 189);
const GREY: u32 = rgb(150, 150, 150);

impl Recorder {
    fn new(setup: &Setup) -> Self {
        let mut t = Trace::default();
        let segs = ["thigh", "knee", "shank_abs"];
        let colors = [BLUE, ORANGE, GREEN];
        let desired_colors = [rgb(120, 170, 220), rgb(255, 190, 130), rgb(140, 210, 140)];
        // One series: an instance of the plot entity plots/<group>, CSV column with its unit.
        let mut add = |group: &str, unit: &str, name: &str, which: &str, color: u32| {
            let (csv, label) = if which.is_empty() {
                (format!("{name}_{unit}"), name.to_string())
            } else {
                (format!("{name}_{which}_{unit}"), format!("{name} {which}"))
            };
            t.add_series(&format!("plots/{group}"), &csv, &label, color)
        };
        let angle = std::array::from_fn(|i| {
            [
                add("angle_deg", "deg", segs[i], "actual", colors[i]),
                add("angle_deg", "deg", segs[i], "desired", desired_colors[i]),
            ]
        });
        let rate = std::array::from_fn(|i| {
            [
                add("rate_deg_s", "deg_s", segs[i], "actual", colors[i]),
                add("rate_deg_s", "deg_s", segs[i], "desired", desired_colors[i]),
            ]
        });
        let err = std::array::from_fn(|i| add("error_deg", "err_deg", segs[i], "", colors[i]));
        let rate_err = std::array::from_fn(|i| {
            add("rate_error_deg_s", "rate_err_deg_s", segs[i], "", colors[i])
        });
        let cable_colors = [BLUE, ORANGE, GREEN, RED];
        let force = setup
            .cables
            .iter()
            .enumerate()
            .map(|(i, c)| add("force_n", "force_n", &c.name, "", cable_colors[i]))
            .collect();
        let case = add("case", "case", "active_case", "", PURPLE);
        let kinds = ["cables", "patient", "resistive", "estimate"];
        let hip_colors = [BLUE, GREEN, GREY, PURPLE];
        let knee_colors = [ORANGE, RED, rgb(90, 90, 90), rgb(200, 150, 230)];
        let torque = std::array::from_fn(|k| {
            [
                add("torque_nm", "nm", kinds[k], "hip", hip_colors[k]),
                add("torque_nm", "nm", kinds[k], "knee", knee_colors[k]),
            ]
        });
        let segments = t.add_track(
            "leg/body/segments",
            GeometryKind::Strip { strips: 2 },
            4,
            &[rgb(60, 60, 200), rgb(60, 140, 60)],
            &[0.025, 0.022],
        );
        let joints = t.add_track(
            "leg/body/joints",
            GeometryKind::Points,
            2,
            &[rgb(20, 20, 20)],
            &[0.03],
        );
        let cuffs = t.add_track(
            "leg/body/cuffs",
            GeometryKind::Points,
            setup.cables.len(),
            &[rgb(230, 200, 40)],
            &[0.018],
        );
        // Cables to their anchors, and stubs along them from the cuffs, coloured by tension.
        let n = setup.cables.len();
        let strips = GeometryKind::Strip { strips: n };
        let cables = t.add_track("leg/cables", strips, 2 * n, &[GREY], &[0.005]);
        let pulls = t.add_track("leg/pull", strips, 2 * n, &[GREY], &[0.005]);
        t.statics.push(crate::trace::StaticPoints {
            path: "leg/anchors".into(),
            points: setup
                .cables
                .iter()
                .map(|c| setup.model.frames[c.anchor].point_in_link)
                .collect(),
            labels: setup
                .cables
                .iter()
                .map(|c| format!("{} anchor", c.name))
                .collect(),
            color: rgb(120, 60, 20),
            radius_m: 0.04,
        });
        t.layout = Some(Layout::Horizontal(
            vec![
                Layout::Vertical(vec![
                    Layout::Tabs(vec![
                        Layout::Spatial2D {
                            name: "Leg (cable pulls to scale 0.3 m)".into(),
                            origin: "/leg".into(),
                            contents: vec!["/leg/body/**".into(), "/leg/pull".into()],
                        },
                        Layout::Spatial2D {
                            name: "Workspace (cables to anchors)".into(),
                            origin: "/leg".into(),
                            contents: vec![
                                "/leg/body/**".into(),
                                "/leg/cables".into(),
                                "/leg/anchors".into(),
                            ],
                        },
                    ]),
                    Layout::TextLog {
                        name: "Case switches".into(),
                        origin: "/events".into(),
                    },
                ]),
                Layout::Vertical(vec![
                    Layout::TimeSeries {
                        name: "Angles (deg)".into(),
                        origin: "/plots/angle_deg".into(),
                    },
                    Layout::TimeSeries {
                        name: "Tracking error (deg)".into(),
                        origin: "/plots/error_deg".into(),
                    },
                    Layout::TimeSeries {
                        name: "Cable forces (N)".into(),
                        origin: "/plots/force_n".into(),
                    },
                ]),
                Layout::Vertical(vec![
                    Layout::TimeSeries {
                        name: "Active case".into(),
                        origin: "/plots/case".into(),
                    },
                    Layout::Tabs(vec![
                        Layout::TimeSeries {
                            name: "Joint torques (N·m)".into(),
                            origin: "/plots/torque_nm".into(),
                        },
                        Layout::TimeSeries {
                            name: "Rates (deg/s)".into(),
                            origin: "/plots/rate_deg_s".into(),
                        },
                        Layout::TimeSeries {
                            name: "Rate error (deg/s)".into(),
                            origin: "/plots/rate_error_deg_s".into(),
                        },
                    ]),
                ]),
            ],
            vec![0.36, 0.38, 0.26],
        ));
        let f_max = setup.limits.iter().map(|l| l.f_max_n).fold(0.0, f64::max);
        Self {
            trace: t,
            angle,
            rate,
            err,
            rate_err,
            force,
            case,
            torque,
            segments,
            joints,
            cuffs,
            cables,
            pulls,
            f_max,
        }
    }

    fn sample(&mut self, setup: &Setup, world: &World, s: Sample) {
        let t = &mut self.trace;
        t.begin_sample(s.t, s.step);
        let d = s.path.position(s.t);
        let dv = s.path.velocity(s.t);
        let act = [s.q[0], s.q[1], s.q[0] + s.q[1]];
        let des = [d[0], d[1], d[0] + d[1]];
        let actv = [s.qd[0], s.qd[1], s.qd[0] + s.qd[1]];
        let desv = [dv[0], dv[1], dv[0] + dv[1]];
        for i in 0..3 {
            t.push(self.angle[i][0], act[i].to_degrees());
            t.push(self.angle[i][1], des[i].to_degrees());
            t.push(self.rate[i][0], actv[i].to_degrees());
            t.push(self.rate[i][1], desv[i].to_degrees());
            t.push(self.err[i], (des[i] - act[i]).to_degrees());
            t.push(self.rate_err[i], (desv[i] - actv[i]).to_degrees());
        }
        for (i, id) in self.force.iter().enumerate() {
            t.push(*id, s.cmd.forces_n[i]);
        }
        t.push(self.case, f64::from(s.cmd.allocation.case.number()));
        let torques = [s.cable_torque, s.tau_p, s.tau_m, s.cmd.tau_hat];
        for (k, v) in torques.iter().enumerate() {
            t.push(self.torque[k][0], v[0]);
            t.push(self.torque[k][1], v[1]);
        }
        let [hip_j, knee_j] = setup.joint_index;
        let hip = world.link_pose(setup.model.joints[hip_j].child).translation;
        let knee = world
            .link_pose(setup.model.joints[knee_j].child)
            .translation;
        let ankle = match setup.ankle_frame {
            Some(f) => world.frame_position(f),
            None => world.frame_position(setup.cables[3].attachment),
        };
        t.push_points(self.segments, &[hip, knee, knee, ankle]);
        t.push_points(self.joints, &[hip, knee]);
        let cuffs: Vec<[f64; 2]> = setup
            .cables
            .iter()
            .map(|c| world.frame_position(c.attachment))
            .collect();
        t.push_points(self.cuffs, &cuffs);
        for (i, c) in setup.cables.iter().enumerate() {
            let anchor = world.frame_position(c.anchor);
            t.push_points(self.cables, &[cuffs[i], anchor]);
            let (color, radius) =
                tension_style(s.cmd.forces_n[i], setup.limits[i].f_min_n, self.f_max);
            t.push_style(self.cables, color, radius);
            // A stub of PULL_STUB_M along the cable from the cuff, for the close-up view.
            let (dx, dy) = (anchor[0] - cuffs[i][0], anchor[1] - cuffs[i][1]);
            let len = (dx * dx + dy * dy).sqrt().max(1e-9);
            let tip = [
                cuffs[i][0] + PULL_STUB_M * dx / len,
                cuffs[i][1] + PULL_STUB_M * dy / len,
            ];
            t.push_points(self.pulls, &[cuffs[i], tip]);
            t.push_style(self.pulls, color, radius);
        }
    }
}

/// Colour and width of a cable by its tension: grey and thin at pre-tension, through orange to
/// red and thick at capacity.
fn tension_style(f: f64, f_min: f64, f_max: f64) -> (u32, f32) {
    let x = ((f - f_min) / (f_max - f_min).max(1e-9)).clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64, u: f64| (a + (b - a) * u).round() as u8;
    let color = if x < 0.5 {
        let u = x / 0.5;
        rgb(
            lerp(170.0, 255.0, u),
            lerp(170.0, 140.0, u),
            lerp(170.0, 0.0, u),
        )
    } else {
        let u = (x - 0.5) / 0.5;
        rgb(lerp(255.0, 200.0, u), lerp(140.0, 0.0, u), 0)
    };
    (color, (0.004 + 0.016 * x) as f32)
}

/// The passive references this process has simulated (see the module notes).
pub mod references {
    use std::collections::VecDeque;
    use std::sync::{Arc, Mutex};

    /// How many references are kept (about 32 kB each for a 20 s run at T = 10 ms).
    pub const KEPT: usize = 16;

    /// τ_d per control step, shared.
    type Torques = Arc<[[f64; 2]]>;

    static KNOWN: Mutex<VecDeque<(String, Torques)>> = Mutex::new(VecDeque::new());

    /// The reference simulated under `key`, if kept.
    pub(super) fn get(key: &str) -> Option<Torques> {
        let known = KNOWN.lock().ok()?;
        known
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| Arc::clone(v))
    }

    /// Keeps `values` under `key`, forgetting the oldest beyond [`KEPT`].
    pub(super) fn put(key: String, values: Vec<[f64; 2]>) {
        if let Ok(mut known) = KNOWN.lock() {
            if known.iter().any(|(k, _)| *k == key) {
                return;
            }
            known.push_back((key, values.into()));
            while known.len() > KEPT {
                known.pop_front();
            }
        }
    }

    /// How many references are kept now.
    pub fn kept() -> usize {
        KNOWN.lock().map(|k| k.len()).unwrap_or(0)
    }

    /// Forgets every reference, so that the next active-assistive run simulates its own (as a
    /// run in a fresh process does; the benchmarks measure that).
    pub fn forget() {
        if let Ok(mut known) = KNOWN.lock() {
            known.clear();
        }
    }
}
