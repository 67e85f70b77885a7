//! Dimensional synthesis of the six-bar to normative gait: choose the linkage so that the
//! thigh link GH follows the thigh's angle from vertical and the shank link HEK the knee
//! flexion, with the crank angle proportional to gait phase, under the device's constraints.
//!
//! Thirteen continuous parameters (pivots A and B in polar form about the hip, the four-bar's
//! three lengths, the coupler point E, the thigh and shank links, the ankle's offset on the
//! shank, the crank's phase) and three binary choices (crank direction, the branch of each
//! dyad): every one of the eight cases is searched from several seeded starts with bounded
//! CMA-ES ([`crate::optim`]) and the best feasible design wins.
//!
//! Constraints, checked at 360 crank angles (every degree) over the whole turn: both dyads assemble (the
//! crank turns fully); both transmission angles stay within their band, which also keeps each
//! dyad away from its singular (folded) position, so it cannot change branch; A lies within
//! the pivot radius of the hip. The thigh link is of adult thigh length and the ankle at adult
//! shank length (bounds). An infeasible design's cost grows with how far it is from feasible,
//! so that the search can find its way back.

use super::gait::Gait;
use super::geometry::Design;
use crate::error::{Error, Result};
use crate::optim::{minimize, Search};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// What the device must satisfy.
#[derive(Debug, Clone, Serialize)]
pub struct Constraints {
    /// Largest distance of the crank pivot A from the hip G (m); the paper's motor sits at the hip.
    pub max_crank_pivot_from_hip_m: f64,
    /// Largest distance of the rocker pivot B from the hip (m): the frame beside the leg.
    pub max_rocker_pivot_from_hip_m: f64,
    /// Transmission angles' band (rad).
    pub transmission_min_rad: f64,
    /// Upper end of the band (rad).
    pub transmission_max_rad: f64,
    /// The thigh link's length range (m): an adult thigh.
    pub thigh_m: (f64, f64),
    /// The ankle's distance from the knee (m): an adult shank.
    pub shank_m: f64,
    /// Longest crank, coupler or rocker (m).
    pub max_link_m: f64,
}

/// Winter's thigh length over stature: the thigh link is the subject's thigh.
pub const THIGH_OVER_HEIGHT: f64 = 0.245;

/// Winter's shank length over stature (knee to ankle): the ankle's distance from the knee.
pub const SHANK_OVER_HEIGHT: f64 = 0.246;

/// How far the thigh link may be from the subject's thigh, m: within it the device's knee is
/// the subject's.
pub const THIGH_TOLERANCE_M: f64 = 5e-4;

/// The stature of the default subject the device is built for, m.
pub const DEFAULT_HEIGHT_M: f64 = 1.75;

impl Default for Constraints {
    fn default() -> Self {
        Constraints::for_subject(DEFAULT_HEIGHT_M)
    }
}

impl Constraints {
    /// The constraints of a device built for a subject of stature `height_m`: the thigh link
    /// within [`THIGH_TOLERANCE_M`] of their thigh, the ankle their shank from the knee
    /// (Winter's proportions, as `src/human` scales a leg); the crank pivot within 0.25 m of
    /// the hip, the rocker pivot within 0.6 m, the transmission angles in 30–150 deg, no bar
    /// of the four-bar longer than 0.7 m.
    pub fn for_subject(height_m: f64) -> Constraints {
        Constraints {
            max_crank_pivot_from_hip_m: 0.25,
            max_rocker_pivot_from_hip_m: 0.6,
            transmission_min_rad: 30f64.to_radians(),
            transmission_max_rad: 150f64.to_radians(),
            thigh_m: (
                THIGH_OVER_HEIGHT * height_m - THIGH_TOLERANCE_M,
                THIGH_OVER_HEIGHT * height_m + THIGH_TOLERANCE_M,
            ),
            shank_m: SHANK_OVER_HEIGHT * height_m,
            max_link_m: 0.7,
        }
    }

