//! The shared patient layer ([`crate::human::patient`]) in the leg(s) strapped into the
//! six-bar, and what a run measures of it.
//!
//! The walker ([`crate::human::leg::Walker`]) asks for its hip and knee torques: Appendix A's
//! natural resistive torques plus, scaled by its effort, the voluntary torque that carries the
//! leg along its reference. With a `[patient]` the voluntary part goes through the patient
//! layer, which delivers it late (reaction delay), not always (participation), limited by
//! weakness and fatigue, and adds what the body does whether the person means it or not (the
//! stretch reflex, rigidity, passive tissue). The leg's joints are the hip and the knee
//! (anatomical flexion positive: the leg's own coordinates); the leg has no ankle (the foot is
//! lumped into the shank on the footplate), so `[patient.ankle]` is an error naming the key.
//!
//! # Which leg
//! `[patient] side` says which leg the impairments are in. On the one-leg trainer the leg in it
//! is the impaired one, whatever the side. On the bilateral trainer `both` (the default) puts
//! the patient into both legs, each with its own state (its own fatigue; the same participation
//! episodes, drawn from the one seed); `right` or `left` into that leg alone, the other a
//! healthy walker (hemiparesis: one side weak and spastic).
//!
//! # What is measured ([`Figures`])
//! At every control instant of the whole gait cycles after `metrics.skip_cycles`: the
//! stiffness controller's assistance a, the crank torque, the impaired joints' mean residual
//! capacity RC (the fatigue model's; 1 without fatigue) and the voluntary torque asked but not
//! delivered. From them, over the cycles: the assistance's mean and its rise (last quarter of
//! the cycles less the first), the crank torque's RMS in the first and last quarter and its
//! rise, and the Pearson correlation over cycles between each cycle's mean assistance and its
//! mean lost capacity 1 − RC (absent where either does not vary).

use super::config::SixbarFile;
use crate::error::Result;
use crate::human::anthropometry::Sex;
use crate::human::leg::{resistive_torques, Walker};
use crate::human::patient::config::Side;
use crate::human::patient::{JointInput, LimbJoint, PatientModel, PatientState, Subject};
use crate::metrics::Metrics;
use crate::scenario::Scenario;
use std::collections::BTreeMap;
use std::f64::consts::TAU;

/// The leg's joints as the patient layer knows them, in the leg's order (hip, knee).
pub const JOINTS: [LimbJoint; 2] = [LimbJoint::Hip, LimbJoint::Knee];

/// The robot's name in the patient layer's errors.
const ROBOT: &str = "six-bar's leg";

/// The patient of `[patient]` for the leg on `side` (`None`: the one-leg trainer's leg), or
/// `None` where the section asks nothing of that leg.
pub fn resolve(
    scenario: &Scenario,
    file: &SixbarFile,
    side: Option<Side>,
) -> Result<Option<PatientModel>> {
    let p = &file.patient;
    let Some(subject) = &file.subject else {
        let none = PatientModel::resolve(scenario, p, ROBOT, &JOINTS, default_subject())?;
        return match none {
            None => Ok(None),
            Some(_) => Err(scenario.error_at(
                "patient",
                "[patient] needs a [subject] strapped in (the six-bar alone has no leg to impair)",
            )),
        };
    };
    let resistive = file.human.as_ref().map_or(1.0, |h| h.resistive_scale);
    for (key, joint) in [("hip", &p.hip), ("knee", &p.knee)] {
        if joint.as_ref().is_some_and(|j| j.passive) && resistive > 0.0 {
            return Err(scenario.error_at(
                &format!("patient.{key}.passive"),
                format!(
                    "patient.{key}.passive = true and the walker's Appendix A torques both model the {key}'s passive tissue: set human.resistive_scale = 0, or leave the patient's passive moments out"
                ),
            ));
        }
    }
    let subject = Subject {
        mass_kg: subject.mass_kg,
        height_m: subject.height_m,
        sex: subject.sex,
    };
    let model = PatientModel::resolve(scenario, p, ROBOT, &JOINTS, subject)?;
    let this_leg = match (side, p.side) {
        (None, _) | (_, Side::Both) => true,
        (Some(leg), side) => leg == side,
    };
    Ok(model.filter(|_| this_leg))
}

