//! What a stretch test measures: per pass, the resistance against angle the rig read
//! ([`super::controller`]'s readings, never the patient model's torques), its peak, and the
//! catch; the patient model's reflex onsets, marked as the model's; the motor's tracking.
//!
//! - `catch_angle_deg`: the joint angle where the fastest pass's resistance first exceeds the
//!   slowest pass's at the same angle by `metrics.catch_threshold_nm` (linear between the
//!   readings on either side); absent when it never does.
//! - `resistance_rise_v3_over_v1`: the fastest pass's peak resistance over the slowest's;
//!   absent when the slowest pass's peak is below [`RISE_FLOOR_NM`] (nothing resists).
//! - `peak_resistance_nm.<pass>`: each pass's largest resistance.
//! - `model_reflex_onset_<pass>_s` and `_deg`: when, from the pass's start, and at which angle
//!   the patient model's reflex drive first turned on in that pass (the model's state, not a
//!   measurement); absent when it did not.
//! - `peak_motor_torque_nm` and the motor's tracking errors (`cosim::tracking`, channel
//!   `joint`).
//!
//! A reading belongs to a pass when its time, less the filter's delay, lies within the pass.

use super::controller::Measured;
use super::Setup;
use crate::cosim::tracking::{Channel, TrackingErrors};
use crate::metrics::Metrics;

/// Below this peak the slowest pass has nothing to compare with, N·m: a bare limb reads a few
/// hundredths of a N·m in the ramps of its passes, from the engine's substeps (see
/// [`super::controller`]), and nothing at speed.
pub const RISE_FLOOR_NM: f64 = 0.05;

/// One reading of a pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The filtered angle, rad.
    pub angle_rad: f64,
    /// The filtered rate, rad/s.
    pub rate_radps: f64,
    /// The resistance against the stretch, N·m.
    pub resistance_nm: f64,
}

/// One pass: its readings and the model's reflex onset.
#[derive(Clone, Debug, PartialEq)]
pub struct Pass {
    /// `v1`, `v2`, …
    pub name: String,
    /// Its cruise speed, rad/s.
    pub speed_radps: f64,
    /// Its span, s.
    pub span_s: (f64, f64),
    /// The readings, in time order.
    pub points: Vec<Reading>,
    /// The model's reflex onset: time from the pass's start (s) and angle (rad).
    pub model_onset: Option<(f64, f64)>,
}

impl Pass {
    /// The largest resistance, N·m.
    pub fn peak_nm(&self) -> Option<f64> {
        self.points.iter().map(|p| p.resistance_nm).reduce(f64::max)
    }

    /// The readings as (angle, rad; resistance, N·m).
    pub fn curve(&self) -> Vec<(f64, f64)> {
        self.points
            .iter()
            .map(|p| (p.angle_rad, p.resistance_nm))
            .collect()
    }
}

/// Metrics gathered while the run goes.
pub(super) struct Accumulator {
    tracking: TrackingErrors,
    passes: Vec<Pass>,
    delay_s: f64,
    direction: f64,
    from_rad: f64,
    threshold_nm: f64,
    peak_motor_nm: f64,
}

impl Accumulator {
    pub(super) fn new(setup: &Setup) -> Self {
        let p = &setup.protocol;
        let passes = p
            .names()
            .into_iter()
            .enumerate()
            .map(|(i, name)| {
                let span_s = p.pass(i).map_or((0.0, 0.0), |s| (s.start_s, s.end_s()));
                Pass {
                    name,
                    speed_radps: p.speeds_radps[i],
                    span_s,
                    points: Vec::new(),
                    model_onset: None,
                }
            })
            .collect();
        Self {
            tracking: TrackingErrors::new(
                vec![Channel::angle_deg("joint")],
                setup.file.metrics.steady_state_from_s,
            ),
            passes,
            delay_s: setup.reading_delay_s(),
            direction: p.direction,
            from_rad: p.pass(0).map_or(0.0, |s| s.from_rad),
            threshold_nm: setup.file.metrics.catch_threshold_nm,
            peak_motor_nm: 0.0,
        }
    }

    /// The pass a time lies in.
    fn pass_of(&self, t_s: f64) -> Option<usize> {
        self.passes
            .iter()
            .position(|p| t_s >= p.span_s.0 && t_s <= p.span_s.1)
    }

    /// A reading of the rig's; the pass it belongs to, if any.
    pub(super) fn measured(&mut self, m: &Measured) -> Option<usize> {
        let i = self.pass_of(m.t_s - self.delay_s)?;
        self.passes[i].points.push(Reading {
            angle_rad: m.angle_rad,
            rate_radps: m.rate_radps,
            resistance_nm: m.resistance_nm,
        });
        Some(i)
    }

    /// The torque the motor delivered over a step.
    pub(super) fn motor(&mut self, delivered_nm: f64) {
        self.peak_motor_nm = self.peak_motor_nm.max(delivered_nm.abs());
    }

