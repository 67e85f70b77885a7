//! Tracking-error metrics and the classification of a run, for any robot.
//!
//! A robot pushes the error of each tracked quantity (desired − actual, SI units) and of its rate
//! after every physics step; [`TrackingErrors`] keeps, per channel, the largest error over the
//! whole run and over the steady-state window (from `metrics.steady_state_from_s`), the RMS
//! over the window, the largest rate error in the window, and the sign changes of the error in
//! the window (with a small dead band against numerical noise). [`TrackingErrors::write`] turns
//! them into metrics named `ss_max_abs_err_<channel>_<unit>`, `rms_err_…`, `max_abs_err_…` and
//! `ss_max_abs_rate_err_<channel>_<unit>_s`; [`TrackingErrors::classify`] tells a run that
//! settles (`stable`) from one that oscillates by itself (`oscillating`: more sign changes per
//! period of the reference than a tracking error of a periodic path makes) and one that does not
//! get there (`not_reaching`: steady-state error above a tolerance).

use crate::error::Result;
use crate::metrics::Metrics;
use crate::scenario::Scenario;

/// One tracked quantity and the unit its metrics are reported in.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Name in the metric keys.
    pub name: String,
    /// SI value × `scale` = reported value (rad → deg: 180/π; m → mm: 1000).
    pub scale: f64,
    /// Unit in the metric keys (`deg`, `mm`, `rad`).
    pub unit: &'static str,
    /// Dead band of the sign changes, in the reported unit.
    pub dead_band: f64,
}

impl Channel {
    /// An angle reported in degrees (dead band 1e-3 deg).
    pub fn angle_deg(name: &str) -> Self {
        Self {
            name: name.into(),
            scale: 180.0 / std::f64::consts::PI,
            unit: "deg",
            dead_band: 1e-3,
        }
    }

    /// A length reported in millimetres (dead band 1e-3 mm).
    pub fn length_mm(name: &str) -> Self {
        Self {
            name: name.into(),
            scale: 1000.0,
            unit: "mm",
            dead_band: 1e-3,
        }
    }

    /// An angle reported in radians (dead band 1e-5 rad).
    pub fn angle_rad(name: &str) -> Self {
        Self {
            name: name.into(),
            scale: 1.0,
            unit: "rad",
            dead_band: 1e-5,
        }
    }
}

/// The classification thresholds (`[metrics]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Classification {
    /// A steady-state error above this (in the channels' reported unit) does not reach.
    pub reach_tolerance: f64,
    /// More sign changes than this per period of the reference oscillate.
    pub oscillation_crossings_per_period: f64,
}

#[derive(Clone, Debug, Default)]
struct Stats {
    sign: i8,
    crossings: u64,
    max_ss: f64,
    max_ss_rate: f64,
    max_all: f64,
    sum_sq: f64,
}

/// The tracking errors of a run, accumulated step by step.
#[derive(Clone, Debug)]
pub struct TrackingErrors {
    channels: Vec<Channel>,
    stats: Vec<Stats>,
    ss_from_s: f64,
    n_ss: u64,
    last_t_s: f64,
}

impl TrackingErrors {
    /// Errors of `channels`, with the steady-state window from `ss_from_s`.
    pub fn new(channels: Vec<Channel>, ss_from_s: f64) -> Self {
        let stats = vec![Stats::default(); channels.len()];
        Self {
            channels,
            stats,
            ss_from_s,
            n_ss: 0,
            last_t_s: 0.0,
        }
    }

    /// The channels.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// Adds the errors at time `t_s`: one per channel, and one rate error per channel (SI).
    pub fn push(&mut self, t_s: f64, errors: &[f64], rate_errors: &[f64]) {
        self.last_t_s = t_s;
        let in_window = t_s >= self.ss_from_s - 1e-12;
        for ((c, s), (&e, &r)) in self
            .channels
            .iter()
            .zip(self.stats.iter_mut())
            .zip(errors.iter().zip(rate_errors))
        {
            let d = e * c.scale;
            let a = d.abs();
            s.max_all = s.max_all.max(a);
            if in_window {
                let sign = if d > c.dead_band {
                    1
                } else if d < -c.dead_band {
                    -1
                } else {
                    0
                };
                if sign != 0 {
                    if s.sign != 0 && sign != s.sign {
                        s.crossings += 1;
                    }
                    s.sign = sign;
                }
                s.max_ss = s.max_ss.max(a);
                s.max_ss_rate = s.max_ss_rate.max((r * c.scale).abs());
                s.sum_sq += a * a;
            }
        }
        if in_window {
            self.n_ss += 1;
        }
    }

    /// Largest |error| in the window of channel `i`, in its unit.
    pub fn max_steady_state(&self, i: usize) -> f64 {
        self.stats[i].max_ss
    }

