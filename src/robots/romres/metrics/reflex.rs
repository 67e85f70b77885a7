//! The patient layer's figures in a ROMRES run (`[patient]`): when the stretch reflex turned on,
//! how soon the state machine's spasticity state answered it, how hard the patient pushed the
//! splint, how often the machine reversed, and what the cables did through the reversals.
//!
//! - `reflex_onset_s`: the reflex's first onset once the force calculator has calibrated (the
//!   machine reads no force before), the first time from then that the patient model's reflex
//!   torque rose past [`REFLEX_ON_NM`]; `reflex_episodes`: how often it did from then. (The model's own
//!   drive is on wherever the muscle is stretched past its threshold at rest, moving or not,
//!   and gives a torque only while it is being stretched: an exercise that starts past the
//!   threshold has its drive on from the start; the torque marks each stretch.)
//! - `detection_latency_s`: the first entry into the spasticity state at or after that onset,
//!   less the onset; `max_detection_latency_s`: over every entry, the time since the reflex's
//!   latest onset (each resumption stretches the muscle again).
//! - `detection_after_threshold_s`: the first entry less the first time the reflex's own force
//!   at the splint, against the motion, reached |F_sa|: the detector's lag (the load cells, the
//!   estimate's filter, the angle's delay), apart from the reflex's rise.
//! - `spurious_spasticity_detections`: entries while the reflex's force against the motion was
//!   below half of |F_sa| (the load cells' noise, the limb's inertia, the tissue).
//! - `peak_interaction_force_n`: the largest force the patient's body put on the splint (its
//!   torques, tissue, reflex and rigidity, over the splint's lever); `peak_reflex_torque_nm`.
//! - `spasticity_reversals`: entries into the spasticity state.
//! - `max_cable_tension_n`: the engine's cable tensions' largest.
//! - `max_tension_rate_at_reversal_n_per_s` and `max_tension_rate_at_turn_n_per_s`: the cables'
//!   largest rate of change of tension (the engine's, low-passed over
//!   [`TENSION_RATE_FILTER_S`]) within [`REVERSAL_WINDOW_S`] after each spasticity reversal and
//!   after each of the exercise's own turns at the range's ends: a reversal without an impulse
//!   is no sharper than a turn.

use super::super::controller::machine::Mode;
use super::super::controller::Command;
use crate::cosim::tracking::Running;
use crate::human::patient::JointTorques;
use crate::metrics::Metrics;

/// The low-pass time constant on the cables' tension rates, s: the cables' ring (15–40 Hz) kept,
/// the single steps' noise of the explicit cable smoothed.
pub const TENSION_RATE_FILTER_S: f64 = 0.01;

/// The reflex torque above which the reflex counts as on, N·m.
pub const REFLEX_ON_NM: f64 = 1e-3;

/// How long after a reversal or a turn its tension rates count, s.
pub const REVERSAL_WINDOW_S: f64 = 0.5;

/// The figures of the patient layer's body in a run.
#[derive(Clone, Debug)]
pub(crate) struct Body {
    splint_m: f64,
    f_sa_n: f64,
    from_s: f64,
    direction: f64,
    onset_s: Option<f64>,
    last_onset_s: Option<f64>,
    active: bool,
    episodes: u64,
    reflex_nm: f64,
    threshold_s: Option<f64>,
    first_detection_s: Option<f64>,
    latency: Running,
    detections: u64,
    spurious: u64,
    peak_force: Running,
    peak_reflex: Running,
    max_tension_n: Option<f64>,
    tension: Option<[f64; 2]>,
    rate: [f64; 2],
    reversal_until_s: f64,
    turn_until_s: f64,
    reversal_rate: Running,
    turn_rate: Running,
}

impl Body {
    /// The figures of a body on a splint `splint_m` from the joint, the machine's threshold
    /// `f_sa_n` (< 0), its onsets counted from `from_s` (the calibration's end).
    pub(crate) fn new(splint_m: f64, f_sa_n: f64, from_s: f64) -> Self {
        Self {
            splint_m,
            f_sa_n,
            from_s,
            direction: 1.0,
            onset_s: None,
            last_onset_s: None,
            active: false,
            episodes: 0,
            reflex_nm: 0.0,
            threshold_s: None,
            first_detection_s: None,
            latency: Running::default(),
            detections: 0,
            spurious: 0,
            peak_force: Running::default(),
            peak_reflex: Running::default(),
            max_tension_n: None,
            tension: None,
            rate: [0.0; 2],
            reversal_until_s: f64::NEG_INFINITY,
            turn_until_s: f64::NEG_INFINITY,
            reversal_rate: Running::default(),
            turn_rate: Running::default(),
        }
    }