    /// Checks the constraints can be met at all; errors name the option.
    pub fn check(&self) -> Result<()> {
        let err = |key: &str, what: String| Error::Scenario {
            file: "synth-sixbar".into(),
            message: format!("--{key}: {what}"),
        };
        let pos = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(err(key, format!("{v} must be a positive length in metres")))
            }
        };
        pos("max-crank-pivot-m", self.max_crank_pivot_from_hip_m)?;
        pos("max-rocker-pivot-m", self.max_rocker_pivot_from_hip_m)?;
        pos("subject-height-m", self.shank_m)?;
        let (lo, hi) = (
            self.transmission_min_rad.to_degrees(),
            self.transmission_max_rad.to_degrees(),
        );
        if !(lo > 0.0 && lo < 90.0 && hi > 90.0 && hi < 180.0) {
            return Err(err(
                "transmission-deg",
                format!("band [{lo}, {hi}] deg must hold 90 deg and lie inside (0, 180)"),
            ));
        }
        if !(self.thigh_m.0 > 0.0 && self.thigh_m.0 < self.thigh_m.1) {
            return Err(err(
                "subject-height-m",
                format!("range {:?} must be positive and increasing", self.thigh_m),
            ));
        }
        Ok(())
    }
}

/// Names of the thirteen parameters, in the search's order.
pub const PARAMETERS: [&str; 13] = [
    "crank_pivot_radius_m",
    "crank_pivot_angle_rad",
    "rocker_pivot_radius_m",
    "rocker_pivot_angle_rad",
    "crank_m",
    "coupler_m",
    "rocker_m",
    "e_along_dc_m",
    "e_across_dc_m",
    "thigh_m",
    "shank_he_m",
    "ankle_offset_rad",
    "crank_at_heel_strike_rad",
];

/// The search space: each parameter's name with its bounds under `c` (the report lists it).
pub fn search_space(c: &Constraints) -> Vec<(&'static str, f64, f64)> {
    let (lo, hi) = bounds(c);
    PARAMETERS
        .iter()
        .zip(lo)
        .zip(hi)
        .map(|((n, l), h)| (*n, l, h))
        .collect()
}

/// One case: the crank direction and the two assembly branches.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Case {
    /// +1 counter-clockwise, −1 clockwise.
    pub crank_direction: f64,
    /// Branch of C.
    pub branch_c: f64,
    /// Branch of H.
    pub branch_h: f64,
}

impl Case {
    /// All eight.
    pub fn all() -> Vec<Case> {
        let mut v = vec![];
        for d in [1.0, -1.0] {
            for c in [1.0, -1.0] {
                for h in [1.0, -1.0] {
                    v.push(Case {
                        crank_direction: d,
                        branch_c: c,
                        branch_h: h,
                    });
                }
            }
        }
        v
    }
    /// A short label, e.g. "ccw C+ H-".
    pub fn label(&self) -> String {
        let sgn = |x: f64| if x > 0.0 { '+' } else { '-' };
        format!(
            "{} C{} H{}",
            if self.crank_direction > 0.0 {
                "ccw"
            } else {
                "cw"
            },
            sgn(self.branch_c),
            sgn(self.branch_h)
        )
    }
}

fn bounds(c: &Constraints) -> (Vec<f64>, Vec<f64>) {
    let l = c.max_link_m;
    (
        vec![
            0.0,
            -PI,
            0.05,
            -PI,
            0.02,
            0.05,
            0.05,
            -l,
            -l,
            c.thigh_m.0,
            0.05,
            -PI,
            -PI,
        ],
        vec![
            c.max_crank_pivot_from_hip_m,
            PI,
            c.max_rocker_pivot_from_hip_m,
            PI,
            0.25f64.min(l),
            l,
            l,
            l,
            l,
            c.thigh_m.1,
            c.shank_m,
            PI,
            PI,
        ],
    )
}

/// The design a parameter vector and a case describe.
pub fn design(x: &[f64], case: Case, c: &Constraints) -> Design {
    let polar = |r: f64, a: f64| [r * a.cos(), r * a.sin()];
    Design {
        a: polar(x[0], x[1]),
        b: polar(x[2], x[3]),
        crank_m: x[4],
        coupler_m: x[5],
        rocker_m: x[6],
        e_in_coupler: [x[7], x[8]],
        thigh_m: x[9],
        shank_he_m: x[10],
        shank_hk_m: c.shank_m,
        ankle_offset_rad: x[11],
        crank_at_heel_strike_rad: x[12],
        crank_direction: case.crank_direction,
        branch_c: case.branch_c,
        branch_h: case.branch_h,
    }
}