    /// RMS error in the window of channel `i`, in its unit.
    pub fn rms(&self, i: usize) -> f64 {
        (self.stats[i].sum_sq / self.n_ss.max(1) as f64).sqrt()
    }

    /// Largest |error| over the whole run of channel `i`, in its unit.
    pub fn max_overall(&self, i: usize) -> f64 {
        self.stats[i].max_all
    }

    /// The largest steady-state error of any channel.
    pub fn worst_steady_state(&self) -> f64 {
        self.stats.iter().map(|s| s.max_ss).fold(0.0, f64::max)
    }

    /// Sign changes per period `period_s` of the reference, of the channel that changes sign
    /// most, over the part of the window the run covered.
    pub fn crossings_per_period(&self, period_s: f64) -> f64 {
        let periods = ((self.last_t_s - self.ss_from_s) / period_s).max(1e-9);
        self.stats.iter().map(|s| s.crossings).max().unwrap_or(0) as f64 / periods
    }

    /// Writes `ss_max_abs_err_*`, `rms_err_*`, `max_abs_err_*` and `ss_max_abs_rate_err_*` of
    /// every channel.
    pub fn write(&self, m: &mut Metrics) {
        let key = |what: &str, c: &Channel| format!("{what}_{}_{}", c.name, c.unit);
        for (i, c) in self.channels.iter().enumerate() {
            m.number(&key("ss_max_abs_err", c), self.max_steady_state(i));
        }
        for (i, c) in self.channels.iter().enumerate() {
            m.number(&key("rms_err", c), self.rms(i));
        }
        for (i, c) in self.channels.iter().enumerate() {
            m.number(&key("max_abs_err", c), self.max_overall(i));
        }
        for (i, c) in self.channels.iter().enumerate() {
            m.number(
                &format!("{}_s", key("ss_max_abs_rate_err", c)),
                self.stats[i].max_ss_rate,
            );
        }
    }

    /// `stable`, `oscillating` or `not_reaching` (see the module docs), with the reference's
    /// period `period_s`.
    pub fn classify(&self, period_s: f64, thresholds: &Classification) -> &'static str {
        if self.crossings_per_period(period_s) > thresholds.oscillation_crossings_per_period {
            "oscillating"
        } else if self.worst_steady_state() > thresholds.reach_tolerance {
            "not_reaching"
        } else {
            "stable"
        }
    }

    /// Writes `error_crossings_per_period`, `classification` and `steady_state_from_s`.
    pub fn write_classification(
        &self,
        m: &mut Metrics,
        period_s: f64,
        thresholds: &Classification,
    ) {
        m.number(
            "error_crossings_per_period",
            self.crossings_per_period(period_s),
        );
        m.text("classification", self.classify(period_s, thresholds));
        m.number("steady_state_from_s", self.ss_from_s);
    }
}

/// Checks that the steady-state window `ss_from_s` (scenario key `key`) starts at or after 0
/// and before the run's end `duration_s`: a window after the end would report a perfect 0.
pub fn check_window(scenario: &Scenario, key: &str, ss_from_s: f64, duration_s: f64) -> Result<()> {
    if !(ss_from_s.is_finite() && ss_from_s >= 0.0 && ss_from_s < duration_s) {
        return Err(scenario.error_at(
            key,
            format!(
                "{key} = {ss_from_s} s must lie in [0, scenario.duration_s = {duration_s} s): the steady-state window would be empty"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_error_crosses_twice_per_period_and_its_rms_is_amplitude_over_root_two() {
        let mut t = TrackingErrors::new(vec![Channel::angle_deg("a")], 1.0);
        let dt = 1e-3;
        let amp = 0.01f64; // rad
        for k in 0..=4000 {
            let time = k as f64 * dt;
            let e = amp * (2.0 * std::f64::consts::PI * time).sin();
            t.push(time, &[e], &[0.0]);
        }
        let per = t.crossings_per_period(1.0);
        assert!((per - 2.0).abs() < 0.4, "{per}");
        let rms = t.rms(0);
        let expect = amp.to_degrees() / 2f64.sqrt();
        assert!((rms - expect).abs() < 1e-3 * expect, "{rms} vs {expect}");
        assert!((t.max_steady_state(0) - amp.to_degrees()).abs() < 1e-6);
        let c = Classification {
            reach_tolerance: 2.0,
            oscillation_crossings_per_period: 8.0,
        };
        assert_eq!(t.classify(1.0, &c), "stable");
        let tight = Classification {
            reach_tolerance: 0.1,
            ..c
        };
        assert_eq!(t.classify(1.0, &tight), "not_reaching");
    }
}
