//! The six-bar on the shared co-simulation loop: the plant (the crank motor a saturating
//! torque source at A, the crank encoder, the strapped-in human's torques, braces and load
//! cells) and what it measures on the engine for the metrics ([`super::metrics`]): link
//! angles from the bodies' poses, loop gaps from the closing pins, transmission angles from
//! the pins' positions, crank speed from the engine's joint rate. At the loop's sample
//! instants (every `metrics.sample_period_s`) it records the trace and the estimator's
//! training rows.
//!
//! On the bilateral trainer the plant has a side per linkage (right, then left), each with
//! its pins, loop gaps and strapped-in leg; the one motor turns both, the one encoder reads
//! the crank, and each leg's load cells are read (their noise drawn from the one sensor
//! stream, the right's then the left's); the metrics are the crank's and each side's
//! ([`super::bilateral_metrics`]).

use super::bilateral_metrics::{BilateralAccumulator, BilateralInstant};
use super::bilateral_recording::{BilateralRecorder, BilateralSample};
use super::controller::{Command, Controller, Sensors};
use super::estimator::{self, Estimator};
use super::human::Human;
use super::metrics::{Accumulator, Instant};
use super::model::Linkage;
use super::patient::{Body, Figures, Instant as PatientInstant};
use super::recording::{Recorder, Sample};
use super::safety::CrankSafety;
use super::setup::Setup;
use super::side::{HumanPlant, Measured, PinFrames, SidePlant};
use super::urdf::SIDE_SUFFIXES;
use crate::cosim::noise::{stream, Gaussian};
use crate::cosim::{self, ControlInstant, Flow, JointState, Plant};
use crate::error::Result;
use crate::physics::World;
use crate::robots::RunOutput;
use crate::trace::{Trace, TraceSink};
use std::f64::consts::TAU;

/// What a run with a human records for the estimator's training, one row per trace sample
/// (every `metrics.sample_period_s`): the controller's inputs as it saw them, Eq. 12's target
/// and the truth.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingRow {
    /// h's inputs: F_sh, F_th (load cells, N; on the bilateral trainer the right's then the
    /// left's), crank angle in the cycle (rad), the controller's crank speed (rad/s): as
    /// [`estimator::input_names`].
    pub inputs: Vec<f64>,
    /// τ_motor − τ_r (Eq. 12): the applied motor torque less the empty robot's model torque
    /// at the controller's crank state, N·m.
    pub target_nm: f64,
    /// The true human torque at the crank (the braces' virtual work, both legs'), N·m.
    pub truth_nm: f64,
}

/// The run's figures: the one-leg trainer's, or the bilateral's.
enum Crank {
    One(Box<Accumulator>),
    Two(Box<BilateralAccumulator>),
}

/// The recording: the one-leg trainer's, or the bilateral's.
enum Rec {
    One(Recorder),
    Two(BilateralRecorder),
}

struct SixbarPlant<'a> {
    setup: &'a Setup,
    crank: usize,
    counts: f64,
    applied_nm: f64,
    sides: Vec<SidePlant<'a>>,
    /// The load cells' noise, every leg's from the one sensor stream.
    noise: Gaussian,
    figures: Crank,
    rec: Option<Rec>,
    /// Delivers the true human torque to the controller (its estimator is the truth).
    oracle: bool,
    rows: Option<Vec<TrainingRow>>,
    /// What the run measures of its patient, with a `[patient]`.
    patient: Option<Figures>,
    /// Faults and the supervisor (`[[fault]]`, `[supervisor]`), if the scenario has either.
    safety: Option<CrankSafety>,
}

