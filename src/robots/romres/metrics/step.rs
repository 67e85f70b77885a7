//! Section 5.1's step test of the pulley controller, judged: stable, oscillating or not
//! reaching.

use crate::metrics::Metrics;
use crate::robots::romres::config::StepSection;

/// Section 5.1's judgement of a step response: does pulley 1 reach its new reference and
/// settle there, keep oscillating, or stop short of it?
///
/// After `settle_s` the error is watched to the end of the run. The pulley oscillates when its
/// error keeps changing sign (more than `oscillation_crossings_per_s`; a sign within
/// [`SIGN_DEAD_BAND`] of the tolerance counts as none), or when it keeps moving back and forth
/// over the last [`FINAL_WINDOW_S`] by more than the reach tolerance (its path there less its
/// net displacement: a chatter that need not straddle the target, where a slow creep towards
/// the target moves one way and does not count). Otherwise it has reached the target when its
/// mean error over that last stretch is within the tolerance, and has not reached it when not
/// (or when the run stopped before that stretch: nothing reached).
pub(crate) struct StepJudge {
    target_rad: f64,
    at_s: f64,
    settle_s: f64,
    tolerance: f64,
    crossings_per_s: f64,
    /// How far past the target the pulley went (0: never past it), from the step on.
    overshoot: Option<f64>,
    crossings: u64,
    sign: i8,
    window_s: f64,
    /// Over the final window: Σ|error| and how many.
    final_sum: f64,
    final_n: u64,
    /// Over the final window: the first position, the last, and the path between.
    final_first: Option<f64>,
    final_last: f64,
    final_path: f64,
    end_s: f64,
}

/// The last stretch of a step run over which reaching and motion are judged, s.
pub const FINAL_WINDOW_S: f64 = 0.5;

/// An error within this fraction of the reach tolerance has no sign, for the counting of the
/// sign changes of a step response.
pub const SIGN_DEAD_BAND: f64 = 0.1;

impl StepJudge {
    pub(crate) fn new(target_rad: f64, step: &StepSection, end_s: f64) -> Self {
        Self {
            target_rad,
            at_s: step.at_s,
            settle_s: step.settle_s,
            tolerance: step.reach_tolerance_rad,
            crossings_per_s: step.oscillation_crossings_per_s,
            overshoot: None,
            crossings: 0,
            sign: 0,
            window_s: 0.0,
            final_sum: 0.0,
            final_n: 0,
            final_first: None,
            final_last: 0.0,
            final_path: 0.0,
            end_s,
        }
    }

    /// Pulley 1 at time `t` (`step_sign`: the step's direction).
    pub(crate) fn step(&mut self, t: f64, psi: f64, dt: f64, step_sign: f64) {
        if t < self.at_s {
            return;
        }
        let e = psi - self.target_rad;
        self.overshoot = Some(self.overshoot.unwrap_or(0.0).max(step_sign * e));
        if t < self.at_s + self.settle_s {
            return;
        }
        self.window_s += dt;
        let band = SIGN_DEAD_BAND * self.tolerance;
        let s = if e > band {
            1
        } else if e < -band {
            -1
        } else {
            0
        };
        if s != 0 {
            if self.sign != 0 && s != self.sign {
                self.crossings += 1;
            }
            self.sign = s;
        }
        if t >= self.end_s - FINAL_WINDOW_S {
            self.final_sum += e.abs();
            self.final_n += 1;
            if self.final_first.is_none() {
                self.final_first = Some(psi);
            } else {
                self.final_path += (psi - self.final_last).abs();
            }
            self.final_last = psi;
        }
    }

    /// The verdict: `(name, code)`, code 0 stable, 1 oscillating, 2 not reaching.
    pub(crate) fn verdict(&self) -> (&'static str, f64) {
        let oscillates = self
            .crossings_per_s()
            .is_some_and(|r| r > self.crossings_per_s)
            || self.back_and_forth().is_some_and(|s| s > self.tolerance);
        if oscillates {
            ("oscillating", 1.0)
        } else if self.final_error().is_none_or(|e| e > self.tolerance) {
            ("not_reaching", 2.0)
        } else {
            ("stable", 0.0)
        }
    }

    /// The final window's path less its net displacement, rad.
    fn back_and_forth(&self) -> Option<f64> {
        let first = self.final_first?;
        Some((self.final_path - (self.final_last - first).abs()).max(0.0))
    }

    /// The mean |error| over the final window, rad.
    fn final_error(&self) -> Option<f64> {
        (self.final_n > 0).then(|| self.final_sum / self.final_n as f64)
    }

    /// Sign changes of the error per second after `settle_s`.
    fn crossings_per_s(&self) -> Option<f64> {
        (self.window_s > 0.0).then(|| self.crossings as f64 / self.window_s)
    }

    pub(crate) fn write(&self, m: &mut Metrics) {
        let (class, code) = self.verdict();
        m.maybe("step_overshoot_rad", self.overshoot);
        m.maybe("step_final_error_rad", self.final_error());
        m.maybe("step_crossings_per_s", self.crossings_per_s());
        m.maybe("step_back_and_forth_rad", self.back_and_forth());
        m.text("classification", class);
        m.number("step_class_code", code);
    }
}