    /// The patient model's reflex drive at a physics step at `t_s`, the joint at `angle_rad`.
    pub(super) fn model_reflex(&mut self, t_s: f64, angle_rad: f64, active: bool) {
        if !active {
            return;
        }
        if let Some(i) = self.pass_of(t_s) {
            let p = &mut self.passes[i];
            p.model_onset.get_or_insert((t_s - p.span_s.0, angle_rad));
        }
    }

    /// The tracking error after a physics step at `t_s`: the profile `desired` (angle, rate)
    /// against the joint's `q`, `qd`.
    pub(super) fn physics_step(&mut self, t_s: f64, desired: (f64, f64, f64), q: f64, qd: f64) {
        self.tracking.push(t_s, &[desired.0 - q], &[desired.1 - qd]);
    }

    /// The passes so far.
    pub(super) fn passes(&self) -> &[Pass] {
        &self.passes
    }

    /// The catch angle, rad.
    pub(super) fn catch_rad(&self) -> Option<f64> {
        let (slow, fast) = (self.passes.first()?, self.passes.last()?);
        catch_angle(
            &slow.curve(),
            &fast.curve(),
            self.direction,
            self.from_rad,
            self.threshold_nm,
        )
    }

    pub(super) fn finish(&self) -> Metrics {
        let mut m = Metrics::default();
        m.maybe("catch_angle_deg", self.catch_rad().map(f64::to_degrees));
        let peaks: Vec<Option<f64>> = self.passes.iter().map(Pass::peak_nm).collect();
        let rise = match (peaks.first(), peaks.last()) {
            (Some(Some(slow)), Some(Some(fast))) if *slow >= RISE_FLOOR_NM => Some(fast / slow),
            _ => None,
        };
        m.maybe("resistance_rise_v3_over_v1", rise);
        let names: Vec<&str> = self.passes.iter().map(|p| p.name.as_str()).collect();
        match peaks.iter().copied().collect::<Option<Vec<f64>>>() {
            Some(v) => m.by_name(
                "peak_resistance_nm",
                names.iter().map(|n| n.to_string()).zip(v).collect(),
            ),
            None => m.absent_by_name("peak_resistance_nm", &names),
        }
        for p in &self.passes {
            m.maybe(
                &format!("model_reflex_onset_{}_s", p.name),
                p.model_onset.map(|o| o.0),
            );
        }
        for p in &self.passes {
            m.maybe(
                &format!("model_reflex_onset_{}_deg", p.name),
                p.model_onset.map(|o| o.1.to_degrees()),
            );
        }
        m.number("peak_motor_torque_nm", self.peak_motor_nm);
        self.tracking.write(&mut m);
        m
    }
}

/// The angle (rad) where `fast`'s resistance first exceeds `slow`'s at the same angle by
/// `threshold_nm`, linear between the readings on either side; both curves are
/// `(angle rad, resistance N·m)` in time order, passes from `from_rad` in `direction` (±1).
/// Only angles `slow` covers count.
pub fn catch_angle(
    slow: &[(f64, f64)],
    fast: &[(f64, f64)],
    direction: f64,
    from_rad: f64,
    threshold_nm: f64,
) -> Option<f64> {
    // The slow pass by its stretch from the start, sorted, for interpolation.
    let mut s: Vec<(f64, f64)> = slow
        .iter()
        .map(|&(a, r)| (direction * (a - from_rad), r))
        .collect();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (lo, hi) = (s.first()?.0, s.last()?.0);
    let at = |x: f64| -> f64 {
        if s.len() < 2 {
            return s[0].1;
        }
        let k = s.partition_point(|p| p.0 < x).clamp(1, s.len() - 1);
        let (a, b) = (s[k - 1], s[k]);
        if b.0 - a.0 <= 0.0 {
            return b.1;
        }
        a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
    };
    let mut prev: Option<(f64, f64)> = None;
    for &(angle, r) in fast {
        let x = direction * (angle - from_rad);
        if x < lo || x > hi {
            continue;
        }
        let excess = r - at(x);
        if excess >= threshold_nm {
            return Some(match prev {
                Some((a0, e0)) if excess > e0 => {
                    a0 + (angle - a0) * (threshold_nm - e0) / (excess - e0)
                }
                _ => angle,
            });
        }
        prev = Some((angle, excess));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_catch_is_where_the_fast_pass_first_exceeds_the_slow_one_by_the_threshold() {
        // A pass lowering the angle from 2 rad; the slow one flat at 1 N·m, the fast one
        // rising by 1 N·m per rad of stretch: 1 N·m above the slow one at 1 rad of stretch.
        let slow: Vec<(f64, f64)> = (0..=200).map(|k| (2.0 - k as f64 * 0.01, 1.0)).collect();
        let fast: Vec<(f64, f64)> = (0..=20)
            .map(|k| {
                let x = k as f64 * 0.1 + 0.05;
                (2.0 - x, 1.0 + x)
            })
            .collect();
        let c = catch_angle(&slow, &fast, -1.0, 2.0, 1.0).unwrap();
        assert!((c - 1.0).abs() < 1e-12, "{c}");
        assert_eq!(catch_angle(&slow, &fast, -1.0, 2.0, 5.0), None);
        assert_eq!(catch_angle(&[], &fast, -1.0, 2.0, 1.0), None);
    }
}