impl SixbarPlant<'_> {
    /// The patient's figures at a control instant: the impaired legs' together.
    fn patient_instant(&mut self, crank_rad: f64, cmd: &Command) {
        if let Some(f) = &mut self.patient {
            let bodies = self.sides.iter();
            let bodies: Vec<&Body> = bodies
                .filter_map(|s| s.human.as_ref()?.body.as_ref())
                .collect();
            f.instant(PatientInstant::of(
                &bodies,
                crank_rad,
                cmd.stiffness[1],
                self.applied_nm,
            ));
        }
    }

    /// The true human torque at the crank, both legs' (N·m).
    fn truth_nm(&self) -> f64 {
        self.sides
            .iter()
            .filter_map(|s| s.human.as_ref())
            .map(|h| h.truth_nm)
            .sum()
    }

    /// The instant's crank figures.
    fn crank_figures(&self, state: &JointState, cmd: &Command) -> Instant {
        let mut k = Instant {
            crank_rad: state.q[self.crank],
            speed_radps: state.qd[self.crank],
            torque_nm: self.applied_nm,
            model_torque_nm: cmd.feedforward_nm,
            ..Instant::default()
        };
        if self.sides[0].human.is_some() {
            k.human_nm = [self.truth_nm(), cmd.human_estimate_nm];
        }
        k
    }

    /// The instant's figures into the metrics.
    fn take(&mut self, state: &JointState, measured: &[Measured], cmd: &Command) {
        let crank = self.crank_figures(state, cmd);
        match &mut self.figures {
            Crank::One(acc) => {
                let k = self.sides[0].figures(crank, &measured[0]);
                acc.instant(k, measured[0].transmission);
            }
            Crank::Two(acc) => {
                let side = |i: usize| {
                    let s: &SidePlant = &self.sides[i];
                    let mut k = s.figures(crank, &measured[i]);
                    k.human_nm = [s.human.as_ref().map_or(0.0, |h| h.truth_nm), 0.0];
                    k
                };
                let hip = |i: usize| self.sides[i].human.as_ref().map_or(0.0, |h| h.leg[0]);
                acc.instant(BilateralInstant {
                    crank,
                    sides: [side(0), side(1)],
                    transmission_rad: [measured[0].transmission, measured[1].transmission],
                    thigh_rad: [measured[0].leg_angles.0, measured[1].leg_angles.0],
                    hip_rad: [hip(0), hip(1)],
                });
            }
        }
    }

    /// A training row from what the controller saw and did.
    fn training_row(&mut self, sensors: &Sensors, cmd: &Command) {
        if self.sides[0].human.is_none() {
            return;
        }
        let truth_nm = self.truth_nm();
        let (cells, crank, speed) = (
            sensors.load_cells_n,
            sensors.crank_rad,
            cmd.speed_estimate_radps,
        );
        let inputs = match self.sides.len() {
            1 => estimator::inputs(cells[0], crank, speed).to_vec(),
            _ => estimator::bilateral_inputs(cells, crank, speed).to_vec(),
        };
        if let Some(rows) = &mut self.rows {
            rows.push(TrainingRow {
                inputs,
                target_nm: self.applied_nm - cmd.feedforward_nm,
                truth_nm,
            });
        }
    }

    /// The trace's sample of this instant.
    fn record(
        &self,
        trace: &mut Trace,
        world: &World,
        (state, at): (&JointState, ControlInstant),
        measured: &[Measured],
        cmd: &Command,
    ) {
        let (crank, speed) = (state.q[self.crank], state.qd[self.crank]);
        match &self.rec {
            None => {}
            Some(Rec::One(rec)) => {
                let m = &measured[0];
                rec.sample(
                    trace,
                    self.setup,
                    &Sample {
                        t: at.t_s,
                        step: at.step as i64,
                        pins: m.pins,
                        crank,
                        speed,
                        thigh: m.leg_angles.0,
                        knee: m.leg_angles.1,
                        normative: m.normative,
                        cmd,
                        applied_nm: self.applied_nm,
                        gaps_m: self.sides[0].gaps,
                        transmission: m.transmission,
                        human: self.sides[0].human_sample(world, at.t_s),
                    },
                );
            }
            Some(Rec::Two(rec)) => rec.sample(
                trace,
                self.setup,
                &BilateralSample {
                    t: at.t_s,
                    step: at.step as i64,
                    speed,
                    cmd,
                    applied_nm: self.applied_nm,
                    sides: std::array::from_fn(|i| {
                        let (s, m) = (&self.sides[i], &measured[i]);
                        super::bilateral_recording::SideSample {
                            pins: m.pins,
                            fraction: s.fraction(crank),
                            leg_angles: m.leg_angles,
                            normative: m.normative,
                            gaps_m: s.gaps,
                            transmission: m.transmission,
                            human: s.human_sample(world, at.t_s),
                        }
                    }),
                },
            ),
        }
    }
}

