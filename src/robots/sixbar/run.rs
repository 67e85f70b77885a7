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
use super::geometry::{Design, Pose};
use super::human::Human;
use super::metrics::{Accumulator, Instant};
use super::model::Linkage;
use super::recording::{HumanSample, Recorder, Sample};
use super::setup::Setup;
use super::urdf::SIDE_SUFFIXES;
use crate::cosim::noise::{stream, Gaussian};
use crate::cosim::{self, ControlInstant, Flow, JointState, Plant};
use crate::error::{Error, Result};
use crate::linkage::transmission_angle;
use crate::model::PlanarModel;
use crate::physics::force::BushingState;
use crate::physics::World;
use crate::robots::RunOutput;
use crate::trace::{Trace, TraceSink};
use std::f64::consts::TAU;

/// Where the pins are in the model: link origins (A, B, G, D, H) and frames (C, E, K).
pub(super) struct PinFrames {
    links: [usize; 5],
    frames: [usize; 3],
}

impl PinFrames {
    /// The pins of `linkage` in `model`, its frames' names ending in `suffix`.
    pub(super) fn new(model: &PlanarModel, linkage: &Linkage, suffix: &str) -> Result<PinFrames> {
        let f = |n: &str| {
            let n = format!("{n}{suffix}");
            model.frame_index(&n).ok_or_else(|| Error::Urdf {
                file: model.source.clone(),
                message: format!("the six-bar needs a frame named '{n}'"),
            })
        };
        let l = linkage.index.links;
        Ok(PinFrames {
            links: [l[0], l[2], l[3], l[1], l[4]],
            frames: [f("coupler_C")?, f("coupler_E")?, f("ankle")?],
        })
    }

    pub(super) fn read(&self, w: &World) -> Pose {
        let o = self.links.map(|i| w.link_pose(i).translation);
        let p = self.frames.map(|i| w.frame_position(i));
        Pose {
            a: o[0],
            b: o[1],
            g: o[2],
            d: o[3],
            c: p[0],
            e: p[1],
            h: o[4],
            k: p[2],
        }
    }
}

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

/// A strapped-in leg's share of the plant: the braces' last states, the load cells.
struct HumanPlant<'a> {
    human: &'a Human,
    braces: [BushingState; 2],
    /// Load cells as read (F_th, F_sh), N.
    cells: [f64; 2],
    /// True forces across the links, N.
    forces: [f64; 2],
    truth_nm: f64,
    /// The leg's hip and knee flexion, rad.
    leg: [f64; 2],
}

/// One linkage on the crank and the leg strapped into it.
struct SidePlant<'a> {
    linkage: &'a Linkage,
    /// How far the side's gait cycle lags the crank's, a fraction.
    phase: f64,
    pins: PinFrames,
    gaps: [f64; 2],
    human: Option<HumanPlant<'a>>,
}

/// What the engine shows of a side at a control instant, measured on its bodies.
struct Measured {
    pins: Pose,
    /// The thigh and knee link angles, rad.
    leg_angles: (f64, f64),
    /// Normative thigh and knee at the side's gait phase, rad.
    normative: (f64, f64),
    /// Transmission angles at C and H, rad.
    transmission: [f64; 2],
}

