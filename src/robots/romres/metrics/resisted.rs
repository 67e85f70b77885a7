//! The active-resisted exercise's figures: the resistance delivered against the resistance
//! commanded, the patient's work per cycle, and the cables' least tension.
//!
//! - Delivered: the physics' (`run::resistance`): what the cables exerted about the limb's
//!   joint beyond what the limb's motion needed, against the exercise's direction, every
//!   physics step. Commanded: the controller's, the impedance law's spring and damper at the
//!   limb's lead (`Command::resistance_nm`), every control step. Both are low-passed alike
//!   ([`RESISTANCE_FILTER_S`]: the cables ring at some 15 Hz, which the patient does not work
//!   against) and compared in the active-resisted state from [`RESISTANCE_SETTLE_S`] after each
//!   entry (the lead the spring needs builds up first); the error's RMS is reported against the
//!   commanded resistance's RMS, %.
//! - The patient's work: ∫ F_p L dθ at the splint, per whole cycle of the exercise (from one
//!   turn at θ_min to the next) once the patient drives.
//! - The cables' least tension, from the settled start on (`SETTLED_FROM_S`).

use crate::cosim::tracking::Running;
use crate::metrics::Metrics;

/// The low-pass applied alike to the delivered and the commanded resistance, s.
pub const RESISTANCE_FILTER_S: f64 = 0.05;
/// The start of each active-resisted stint left out of the comparison, s.
pub const RESISTANCE_SETTLE_S: f64 = 0.5;

/// The resisted exercise's accumulators.
#[derive(Clone, Debug, Default)]
pub(crate) struct Resisted {
    delivered: Option<f64>,
    commanded: Option<f64>,
    entered_s: Option<f64>,
    error: Running,
    command: Running,
    drive_from_s: f64,
    cycle_work_j: Option<f64>,
    cycles_j: Vec<f64>,
}

/// One low-pass step of `value` into `state` over `dt_s`.
fn low_pass(state: &mut Option<f64>, value: f64, dt_s: f64) -> f64 {
    let a = dt_s / (dt_s + RESISTANCE_FILTER_S);
    let v = state.map_or(value, |s| s + a * (value - s));
    *state = Some(v);
    v
}

impl Resisted {
    /// The accumulators of an exercise whose patient drives from `drive_from_s`.
    pub(crate) fn new(drive_from_s: f64) -> Self {
        Self {
            drive_from_s,
            ..Self::default()
        }
    }

    /// After a physics step of `dt_s`: the delivered resistance (N·m), the patient's work
    /// over the step (J).
    pub(crate) fn physics_step(&mut self, dt_s: f64, delivered_nm: f64, patient_work_j: f64) {
        low_pass(&mut self.delivered, delivered_nm, dt_s);
        if let Some(w) = self.cycle_work_j.as_mut() {
            *w += patient_work_j;
        }
    }

    /// A control step at `t_s` of `dt_s`: the commanded resistance (in the active-resisted
    /// state; `None` elsewhere), and whether a new cycle begins (the turn at θ_min).
    pub(crate) fn control_step(
        &mut self,
        t_s: f64,
        dt_s: f64,
        commanded_nm: Option<f64>,
        cycle_begins: bool,
    ) {
        if cycle_begins && t_s >= self.drive_from_s {
            if let Some(w) = self.cycle_work_j.replace(0.0) {
                self.cycles_j.push(w);
            }
        }
        let Some(c) = commanded_nm else {
            self.entered_s = None;
            self.commanded = None;
            return;
        };
        let entered = *self.entered_s.get_or_insert(t_s);
        let c = low_pass(&mut self.commanded, c, dt_s);
        if let (Some(d), true) = (self.delivered, t_s - entered >= RESISTANCE_SETTLE_S) {
            self.error.push(d - c);
            self.command.push(c);
        }
    }

    /// The resistance commanded and delivered now, low-passed (in the active-resisted state).
    pub(crate) fn now(&self) -> Option<[f64; 2]> {
        self.commanded.zip(self.delivered).map(|(c, d)| [c, d])
    }

    pub(crate) fn write(&self, m: &mut Metrics) {
        let rms = self.command.rms().filter(|&c| c > 0.0);
        m.maybe("resistance_commanded_rms_nm", rms);
        m.maybe(
            "resistance_torque_rms_err_pct",
            rms.zip(self.error.rms()).map(|(c, e)| 100.0 * e / c),
        );
        let n = self.cycles_j.len() as f64;
        m.maybe(
            "patient_work_j",
            (n > 0.0).then(|| self.cycles_j.iter().sum::<f64>() / n),
        );
        m.maybe(
            "patient_cycles",
            (self.cycle_work_j.is_some() || n > 0.0).then_some(n),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_delivered_resistance_that_matches_the_command_has_no_error_and_work_counts_per_cycle() {
        let mut r = Resisted::new(0.0);
        let dt = 0.001;
        for k in 0..5000 {
            let t = k as f64 * dt;
            r.physics_step(dt, 4.0, 0.001);
            r.control_step(t, dt, Some(4.0), k % 2000 == 0);
        }
        let mut m = Metrics::default();
        r.write(&mut m);
        assert_eq!(m.get("resistance_torque_rms_err_pct"), Some(0.0));
        assert_eq!(m.get("resistance_commanded_rms_nm"), Some(4.0));
        // Turns at 0, 2 and 4 s: two whole cycles of 2000 steps.
        assert_eq!(m.get("patient_cycles"), Some(2.0));
        assert!((m.get("patient_work_j").unwrap() - 2.0).abs() < 1e-9);
    }
}