impl Plant for SixbarPlant<'_> {
    type Sensors = Sensors;
    type Command = Command;

    fn sense(&mut self, world: &World, state: &JointState, at: ControlInstant) -> Sensors {
        let step = TAU / self.counts;
        let q = state.q[self.crank];
        let mut load_cells_n = [[0.0; 2]; 2];
        for (i, side) in self.sides.iter_mut().enumerate() {
            side.sense(world, state, q, &mut self.noise);
            if let Some(h) = &side.human {
                load_cells_n[i] = h.cells;
            }
        }
        let truth = (self.oracle && self.sides[0].human.is_some()).then(|| self.truth_nm());
        let sensors = Sensors {
            t_s: at.t_s,
            crank_rad: (q / step).round() * step,
            load_cells_n,
            true_human_torque_nm: truth,
        };
        self.safety.as_mut().map_or(sensors, |s| s.sensed(sensors))
    }

    fn timing(&mut self, state: &JointState, at: ControlInstant) -> cosim::Timing {
        let joints = self.sides[0].human.as_ref().map(|h| h.human.joints);
        let f = self.sides[0].fraction(state.q[self.crank]).rem_euclid(1.0);
        let on = |s: &mut CrankSafety| s.control_instant(at.t_s, f, joints, state);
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
        let peak = self.setup.file.motor.peak_torque_nm;
        self.applied_nm = cmd.torque_nm.clamp(-peak, peak);
        if let Some(s) = self.safety.as_mut() {
            s.supervise(sensors, cmd, trace.as_deref_mut());
        }
        let q = state.q[self.crank];
        let measured: Vec<Measured> = self
            .sides
            .iter()
            .map(|s| s.measure(self.setup, world, q))
            .collect();
        self.take(state, &measured, cmd);
        self.patient_instant(q, cmd);
        if at.sample {
            self.training_row(sensors, cmd);
            if let Some(t) = trace {
                self.record(t, world, (state, at), &measured, cmd);
            }
        }
        Ok(Flow::Continue)
    }

    fn actuate(
        &mut self,
        world: &mut World,
        state: &JointState,
        _cmd: &Command,
        _step: u64,
        t_s: f64,
    ) {
        let (u, w, peak) = (
            self.applied_nm,
            state.qd[self.crank],
            self.setup.file.motor.peak_torque_nm,
        );
        let torque = self
            .safety
            .as_mut()
            .map_or(u, |s| s.torque(u, w, peak, t_s));
        world.apply_joint_effort(self.crank, torque);
        for side in &mut self.sides {
            side.actuate(world, state, self.crank, t_s);
        }
        if let Some(s) = self.safety.as_mut() {
            let sides = self.sides.iter().filter_map(|d| d.human.as_ref());
            let forces: Vec<f64> = sides.flat_map(|h| h.forces).collect();
            let joints = self.sides[0].human.as_ref().map(|h| h.human.joints);
            s.after_actuate(world, state, joints, &forces, torque, t_s);
        }
    }

    fn stepped(&mut self, world: &World, _state: &JointState, _step: u64, _t_s: f64) {
        for (n, side) in self.sides.iter_mut().enumerate() {
            for i in 0..2 {
                side.gaps[i] = world.loop_gap_m(side.linkage.index.loops[i]);
                match &mut self.figures {
                    Crank::One(acc) => acc.gap(side.gaps[i]),
                    Crank::Two(acc) => acc.gap(n, side.gaps[i]),
                }
            }
            if let Some(h) = &side.human {
                for b in &h.human.braces {
                    let stretch = b.bushing.state(world).stretch_length_m();
                    match &mut self.figures {
                        Crank::One(acc) => acc.stretch(stretch),
                        Crank::Two(acc) => acc.stretch(n, stretch),
                    }
                }
            }
        }
    }
}

