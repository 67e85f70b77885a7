//! The bilateral trainer's run metrics: the crank's (its speed, the motor's torque T_rob for
//! both legs, the human torque at the crank and its estimate) and each side's (loop gaps,
//! link and leg angles against normative gait in that side's phase, transmission angles,
//! brace forces, the side's own human torque at the crank, brace stretch), each side's key the
//! one-leg trainer's with the side before its unit (`peak_abs_f_sh_right_n`,
//! `max_loop_gap_left_mm`); and how far the left side's cycle lags the right's, measured on
//! the engine.
//!
//! The crank and each side are accumulated as the one-leg trainer's run is
//! ([`super::metrics::Accumulator`]: over whole crank turns after `metrics.skip_cycles`, a
//! figure with no whole turn absent); `per_cycle` gives T_rob (and the model's) per cycle and
//! F_sh and F_th per side per cycle, for `compare`'s rank-sum tests.
//!
//! The phase: the first harmonic of each side's thigh-link angle over whole turns of the
//! crank, c = Σ θ e^(−i 2π s) (s the crank's turns); a left side that moves as the right a
//! fraction p later has c_L = e^(−i 2π p) c_R, so p = (arg c_R − arg c_L) / 2π
//! (`left_phase_pct`); the same of the human legs' hip flexion (`human_left_phase_pct`).

use super::metrics::{Accumulator, Instant};
use crate::cosim::tracking::WholeCycles;
use crate::metrics::Metrics;
use std::f64::consts::TAU;

/// The sides' names in the metric keys, right then left.
pub const SIDES: [&str; 2] = ["right", "left"];

/// The one-leg trainer's keys the crank's accumulator gives (but the loop gap, which is the
/// sides').
const CRANK_KEYS: [&str; 7] = [
    "crank_speed_mean_rad_s",
    "crank_speed_ripple_pct",
    "peak_abs_t_rob_nm",
    "peak_abs_motor_torque_nm",
    "cycles_evaluated",
    "human_torque_rms_nm",
    "estimator_rms_err_nm",
];

/// The one-leg trainer's keys each side's accumulator gives, reported per side.
const SIDE_KEYS: [&str; 15] = [
    "max_loop_gap_mm",
    "thigh_rms_err_deg",
    "thigh_max_err_deg",
    "knee_rms_err_deg",
    "knee_max_err_deg",
    "min_transmission_angle_deg",
    "max_transmission_angle_deg",
    "peak_abs_f_sh_n",
    "peak_abs_f_th_n",
    "median_abs_f_sh_n",
    "median_abs_f_th_n",
    "human_torque_rms_nm",
    "human_thigh_rms_err_deg",
    "human_knee_rms_err_deg",
    "max_brace_stretch_mm",
];

/// A key of a side: the side's name before the unit (the key's last word).
pub fn sided(key: &str, side: &str) -> String {
    match key.rsplit_once('_') {
        Some((stem, unit)) => format!("{stem}_{side}_{unit}"),
        None => format!("{key}_{side}"),
    }
}

/// One control instant's figures on the bilateral trainer.
#[derive(Clone, Copy, Debug, Default)]
pub struct BilateralInstant {
    /// The crank's: its angle, speed, T_rob, the model's torque, the human torque at the crank
    /// (both legs') and its estimate.
    pub crank: Instant,
    /// Each side's (right, left): its link errors, braces, its own human torque at the crank
    /// (`human_nm[0]`) and its leg's errors, in its own gait phase.
    pub sides: [Instant; 2],
    /// Each side's transmission angles, rad.
    pub transmission_rad: [[f64; 2]; 2],
    /// Each side's thigh-link angle and its human hip flexion, rad (for the phase).
    pub thigh_rad: [f64; 2],
    /// The human legs' hip flexion (right, left), rad.
    pub hip_rad: [f64; 2],
}

/// First-harmonic sums Σ x cos(2π s), Σ x sin(2π s) of the thighs (right, left) and the hips.
#[derive(Clone, Copy, Debug, Default)]
struct Harmonics {
    sums: [[f64; 2]; 4],
    n: u64,
}

impl Harmonics {
    fn take(&mut self, s: [f64; 5]) {
        let (sin, cos) = s[0].sin_cos();
        for (sum, x) in self.sums.iter_mut().zip(&s[1..]) {
            sum[0] += x * cos;
            sum[1] += x * sin;
        }
        self.n += 1;
    }

    /// The lag of series `left` behind `right` (indices in the sums), % of the cycle.
    fn lag_pct(&self, right: usize, left: usize) -> Option<f64> {
        let arg = |i: usize| (-self.sums[i][1]).atan2(self.sums[i][0]);
        (self.n > 0).then(|| 100.0 * ((arg(right) - arg(left)) / TAU).rem_euclid(1.0))
    }
}

/// The bilateral run's figures as it goes.
pub struct BilateralAccumulator {
    human: bool,
    crank: Accumulator,
    sides: [Accumulator; 2],
    phase_cycles: WholeCycles<[f64; 5]>,
    phase: Harmonics,
}

impl BilateralAccumulator {
    /// The figures of a run with `skip_cycles` turns left out, with a leg strapped into each
    /// side or not, with an estimator or not.
    pub fn new(skip_cycles: f64, human: bool, estimator: bool) -> Self {
        BilateralAccumulator {
            human,
            crank: Accumulator::new(skip_cycles, human, estimator),
            sides: std::array::from_fn(|_| Accumulator::new(skip_cycles, human, false)),
            phase_cycles: WholeCycles::new(skip_cycles),
            phase: Harmonics::default(),
        }
    }