/// How a design does: its errors against the gait and its constraint margins.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Thigh angle RMS error over the stride (deg).
    pub thigh_rms_err_deg: f64,
    /// Thigh angle largest error (deg).
    pub thigh_max_err_deg: f64,
    /// Knee flexion RMS error (deg).
    pub knee_rms_err_deg: f64,
    /// Knee flexion largest error (deg).
    pub knee_max_err_deg: f64,
    /// Smallest and largest transmission angle at C over the turn (deg).
    pub transmission_c_deg: (f64, f64),
    /// The same at H (deg).
    pub transmission_h_deg: (f64, f64),
    /// Crank angles (of 360) at which a dyad does not assemble.
    pub unassembled: usize,
    /// Degrees by which the worst transmission angle leaves its band (0 when inside).
    pub transmission_violation_deg: f64,
    /// Whether every constraint holds.
    pub feasible: bool,
}

/// Samples of the whole turn the constraints are checked at.
pub const TURN_SAMPLES: usize = 360;

/// Evaluates a design against the gait and the constraints.
pub fn evaluate(d: &Design, gait: &Gait, c: &Constraints) -> Evaluation {
    let mut unassembled = 0;
    let (mut tc, mut th) = ((f64::INFINITY, 0.0f64), (f64::INFINITY, 0.0f64));
    for i in 0..TURN_SAMPLES {
        match d.pose(std::f64::consts::TAU * i as f64 / TURN_SAMPLES as f64) {
            None => unassembled += 1,
            Some(p) => {
                let [mc, mh] = Design::transmission(&p);
                tc = (tc.0.min(mc), tc.1.max(mc));
                th = (th.0.min(mh), th.1.max(mh));
            }
        }
    }
    let (mut st, mut sk, mut mt, mut mk, mut n) = (0.0, 0.0, 0.0f64, 0.0f64, 0usize);
    let mut gait_unassembled = 0usize;
    for i in 0..gait.phase.len() {
        // A design is feasible only where every pose it is judged at exists (the gait's
        // samples are not among the turn's); the cost's path to feasibility counts the turn's.
        let pose = d.pose(d.crank_angle(gait.phase[i]));
        gait_unassembled += usize::from(pose.is_none());
        if let Some(p) = pose {
            let (t, k) = Design::leg_angles(&p);
            let (et, ek) = (
                (t - gait.thigh[i]).to_degrees(),
                (k - gait.knee[i]).to_degrees(),
            );
            st += et * et;
            sk += ek * ek;
            mt = mt.max(et.abs());
            mk = mk.max(ek.abs());
            n += 1;
        }
    }
    let (lo, hi) = (c.transmission_min_rad, c.transmission_max_rad);
    let viol = [lo - tc.0, tc.1 - hi, lo - th.0, th.1 - hi]
        .into_iter()
        .fold(0.0f64, |m, v| m.max(v))
        .to_degrees();
    let deg = |x: (f64, f64)| (x.0.to_degrees(), x.1.to_degrees());
    let nn = n.max(1) as f64;
    Evaluation {
        thigh_rms_err_deg: if n > 0 {
            (st / nn).sqrt()
        } else {
            f64::INFINITY
        },
        thigh_max_err_deg: if n > 0 { mt } else { f64::INFINITY },
        knee_rms_err_deg: if n > 0 {
            (sk / nn).sqrt()
        } else {
            f64::INFINITY
        },
        knee_max_err_deg: if n > 0 { mk } else { f64::INFINITY },
        transmission_c_deg: deg(tc),
        transmission_h_deg: deg(th),
        unassembled,
        transmission_violation_deg: if unassembled == 0 {
            viol
        } else {
            f64::INFINITY
        },
        feasible: unassembled == 0
            && gait_unassembled == 0
            && viol <= 0.0
            && d.a[0].hypot(d.a[1]) <= c.max_crank_pivot_from_hip_m + 1e-9,
    }
}