impl SidePlant<'_> {
    /// The side's gait fraction at crank coordinate `crank` (not wrapped).
    fn fraction(&self, crank: f64) -> f64 {
        crank / TAU - self.phase
    }

    fn measure(&self, setup: &Setup, world: &World, crank: f64) -> Measured {
        let pins = self.pins.read(world);
        Measured {
            leg_angles: Design::leg_angles(&pins),
            normative: setup.gait.at(self.fraction(crank)),
            transmission: [
                transmission_angle(pins.d, pins.c, pins.b),
                transmission_angle(pins.g, pins.h, pins.e),
            ],
            pins,
        }
    }

    /// The side's figures at an instant: the crank's, with its own link and leg errors.
    fn figures(&self, mut k: Instant, m: &Measured) -> Instant {
        let (thigh, knee) = m.leg_angles;
        let (t_ref, k_ref) = m.normative;
        k.link_err_rad = [thigh - t_ref, knee - k_ref];
        if let Some(h) = &self.human {
            k.brace_n = h.forces;
            k.human_err_rad = [h.leg[0] - t_ref, h.leg[1] - k_ref];
        }
        k
    }

    /// Reads the braces on the engine and the load cells (their noise from `noise`).
    fn sense(&mut self, world: &World, state: &JointState, q: f64, noise: &mut Gaussian) {
        let Some(h) = &mut self.human else {
            return;
        };
        h.braces = h.human.braces.each_ref().map(|b| b.bushing.state(world));
        // The setup checked that the linkage assembles over the turn; were the engine's
        // crank ever where it does not, the last directions would stand.
        if let Some(k) = self.linkage.kinematics(q) {
            h.forces = h.human.load_cell_forces(&h.braces, &k);
            h.truth_nm = h.human.torque_at_crank(&h.braces, &k);
        }
        let sd = h.human.noise_n;
        h.cells = h.forces.map(|f| noise.add(f, sd));
        h.leg = h.human.joints.map(|j| state.q[j]);
    }

    /// The leg's joint torques and its braces, for this physics step.
    fn actuate(&self, world: &mut World, state: &JointState, crank: usize, t_s: f64) {
        let Some(h) = &self.human else {
            return;
        };
        let human = h.human;
        let (q, qd) = (
            human.joints.map(|j| state.q[j]),
            human.joints.map(|j| state.qd[j]),
        );
        let tau = human.walker.torques(
            q,
            qd,
            self.fraction(state.q[crank]).rem_euclid(1.0),
            state.qd[crank] / TAU,
            human.section.effort_at(t_s),
        );
        for (j, t) in human.joints.iter().zip(tau) {
            world.apply_joint_effort(*j, t);
        }
        human.apply_braces(world);
    }

    /// What the recording shows of the leg.
    fn human_sample(&self, world: &World, t_s: f64) -> Option<HumanSample> {
        self.human.as_ref().map(|h| HumanSample {
            hip: world.link_pose(h.human.links[0]).translation,
            knee: world.link_pose(h.human.links[1]).translation,
            ankle_m: h.human.walker.leg.shank.length_m,
            shank_angle: world.link_pose(h.human.links[1]).angle,
            leg: h.leg,
            cells: h.cells,
            forces: h.forces,
            truth_nm: h.truth_nm,
            effort: h.human.section.effort_at(t_s),
            braces: h.braces.map(|b| b.points),
        })
    }
}

/// The run's figures: the one-leg trainer's, or the bilateral's.
enum Figures {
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
    figures: Figures,
    rec: Option<Rec>,
    /// Delivers the true human torque to the controller (its estimator is the truth).
    oracle: bool,
    rows: Option<Vec<TrainingRow>>,
}

impl SixbarPlant<'_> {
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
            Figures::One(acc) => {
                let k = self.sides[0].figures(crank, &measured[0]);
                acc.instant(k, measured[0].transmission);
            }
            Figures::Two(acc) => {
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
        Sensors {
            t_s: at.t_s,
            crank_rad: (q / step).round() * step,
            load_cells_n,
            true_human_torque_nm: truth,
        }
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
        let peak = self.setup.file.motor.peak_torque_nm;
        self.applied_nm = cmd.torque_nm.clamp(-peak, peak);
        let q = state.q[self.crank];
        let measured: Vec<Measured> = self
            .sides
            .iter()
            .map(|s| s.measure(self.setup, world, q))
            .collect();
        self.take(state, &measured, cmd);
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
        world.apply_joint_effort(self.crank, self.applied_nm);
        for side in &self.sides {
            side.actuate(world, state, self.crank, t_s);
        }
    }

    fn stepped(&mut self, world: &World, _state: &JointState, _step: u64, _t_s: f64) {
        for (n, side) in self.sides.iter_mut().enumerate() {
            for i in 0..2 {
                side.gaps[i] = world.loop_gap_m(side.linkage.index.loops[i]);
                match &mut self.figures {
                    Figures::One(acc) => acc.gap(side.gaps[i]),
                    Figures::Two(acc) => acc.gap(n, side.gaps[i]),
                }
            }
            if let Some(h) = &side.human {
                for b in &h.human.braces {
                    let stretch = b.bushing.state(world).stretch_length_m();
                    match &mut self.figures {
                        Figures::One(acc) => acc.stretch(stretch),
                        Figures::Two(acc) => acc.stretch(n, stretch),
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
            }),
        })
    }

    /// The plant's figures and recording.
    fn observers(&self, record: bool) -> (Figures, Option<(Rec, Trace)>) {
        let (skip, human, est) = (
            self.file.metrics.skip_cycles,
            self.human.is_some(),
            self.estimator.is_some(),
        );
        match self.left {
            None => (
                Figures::One(Box::new(Accumulator::new(skip, human, est))),
                record.then(|| {
                    let (r, t) = Recorder::declare(self);
                    (Rec::One(r), t)
                }),
            ),
            Some(_) => (
                Figures::Two(Box::new(BilateralAccumulator::new(skip, human, est))),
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
        let (rec, trace) = observed.map_or((None, None), |(r, t)| (Some(r), Some(t)));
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
        let (metrics, per_cycle) = match &plant.figures {
            Figures::One(acc) => (acc.finish(), acc.per_cycle()),
            Figures::Two(acc) => (acc.finish(), acc.per_cycle()),
        };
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