    /// A control instant.
    pub fn instant(&mut self, k: BilateralInstant) {
        self.crank.instant(k.crank, [f64::NAN; 2]);
        for (i, side) in self.sides.iter_mut().enumerate() {
            side.instant(k.sides[i], k.transmission_rad[i]);
        }
        let q = k.crank.crank_rad;
        let sample = [
            q,
            k.thigh_rad[0],
            k.thigh_rad[1],
            k.hip_rad[0],
            k.hip_rad[1],
        ];
        let phase = &mut self.phase;
        self.phase_cycles.push(q / TAU, sample, |s| phase.take(s));
    }

    /// A physics step's loop gap on `side` (0 right, 1 left), m.
    pub fn gap(&mut self, side: usize, gap_m: f64) {
        self.sides[side].gap(gap_m);
    }

    /// A physics step's brace stretch on `side`, m.
    pub fn stretch(&mut self, side: usize, stretch_m: f64) {
        self.sides[side].stretch(stretch_m);
    }

    /// One value per whole gait cycle after the skip: the crank's peak |T_rob| and |model
    /// torque|, with legs strapped in each side's peak |F_sh| and |F_th|.
    pub fn per_cycle(&self) -> Vec<(String, Vec<f64>)> {
        let mut out: Vec<(String, Vec<f64>)> = self
            .crank
            .per_cycle()
            .into_iter()
            .filter(|(k, _)| k.starts_with("peak_abs_t_"))
            .collect();
        for (side, acc) in SIDES.iter().zip(&self.sides) {
            out.extend(
                acc.per_cycle()
                    .into_iter()
                    .filter(|(k, _)| k.starts_with("peak_abs_f_"))
                    .map(|(k, v)| (sided(&k, side), v)),
            );
        }
        out
    }

    /// The metrics (see the module docs).
    pub fn finish(&self) -> Metrics {
        let crank = self.crank.finish();
        let sides = self.sides.each_ref().map(Accumulator::finish);
        let mut m = Metrics::default();
        let gaps = sides.each_ref().map(|s| s.get("max_loop_gap_mm"));
        m.maybe(
            "max_loop_gap_mm",
            gaps[0].zip(gaps[1]).map(|(r, l)| r.max(l)),
        );
        let value = |metrics: &Metrics, key: &str| {
            metrics
                .0
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.clone())
        };
        for (side, s) in SIDES.iter().zip(&sides) {
            if let Some(v) = value(s, "max_loop_gap_mm") {
                m.0.push((sided("max_loop_gap_mm", side), v));
            }
        }
        for key in CRANK_KEYS {
            if let Some(v) = value(&crank, key) {
                m.0.push((key.to_string(), v));
            }
        }
        m.maybe("left_phase_pct", self.phase.lag_pct(0, 1));
        if self.human {
            m.maybe("human_left_phase_pct", self.phase.lag_pct(2, 3));
        }
        for key in &SIDE_KEYS[1..] {
            for (side, s) in SIDES.iter().zip(&sides) {
                if let Some(v) = value(s, key) {
                    m.0.push((sided(key, side), v));
                }
            }
        }
        m
    }
}

/// The keys a bilateral run reports, in order (with legs strapped in, and with an estimator).
pub fn metric_names(human: bool, estimator: bool) -> Vec<String> {
    BilateralAccumulator::new(1.0, human, estimator)
        .finish()
        .0
        .into_iter()
        .map(|(k, _)| k)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_side_goes_before_the_unit() {
        assert_eq!(sided("peak_abs_f_sh_n", "right"), "peak_abs_f_sh_right_n");
        assert_eq!(sided("max_loop_gap_mm", "left"), "max_loop_gap_left_mm");
    }

    #[test]
    fn a_copy_half_a_turn_later_lags_by_half_a_cycle() {
        let mut a = BilateralAccumulator::new(1.0, true, true);
        let thigh = |s: f64| 0.4 * (TAU * s).sin() + 0.1 * (2.0 * TAU * s).cos();
        for i in 0..=400 {
            let s = i as f64 / 100.0;
            let crank = Instant {
                crank_rad: TAU * s,
                speed_radps: 3.0,
                ..Instant::default()
            };
            a.instant(BilateralInstant {
                crank,
                sides: [crank; 2],
                transmission_rad: [[1.0, 2.0]; 2],
                thigh_rad: [thigh(s), thigh(s - 0.5)],
                hip_rad: [thigh(s), thigh(s - 0.3)],
            });
        }
        let m = a.finish();
        assert!((m.get("left_phase_pct").unwrap() - 50.0).abs() < 1e-9);
        assert!((m.get("human_left_phase_pct").unwrap() - 30.0).abs() < 1e-9);
        assert_eq!(m.get("cycles_evaluated"), Some(3.0));
        assert_eq!(
            metric_names(true, true),
            m.0.iter().map(|(k, _)| k.clone()).collect::<Vec<_>>()
        );
        let per = a.per_cycle();
        let keys: Vec<&str> = per.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(
            keys,
            [
                "peak_abs_t_rob_nm",
                "peak_abs_t_model_nm",
                "peak_abs_f_sh_right_n",
                "peak_abs_f_th_right_n",
                "peak_abs_f_sh_left_n",
                "peak_abs_f_th_left_n"
            ]
        );
    }
}