/// The subject a section without `[subject]` is checked with (only to say it needs one).
fn default_subject() -> Subject {
    Subject {
        mass_kg: 75.0,
        height_m: 1.75,
        sex: Sex::Male,
    }
}

/// A leg's patient in a run: the model and its state.
pub struct Body<'a> {
    model: &'a PatientModel,
    state: PatientState,
    dt_s: f64,
    /// The voluntary torque the walker asked at the last step (hip, knee), N·m.
    pub asked_nm: [f64; 2],
    /// Whether a step has been taken (before the first, the body is at rest: full capacity).
    stepped: bool,
}

impl<'a> Body<'a> {
    /// The patient at rest at the leg's joint angles `q` (rad), for steps of `dt_s`, its draws
    /// on `seed`'s streams.
    pub fn new(model: &'a PatientModel, seed: u64, q: [f64; 2], dt_s: f64) -> Body<'a> {
        Body {
            model,
            state: model.start(seed, &q, dt_s),
            dt_s,
            asked_nm: [0.0; 2],
            stepped: false,
        }
    }

    /// The leg's joint torques for one physics step at `t_s`: what the walker asks (`asked`,
    /// its torques at the leg's state `q`, `qd`), its voluntary part through the patient layer.
    pub fn torques(
        &mut self,
        walker: &Walker,
        t_s: f64,
        (q, qd): ([f64; 2], [f64; 2]),
        asked: [f64; 2],
    ) -> [f64; 2] {
        let passive = resistive_torques(&walker.resistive, q, qd);
        self.asked_nm = std::array::from_fn(|j| asked[j] - passive[j]);
        let inputs: [JointInput; 2] = std::array::from_fn(|j| JointInput {
            angle_rad: q[j],
            rate_radps: qd[j],
            voluntary_nm: self.asked_nm[j],
        });
        self.model.step(&mut self.state, t_s, self.dt_s, &inputs);
        self.stepped = true;
        std::array::from_fn(|j| passive[j] + self.state.out[j].total_nm())
    }

    /// The mean residual capacity of the leg's joints (1 without fatigue).
    pub fn capacity(&self) -> f64 {
        if !self.stepped {
            return 1.0;
        }
        let out = &self.state.out;
        out.iter().map(|o| o.residual_capacity).sum::<f64>() / out.len() as f64
    }

    /// The voluntary torque asked and not delivered at the last step, hip and knee together
    /// (the Euclidean norm), N·m.
    pub fn deficit_nm(&self) -> f64 {
        if !self.stepped {
            return 0.0;
        }
        let d = |j: usize| self.asked_nm[j] - self.state.out[j].voluntary_nm;
        d(0).hypot(d(1))
    }

    /// The largest reflex torque at the last step, N·m.
    pub fn reflex_nm(&self) -> f64 {
        self.state
            .out
            .iter()
            .map(|o| o.reflex_nm.abs())
            .fold(0.0, f64::max)
    }
}

/// One control instant of a run with a patient.
#[derive(Clone, Copy, Debug, Default)]
pub struct Instant {
    /// The crank's joint coordinate, rad.
    pub crank_rad: f64,
    /// The stiffness controller's assistance a (1 in speed mode).
    pub assistance: f64,
    /// The motor's applied torque, N·m.
    pub torque_nm: f64,
    /// The impaired legs' mean residual capacity.
    pub capacity: f64,
    /// The voluntary torque asked and not delivered, N·m.
    pub deficit_nm: f64,
    /// The largest reflex torque, N·m.
    pub reflex_nm: f64,
}

impl Instant {
    /// The impaired legs' `bodies` together at crank coordinate `crank_rad`, with the
    /// assistance `assistance` and the crank torque `torque_nm`: their mean capacity, their
    /// deficits' norm, the largest reflex.
    pub fn of(bodies: &[&Body], crank_rad: f64, assistance: f64, torque_nm: f64) -> Instant {
        let n = bodies.len().max(1) as f64;
        Instant {
            crank_rad,
            assistance,
            torque_nm,
            capacity: bodies.iter().map(|b| b.capacity()).sum::<f64>() / n,
            deficit_nm: bodies
                .iter()
                .map(|b| b.deficit_nm().powi(2))
                .sum::<f64>()
                .sqrt(),
            reflex_nm: bodies.iter().map(|b| b.reflex_nm()).fold(0.0, f64::max),
        }
    }
}

/// One cycle's sums.
#[derive(Clone, Copy, Debug, Default)]
struct Cycle {
    n: u64,
    assistance: f64,
    torque_sq: f64,
    lost: f64,
    deficit_sq: f64,
}

/// What a run measures of its patient (see the module docs).
#[derive(Clone, Debug)]
pub struct Figures {
    first_cycle: i64,
    cycles: BTreeMap<i64, Cycle>,
    last_crank_rad: f64,
    min_capacity: f64,
    peak_reflex_nm: f64,
}

/// The metrics a run with a patient adds, in order.
pub const METRICS: [&str; 10] = [
    "assistance_mean",
    "assistance_rise",
    "t_rob_rms_first_nm",
    "t_rob_rms_last_nm",
    "t_rob_rms_rise_pct",
    "residual_capacity_min",
    "lost_capacity_end",
    "voluntary_deficit_rms_nm",
    "peak_reflex_nm",
    "assistance_lost_capacity_r",
];

impl Figures {
    /// The figures of a run whose steady state starts after `skip_cycles` gait cycles.
    pub fn new(skip_cycles: f64) -> Figures {
        Figures {
            first_cycle: skip_cycles.ceil() as i64,
            cycles: BTreeMap::new(),
            last_crank_rad: 0.0,
            min_capacity: 1.0,
            peak_reflex_nm: 0.0,
        }
    }