impl Setup {
    /// Runs the scenario; keeps the trace when asked or when a sink takes it.
    pub fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
        self.run_with(keep_trace, sink, false).map(|(o, _)| o)
    }

    /// Runs the scenario and returns, with a human strapped in, one [`TrainingRow`] per
    /// `metrics.sample_period_s` (the estimator's training data).
    pub fn collect(&self) -> Result<(RunOutput, Vec<TrainingRow>)> {
        self.run_with(false, None, true)
    }

    /// The plant's sides: the linkage (on the bilateral trainer the right) and the left.
    fn side_plants<'a>(&'a self, world: &World) -> Result<Vec<SidePlant<'a>>> {
        Ok(match &self.left {
            None => vec![self.side_plant(world, (&self.linkage, self.human.as_ref()), 0.0, "")?],
            Some(left) => vec![
                self.side_plant(
                    world,
                    (&self.linkage, self.human.as_ref()),
                    0.0,
                    SIDE_SUFFIXES[0],
                )?,
                self.side_plant(
                    world,
                    (&left.linkage, self.left_human.as_ref()),
                    left.phase,
                    SIDE_SUFFIXES[1],
                )?,
            ],
        })
    }

    /// One side of the plant: its linkage and leg, the leg's phase lag, its names' suffix.
    fn side_plant<'a>(
        &'a self,
        world: &World,
        (linkage, human): (&'a Linkage, Option<&'a Human>),
        phase: f64,
        suffix: &str,
    ) -> Result<SidePlant<'a>> {
        Ok(SidePlant {
            linkage,
            phase,
            pins: PinFrames::new(&self.model, linkage, suffix)?,
            gaps: linkage.index.loops.map(|l| world.loop_gap_m(l)),
            human: human.map(|human| HumanPlant {
                human,
                braces: human.braces.each_ref().map(|b| b.bushing.state(world)),
                cells: [0.0; 2],
                forces: [0.0; 2],
                truth_nm: 0.0,
                leg: [0.0; 2],
                body: human.patient.as_ref().map(|m| {
                    let (f, dt) = (&self.file, self.schedule.dt_s);
                    Body::new(m, f.scenario.seed, human.initial.0, dt)
                }),
            }),
        })
    }

    /// The plant's figures and recording.
    fn observers(&self, record: bool) -> (Crank, Option<(Rec, Trace)>) {
        let (skip, human, est) = (
            self.file.metrics.skip_cycles,
            self.human.is_some(),
            self.estimator.is_some(),
        );
        match self.left {
            None => (
                Crank::One(Box::new(Accumulator::new(skip, human, est))),
                record.then(|| {
                    let (r, t) = Recorder::declare(self);
                    (Rec::One(r), t)
                }),
            ),
            Some(_) => (
                Crank::Two(Box::new(BilateralAccumulator::new(skip, human, est))),
                record.then(|| {
                    let (r, t) = BilateralRecorder::declare(self);
                    (Rec::Two(r), t)
                }),
            ),
        }
    }

    fn run_with(
        &self,
        keep_trace: bool,
        sink: Option<&mut dyn TraceSink>,
        collect: bool,
    ) -> Result<(RunOutput, Vec<TrainingRow>)> {
        let (q0, qd0) = self.initial_state();
        let crank = self.linkage.index.joints[0];
        let f = &self.file;
        let controller = Controller::new(
            &f.controller,
            self.shaft(),
            q0[crank],
            qd0[crank],
            f.sensors.speed_filter_s,
        )
        .with_estimator(self.estimator.clone());
        self.run_controlled(controller, keep_trace, sink, collect)
    }

    /// Runs the scenario with `controller` in place of the paper's (the FMU's external one);
    /// `collect`: with the estimator's training rows.
    pub fn run_controlled<C>(
        &self,
        mut controller: C,
        keep_trace: bool,
        sink: Option<&mut dyn TraceSink>,
        collect: bool,
    ) -> Result<(RunOutput, Vec<TrainingRow>)>
    where
        C: cosim::Controller<Sensors = Sensors, Command = Command>,
    {
        let mut world = World::new(&self.model, &self.file.physics.settings())?;
        let (q0, qd0) = self.initial_state();
        world.set_state(&q0, &qd0)?;
        let crank = self.linkage.index.joints[0];
        let (figures, observed) = self.observers(keep_trace || sink.is_some());
        let (rec, trace) = observed.unzip();
        let f = &self.file;
        let mut plant = SixbarPlant {
            setup: self,
            crank,
            counts: f.sensors.encoder_counts_per_turn,
            applied_nm: 0.0,
            sides: self.side_plants(&world)?,
            noise: Gaussian::new(f.scenario.seed, stream::SENSORS),
            figures,
            rec,
            oracle: matches!(self.estimator, Some(Estimator::Truth)),
            rows: collect.then(Vec::new),
            patient: self
                .has_patient()
                .then(|| Figures::new(f.metrics.skip_cycles)),
            safety: (self.safety.as_ref())
                .map(|p| CrankSafety::new(p.start(f.scenario.seed), self)),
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
        let (mut metrics, per_cycle) = match &plant.figures {
            Crank::One(acc) => (acc.finish(), acc.per_cycle()),
            Crank::Two(acc) => (acc.finish(), acc.per_cycle()),
        };
        if let Some(p) = &plant.patient {
            metrics.0.extend(p.finish().0);
        }
        if let Some(s) = plant.safety.as_ref() {
            s.safety.finish(&mut metrics);
        }
        Ok((
            RunOutput {
                per_cycle,
                ..RunOutput::from_outcome(
                    &f.scenario,
                    super::NAME,
                    outcome,
                    world.steps(),
                    metrics,
                    &f.reference,
                )
            },
            plant.rows.unwrap_or_default(),
        ))
    }
}