/// The targets: RMS error over the stride (deg) of the thigh and the knee, and their maxima.
pub const TARGETS_DEG: [f64; 4] = [3.5, 4.0, 7.0, 7.0];

/// Weight of a target's excess in the cost: a design over a target ranks behind one within
/// all of them unless it is far better elsewhere.
const TARGET_PENALTY: f64 = 10.0;

/// How far a design is over its targets: the sum of each excess over its target.
fn excess(e: &Evaluation) -> f64 {
    [
        e.thigh_rms_err_deg,
        e.knee_rms_err_deg,
        e.thigh_max_err_deg,
        e.knee_max_err_deg,
    ]
    .iter()
    .zip(TARGETS_DEG)
    .map(|(v, t)| (v - t).max(0.0) / t)
    .sum()
}

/// Weight of the maxima's errors in the cost, against the RMS errors' 1.
const MAX_ERROR_WEIGHT: f64 = 0.25;

/// The cost of a design whose transmission angles leave their band, before its violation
/// (deg) and its fit: beyond every feasible design's.
const OUT_OF_BAND_COST: f64 = 100.0;

/// The cost of a design that does not assemble over the whole turn, before the share of crank
/// angles where it does not: beyond every design that does.
const UNASSEMBLED_COST: f64 = 1e3;

/// The search's cost: the errors against their targets (RMS 3.5° thigh and 4° knee, maxima
/// 7°), each target's excess weighted ten times, when feasible; beyond every feasible cost,
/// and falling towards feasibility, otherwise.
pub fn cost(e: &Evaluation) -> f64 {
    if e.unassembled > 0 {
        return UNASSEMBLED_COST * (1.0 + e.unassembled as f64 / TURN_SAMPLES as f64);
    }
    let [thigh_rms, knee_rms, thigh_max, knee_max] = TARGETS_DEG;
    let fit = e.thigh_rms_err_deg / thigh_rms
        + e.knee_rms_err_deg / knee_rms
        + MAX_ERROR_WEIGHT * (e.thigh_max_err_deg / thigh_max + e.knee_max_err_deg / knee_max)
        + TARGET_PENALTY * excess(e);
    if e.transmission_violation_deg > 0.0 {
        OUT_OF_BAND_COST + e.transmission_violation_deg + fit
    } else {
        fit
    }
}

/// How hard to search.
#[derive(Debug, Clone, Serialize)]
pub struct Effort {
    /// Seed of every start and every search.
    pub seed: u64,
    /// Starts per case.
    pub restarts: usize,
    /// Generations per start.
    pub generations: u64,
}

/// The best of one case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// Which case.
    pub case: Case,
    /// Its best design.
    pub design: Design,
    /// The design's evaluation.
    pub evaluation: Evaluation,
    /// Its cost.
    pub cost: f64,
    /// Cost of each start's best, in start order.
    pub start_costs: Vec<f64>,
    /// Cost evaluations over all starts.
    pub evaluations: u64,
}

/// The synthesis: the best of every case, and which won.
#[derive(Debug, Clone, Serialize)]
pub struct Synthesis {
    /// Every case's best, in [`Case::all`]'s order.
    pub cases: Vec<CaseResult>,
    /// Index of the winner in `cases`.
    pub winner: usize,
}

/// CMA-ES's initial step, as a fraction of each parameter's range.
const STEP_FRACTION: f64 = 0.3;

/// CMA-ES's population of start r: the starts of a case take these in turn (smaller ones
/// converge faster, larger ones search wider).
const POPULATIONS: [usize; 3] = [16, 24, 32];