    /// After a physics step of `dt_s` ending at `t_s`: the body's torques over it and the
    /// cables' tensions after it (N).
    pub(crate) fn physics_step(
        &mut self,
        t_s: f64,
        dt_s: f64,
        out: &JointTorques,
        tension: [f64; 2],
    ) {
        let on = out.reflex_nm.abs() > REFLEX_ON_NM;
        if on && !self.active && t_s >= self.from_s {
            self.episodes += 1;
            self.last_onset_s = Some(t_s);
            self.onset_s.get_or_insert(t_s);
        }
        self.active = on;
        self.reflex_nm = out.reflex_nm;
        let against = self.direction * out.reflex_nm / self.splint_m;
        if self.onset_s.is_some() && self.threshold_s.is_none() && against <= self.f_sa_n {
            self.threshold_s = Some(t_s);
        }
        self.peak_force.push(out.total_nm() / self.splint_m);
        self.peak_reflex.push(out.reflex_nm);
        let most = tension[0].max(tension[1]);
        self.max_tension_n = Some(self.max_tension_n.map_or(most, |m| m.max(most)));
        if let Some(before) = self.tension {
            let a = dt_s / (dt_s + TENSION_RATE_FILTER_S);
            for i in 0..2 {
                self.rate[i] += a * ((tension[i] - before[i]) / dt_s - self.rate[i]);
                if t_s <= self.reversal_until_s {
                    self.reversal_rate.push(self.rate[i]);
                }
                if t_s <= self.turn_until_s {
                    self.turn_rate.push(self.rate[i]);
                }
            }
        }
        self.tension = Some(tension);
    }

    /// A control step at `t_s` with its command: the direction, a spasticity entry timed, a
    /// turn at the range's end noted.
    pub(crate) fn control_step(&mut self, t_s: f64, cmd: &Command) {
        self.direction = cmd.state.direction.sign();
        let Some((from, to)) = cmd.transition else {
            return;
        };
        if to.mode == Mode::Spasticity {
            self.detections += 1;
            self.reversal_until_s = t_s + REVERSAL_WINDOW_S;
            // The force against the motion the machine was in when it detected.
            let against = from.direction.sign() * self.reflex_nm / self.splint_m;
            if against > 0.5 * self.f_sa_n {
                self.spurious += 1;
            }
            if let Some(onset) = self.last_onset_s {
                self.latency.push(t_s - onset);
            }
            if self.onset_s.is_some() && self.first_detection_s.is_none() {
                self.first_detection_s = Some(t_s);
            }
        }
        if from.mode == Mode::Passive && to.mode == Mode::Passive && from.direction != to.direction
        {
            self.turn_until_s = t_s + REVERSAL_WINDOW_S;
        }
    }

    /// Every figure, absent where there was nothing to measure.
    pub(crate) fn write(&self, m: &mut Metrics) {
        m.maybe("reflex_onset_s", self.onset_s);
        m.number("reflex_episodes", self.episodes as f64);
        let first = self.first_detection_s;
        m.maybe(
            "detection_latency_s",
            first.zip(self.onset_s).map(|(d, o)| d - o),
        );
        m.maybe("max_detection_latency_s", self.latency.max_abs());
        m.maybe(
            "detection_after_threshold_s",
            first.zip(self.threshold_s).map(|(d, t)| d - t),
        );
        m.number("spurious_spasticity_detections", self.spurious as f64);
        m.number("spasticity_reversals", self.detections as f64);
        m.maybe("peak_interaction_force_n", self.peak_force.max_abs());
        m.maybe("peak_reflex_torque_nm", self.peak_reflex.max_abs());
        m.maybe("max_cable_tension_n", self.max_tension_n);
        m.maybe(
            "max_tension_rate_at_reversal_n_per_s",
            self.reversal_rate.max_abs(),
        );
        m.maybe("max_tension_rate_at_turn_n_per_s", self.turn_rate.max_abs());
    }
}