    /// A control instant.
    pub fn instant(&mut self, k: Instant) {
        self.last_crank_rad = k.crank_rad;
        self.min_capacity = self.min_capacity.min(k.capacity);
        self.peak_reflex_nm = self.peak_reflex_nm.max(k.reflex_nm);
        let cycle = (k.crank_rad / TAU).floor() as i64;
        if cycle < self.first_cycle {
            return;
        }
        let c = self.cycles.entry(cycle).or_default();
        c.n += 1;
        c.assistance += k.assistance;
        c.torque_sq += k.torque_nm * k.torque_nm;
        c.lost += 1.0 - k.capacity;
        c.deficit_sq += k.deficit_nm * k.deficit_nm;
    }

    /// The whole cycles (the one under way left out).
    fn whole(&self) -> Vec<Cycle> {
        let under_way = (self.last_crank_rad / TAU).floor() as i64;
        self.cycles
            .range(..under_way)
            .map(|(_, c)| *c)
            .filter(|c| c.n > 0)
            .collect()
    }

    /// The metrics ([`METRICS`]); a figure with no whole cycle to measure is absent.
    pub fn finish(&self) -> Metrics {
        let cycles = self.whole();
        let mut m = Metrics::default();
        let n = cycles.len();
        let quarter = (n / 4).max(1);
        let mean = |f: &dyn Fn(&Cycle) -> f64, part: &[Cycle]| -> Option<f64> {
            let count: u64 = part.iter().map(|c| c.n).sum();
            (count > 0).then(|| part.iter().map(f).sum::<f64>() / count as f64)
        };
        let (first, last) = if n == 0 {
            (&cycles[..], &cycles[..])
        } else {
            (&cycles[..quarter], &cycles[n - quarter..])
        };
        let a = |c: &Cycle| c.assistance;
        let t = |c: &Cycle| c.torque_sq;
        m.maybe("assistance_mean", mean(&a, &cycles));
        m.maybe(
            "assistance_rise",
            mean(&a, last).zip(mean(&a, first)).map(|(l, f)| l - f),
        );
        let (t0, t1) = (
            mean(&t, first).map(f64::sqrt),
            mean(&t, last).map(f64::sqrt),
        );
        m.maybe("t_rob_rms_first_nm", t0);
        m.maybe("t_rob_rms_last_nm", t1);
        m.maybe(
            "t_rob_rms_rise_pct",
            t1.zip(t0)
                .filter(|(_, f)| *f > 0.0)
                .map(|(l, f)| 100.0 * (l - f) / f),
        );
        m.number("residual_capacity_min", self.min_capacity);
        m.maybe("lost_capacity_end", mean(&|c: &Cycle| c.lost, last));
        m.maybe(
            "voluntary_deficit_rms_nm",
            mean(&|c: &Cycle| c.deficit_sq, &cycles).map(f64::sqrt),
        );
        m.number("peak_reflex_nm", self.peak_reflex_nm);
        let per = |f: &dyn Fn(&Cycle) -> f64| -> Vec<f64> {
            cycles.iter().map(|c| f(c) / c.n as f64).collect()
        };
        m.maybe(
            "assistance_lost_capacity_r",
            pearson(&per(&a), &per(&|c: &Cycle| c.lost)),
        );
        m
    }
}

/// Pearson's correlation of `x` and `y`; `None` for fewer than 3 pairs or where either does
/// not vary.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len().min(y.len());
    if n < 3 {
        return None;
    }
    let (mx, my) = (
        x[..n].iter().sum::<f64>() / n as f64,
        y[..n].iter().sum::<f64>() / n as f64,
    );
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x[..n].iter().zip(&y[..n]) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx).powi(2);
        syy += (b - my).powi(2);
    }
    let tiny = 1e-24 * n as f64;
    (sxx > tiny && syy > tiny).then(|| sxy / (sxx * syy).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pearson_is_one_for_a_line_and_absent_for_a_constant() {
        let x = [1.0, 2.0, 3.0, 4.0];
        let y = [3.0, 5.0, 7.0, 9.0];
        assert!((pearson(&x, &y).unwrap() - 1.0).abs() < 1e-12);
        let down: Vec<f64> = y.iter().map(|v| -v).collect();
        assert!((pearson(&x, &down).unwrap() + 1.0).abs() < 1e-12);
        assert_eq!(pearson(&x, &[2.0; 4]), None);
        assert_eq!(pearson(&x[..2], &y[..2]), None);
    }

    #[test]
    fn figures_follow_whole_cycles_and_correlate_assistance_with_lost_capacity() {
        let mut f = Figures::new(1.0);
        // Six turns: capacity falls by 0.05 a turn, assistance rises with it, the torque too.
        for i in 100..=600 {
            let crank = TAU * (i as f64 + 0.5) / 100.0;
            let turn = (crank / TAU).floor();
            f.instant(Instant {
                crank_rad: crank,
                assistance: 0.2 + 0.1 * turn,
                torque_nm: 1.0 + turn,
                capacity: 1.0 - 0.05 * turn,
                deficit_nm: 0.0,
                reflex_nm: 0.5,
            });
        }
        let m = f.finish();
        // Turns 1..=5 are whole (turn 6 is under way at its first instant).
        assert!((m.get("assistance_lost_capacity_r").unwrap() - 1.0).abs() < 1e-9);
        assert!((m.get("assistance_mean").unwrap() - 0.5).abs() < 1e-12);
        assert!((m.get("assistance_rise").unwrap() - 0.4).abs() < 1e-12);
        assert!((m.get("t_rob_rms_first_nm").unwrap() - 2.0).abs() < 1e-12);
        assert!((m.get("t_rob_rms_last_nm").unwrap() - 6.0).abs() < 1e-12);
        assert!((m.get("t_rob_rms_rise_pct").unwrap() - 200.0).abs() < 1e-9);
        assert!((m.get("lost_capacity_end").unwrap() - 0.25).abs() < 1e-12);
        assert!((m.get("residual_capacity_min").unwrap() - 0.7).abs() < 1e-12);
        let keys: Vec<&str> = m.0.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, METRICS);
        // Shorter than the skip and a turn: nothing steady to measure.
        let mut short = Figures::new(1.0);
        short.instant(Instant {
            crank_rad: 1.0,
            capacity: 1.0,
            ..Instant::default()
        });
        let m = short.finish();
        assert!(m.is_absent("assistance_mean") && m.is_absent("assistance_lost_capacity_r"));
    }
}
