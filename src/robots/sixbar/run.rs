//! The six-bar on the shared co-simulation loop: the plant (the crank motor a saturating
//! torque source at A, the crank encoder) and the run's metrics, all measured on the engine:
//! link angles from the bodies' poses, loop gaps from the closing pins, transmission angles
//! from the pins' positions, crank speed from the engine's joint rate.

use super::controller::{Command, Controller, Sensors};
use super::geometry::{angle_from_vertical, P2};
use super::recording::{Recorder, Sample};
use super::setup::Setup;
use crate::cosim::{self, ControlInstant, Flow, JointState, Plant};
use crate::error::Result;
use crate::linkage::transmission_angle;
use crate::metrics::Metrics;
use crate::physics::World;
use crate::robots::RunOutput;
use crate::trace::{Trace, TraceSink};
use std::f64::consts::TAU;

/// The engine's pins at an instant (m).
#[derive(Clone, Copy, Debug, Default)]
pub struct Pins {
    /// A, B, G (fixed), D, C (coupler's), E (coupler's), H, K.
    pub a: P2,
    /// Rocker pivot.
    pub b: P2,
    /// Hip.
    pub g: P2,
    /// Crank pin.
    pub d: P2,
    /// Coupler–rocker pin (on the coupler).
    pub c: P2,
    /// Coupler–shank pin (on the coupler).
    pub e: P2,
    /// Knee.
    pub h: P2,
    /// Ankle.
    pub k: P2,
}

/// Where the pins are in the model: link origins (A, B, G, D, H) and frames (C, E, K).
pub(super) struct PinFrames {
    links: [usize; 5],
    frames: [usize; 3],
}