fn start_seed(seed: u64, case: usize, start: usize) -> u64 {
    // splitmix64 of the three, so that neighbouring seeds share nothing.
    let mut z = seed ^ (case as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ ((start as u64) << 32);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Searches every case from `effort.restarts` seeded starts each (in parallel; the result
/// does not depend on the thread count). `progress` hears of each finished start.
pub fn synthesise(
    gait: &Gait,
    c: &Constraints,
    effort: &Effort,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Synthesis> {
    c.check()?;
    if effort.restarts == 0 || effort.generations == 0 {
        return Err(Error::Scenario {
            file: "synth-sixbar".into(),
            message: "--restarts and --generations must be at least 1".into(),
        });
    }
    let (lower, upper) = bounds(c);
    let cases = Case::all();
    let jobs: Vec<(usize, usize)> = (0..cases.len())
        .flat_map(|k| (0..effort.restarts).map(move |r| (k, r)))
        .collect();
    let runs: Vec<std::result::Result<(usize, crate::optim::Minimum), String>> = jobs
        .par_iter()
        .map(|&(k, r)| {
            let seed = start_seed(effort.seed, k, r);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let start: Vec<f64> = lower
                .iter()
                .zip(&upper)
                .map(|(lo, hi)| rng.random_range(*lo..*hi))
                .collect();
            let search = Search {
                lower: lower.clone(),
                upper: upper.clone(),
                start,
                step_fraction: STEP_FRACTION,
                population: Some(POPULATIONS[r % POPULATIONS.len()]),
                max_generations: effort.generations,
                seed,
            };
            let case = cases[k];
            let m = minimize(|x| cost(&evaluate(&design(x, case, c), gait, c)), &search)?;
            progress(&format!(
                "{} start {}/{}: cost {:.3}",
                case.label(),
                r + 1,
                effort.restarts,
                m.cost
            ));
            Ok((k, m))
        })
        .collect();
    let mut results: Vec<Option<CaseResult>> = vec![None; cases.len()];
    for run in runs {
        let (k, m) = run.map_err(Error::Simulation)?;
        let slot = &mut results[k];
        let evaluations = slot.as_ref().map_or(0, |s| s.evaluations) + m.evaluations;
        let mut start_costs = slot.as_ref().map_or(vec![], |s| s.start_costs.clone());
        start_costs.push(m.cost);
        if slot.as_ref().is_none_or(|s| m.cost < s.cost) {
            let d = design(&m.x, cases[k], c);
            *slot = Some(CaseResult {
                case: cases[k],
                evaluation: evaluate(&d, gait, c),
                design: d,
                cost: m.cost,
                start_costs,
                evaluations,
            });
        } else if let Some(s) = slot {
            s.start_costs = start_costs;
            s.evaluations = evaluations;
        }
    }
    let not_run = || Error::Simulation("a case of the synthesis did not run".into());
    let cases: Vec<CaseResult> = results
        .into_iter()
        .map(|r| r.ok_or_else(not_run))
        .collect::<Result<_>>()?;
    let winner = (0..cases.len())
        .min_by(|&i, &j| cases[i].cost.total_cmp(&cases[j].cost))
        .ok_or_else(not_run)?;
    Ok(Synthesis { cases, winner })
}

/// How far a design is inside each constraint (positive: met with room to spare).
pub fn margins(r: &CaseResult, c: &Constraints) -> serde_json::Value {
    let e = &r.evaluation;
    let (lo, hi) = (
        c.transmission_min_rad.to_degrees(),
        c.transmission_max_rad.to_degrees(),
    );
    serde_json::json!({
        "crank_pivot_from_hip_m": c.max_crank_pivot_from_hip_m - r.design.a[0].hypot(r.design.a[1]),
        "rocker_pivot_from_hip_m": c.max_rocker_pivot_from_hip_m - r.design.b[0].hypot(r.design.b[1]),
        "transmission_c_low_deg": e.transmission_c_deg.0 - lo,
        "transmission_c_high_deg": hi - e.transmission_c_deg.1,
        "transmission_h_low_deg": e.transmission_h_deg.0 - lo,
        "transmission_h_high_deg": hi - e.transmission_h_deg.1,
        "thigh_rms_err_deg": TARGETS_DEG[0] - e.thigh_rms_err_deg,
        "knee_rms_err_deg": TARGETS_DEG[1] - e.knee_rms_err_deg,
        "thigh_max_err_deg": TARGETS_DEG[2] - e.thigh_max_err_deg,
        "knee_max_err_deg": TARGETS_DEG[3] - e.knee_max_err_deg,
        "unassembled_crank_angles": e.unassembled,
    })
}