impl PinFrames {
    pub(super) fn new(setup: &Setup) -> PinFrames {
        let m = &setup.model;
        let f = |n: &str| m.frame_index(n).expect("checked by Linkage::from_model");
        let l = setup.linkage.index.links;
        PinFrames {
            links: [l[0], l[2], l[3], l[1], l[4]],
            frames: [f("coupler_C"), f("coupler_E"), f("ankle")],
        }
    }
    pub(super) fn read(&self, w: &World) -> Pins {
        let o = self.links.map(|i| w.link_pose(i).translation);
        let p = self.frames.map(|i| w.frame_position(i));
        Pins {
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

/// The thigh's angle from vertical and the knee's flexion, rad, from the pins.
pub fn leg_angles(p: &Pins) -> (f64, f64) {
    let t = angle_from_vertical(p.g, p.h);
    let s = angle_from_vertical(p.h, p.k);
    (
        t,
        (t - s + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI,
    )
}

/// One control instant's figures, kept for the steady-state window.
#[derive(Clone, Copy, Debug)]
struct Kept {
    crank: f64,
    speed: f64,
    torque: f64,
    t_rob: f64,
    thigh_err: f64,
    knee_err: f64,
}

/// The run's figures as it goes.
pub(super) struct Accumulator {
    kept: Vec<Kept>,
    pub(super) max_gap_m: f64,
    peak_torque: f64,
    transmission: (f64, f64),
    skip_cycles: f64,
}

impl Accumulator {
    pub(super) fn new(skip_cycles: f64) -> Self {
        Accumulator {
            kept: vec![],
            max_gap_m: 0.0,
            peak_torque: 0.0,
            transmission: (f64::INFINITY, 0.0),
            skip_cycles,
        }
    }

    /// One value per whole gait cycle after `skip_cycles` (a crank turn from a multiple of
    /// 2π): each cycle's peak |applied crank torque| and peak |T_rob|.
    pub(super) fn per_cycle(&self) -> Vec<(String, Vec<f64>)> {
        let last = self.kept.last().map_or(0.0, |k| k.crank);
        let (first, end) = (self.skip_cycles.ceil() as i64, (last / TAU).floor() as i64);
        let peak = |f: &dyn Fn(&Kept) -> f64| -> Vec<f64> {
            (first..end)
                .map(|c| {
                    self.kept
                        .iter()
                        .filter(|k| (k.crank / TAU).floor() as i64 == c)
                        .map(|k| f(k).abs())
                        .fold(0.0, f64::max)
                })
                .collect()
        };
        vec![
            ("peak_abs_crank_torque_nm".into(), peak(&|k| k.torque)),
            ("peak_abs_t_rob_nm".into(), peak(&|k| k.t_rob)),
        ]
    }

    /// The metrics: steady-state figures over whole crank turns after `skip_cycles`.
    pub(super) fn finish(&self) -> Metrics {
        let last = self.kept.last().map_or(0.0, |k| k.crank);
        let (from, to) = (TAU * self.skip_cycles, TAU * (last / TAU).floor());
        let w: Vec<&Kept> = self
            .kept
            .iter()
            .filter(|k| k.crank >= from && k.crank < to)
            .collect();
        let n = w.len() as f64;
        let nan = f64::NAN;
        let rms = |f: &dyn Fn(&Kept) -> f64| {
            if w.is_empty() {
                nan
            } else {
                (w.iter().map(|k| f(k).powi(2)).sum::<f64>() / n).sqrt()
            }
        };
        let max = |f: &dyn Fn(&Kept) -> f64| {
            if w.is_empty() {
                nan
            } else {
                w.iter().map(|k| f(k).abs()).fold(0.0, f64::max)
            }
        };
        let mean = if w.is_empty() {
            nan
        } else {
            w.iter().map(|k| k.speed).sum::<f64>() / n
        };
        let (lo, hi) = w
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), k| {
                (a.min(k.speed), b.max(k.speed))
            });
        let mut m = Metrics::default();
        m.number("max_loop_gap_mm", 1e3 * self.max_gap_m);
        m.number("crank_speed_mean_rad_s", mean);
        m.number(
            "crank_speed_ripple_pct",
            if w.is_empty() {
                nan
            } else {
                100.0 * (hi - lo) / mean.abs()
            },
        );
        m.number("peak_abs_crank_torque_nm", self.peak_torque);
        m.number("thigh_rms_err_deg", rms(&|k| k.thigh_err).to_degrees());
        m.number("thigh_max_err_deg", max(&|k| k.thigh_err).to_degrees());
        m.number("knee_rms_err_deg", rms(&|k| k.knee_err).to_degrees());
        m.number("knee_max_err_deg", max(&|k| k.knee_err).to_degrees());
        m.number(
            "min_transmission_angle_deg",
            self.transmission.0.to_degrees(),
        );
        m.number(
            "max_transmission_angle_deg",
            self.transmission.1.to_degrees(),
        );
        m.number("cycles_evaluated", ((to - from) / TAU).max(0.0));
        m
    }
}

/// The keys a run reports, in order.
pub fn metric_names() -> Vec<String> {
    Accumulator::new(1.0)
        .finish()
        .0
        .into_iter()
        .map(|(k, _)| k)
        .collect()
}

struct SixbarPlant<'a> {
    setup: &'a Setup,
    pins: PinFrames,
    crank: usize,
    counts: f64,
    applied_nm: f64,
    acc: Accumulator,
    rec: Option<Recorder>,
    next_sample: f64,
    gaps: [f64; 2],
}

impl Plant for SixbarPlant<'_> {
    type Sensors = Sensors;
    type Command = Command;

    fn sense(&mut self, _world: &World, state: &JointState, at: ControlInstant) -> Sensors {
        let step = TAU / self.counts;
        Sensors {
            t_s: at.t_s,
            crank_rad: (state.q[self.crank] / step).round() * step,
        }
    }

    fn commanded(
        &mut self,
        world: &World,
        state: &JointState,
        at: ControlInstant,
        _sensors: &Sensors,
        cmd: &Command,
        trace: Option<&mut Trace>,
    ) -> Result<Flow> {
        let peak = self.setup.file.motor.peak_torque_nm;
        self.applied_nm = cmd.torque_nm.clamp(-peak, peak);
        let p = self.pins.read(world);
        let (thigh, knee) = leg_angles(&p);
        let q = state.q[self.crank];
        let (t_ref, k_ref) = self.setup.gait.at(q / TAU);
        let mu = [
            transmission_angle(p.d, p.c, p.b),
            transmission_angle(p.g, p.h, p.e),
        ];
        let acc = &mut self.acc;
        acc.peak_torque = acc.peak_torque.max(self.applied_nm.abs());
        for m in mu {
            acc.transmission = (acc.transmission.0.min(m), acc.transmission.1.max(m));
        }
        acc.kept.push(Kept {
            crank: q,
            speed: state.qd[self.crank],
            torque: self.applied_nm,
            t_rob: cmd.feedforward_nm,
            thigh_err: thigh - t_ref,
            knee_err: knee - k_ref,
        });
        if let (Some(rec), Some(t)) = (&self.rec, trace) {
            if at.t_s + 1e-9 >= self.next_sample {
                self.next_sample += self.setup.file.metrics.sample_period_s;
                rec.sample(
                    t,
                    self.setup,
                    &Sample {
                        t: at.t_s,
                        step: at.step as i64,
                        pins: p,
                        crank: q,
                        speed: state.qd[self.crank],
                        thigh,
                        knee,
                        normative: (t_ref, k_ref),
                        cmd,
                        applied_nm: self.applied_nm,
                        gaps_m: self.gaps,
                        transmission: mu,
                    },
                );
            }
        }
        Ok(Flow::Continue)
    }

    fn actuate(
        &mut self,
        world: &mut World,
        _state: &JointState,
        _cmd: &Command,
        _step: u64,
        _t_s: f64,
    ) {
        world.apply_joint_effort(self.crank, self.applied_nm);
    }

    fn stepped(&mut self, world: &World, _state: &JointState, _step: u64, _t_s: f64) {
        for i in 0..2 {
            self.gaps[i] = world.loop_gap_m(self.setup.linkage.index.loops[i]);
            self.acc.max_gap_m = self.acc.max_gap_m.max(self.gaps[i]);
        }
    }
}

impl Setup {
    /// Runs the scenario; keeps the trace when asked or when a sink takes it.
    pub fn run(&self, keep_trace: bool, sink: Option<&mut dyn TraceSink>) -> Result<RunOutput> {
        let mut world = World::new(&self.model, &self.file.physics.settings())?;
        let (q0, qd0) = self.initial_state();
        world.set_state(&q0, &qd0)?;
        let crank = self.linkage.index.joints[0];
        let keep = keep_trace || sink.is_some();
        let (rec, trace) = if keep {
            let (r, t) = Recorder::declare(self);
            (Some(r), Some(t))
        } else {
            (None, None)
        };
        let mut plant = SixbarPlant {
            setup: self,
            pins: PinFrames::new(self),
            crank,
            counts: self.file.sensors.encoder_counts_per_turn,
            applied_nm: 0.0,
            acc: Accumulator::new(self.file.metrics.skip_cycles),
            rec,
            next_sample: 0.0,
            gaps: [
                world.loop_gap_m(self.linkage.index.loops[0]),
                world.loop_gap_m(self.linkage.index.loops[1]),
            ],
        };
        let mut controller = Controller::new(
            &self.file.controller,
            self.linkage.clone(),
            q0[crank],
            qd0[crank],
            self.file.sensors.speed_filter_s,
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
        let f = &self.file;
        let metrics = plant.acc.finish();
        Ok(RunOutput {
            per_cycle: plant.acc.per_cycle(),
            ..RunOutput::from_outcome(
                &f.scenario,
                "sixbar",
                outcome,
                world.steps(),
                metrics,
                &f.reference,
            )
        })
    }
}
