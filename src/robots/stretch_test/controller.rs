//! The rig's motor controller and its resistance measurement, behind the controller port: it
//! sees the encoder's angle and the torque the motor delivered, and its own model of the limb.
//!
//! # The motor
//! A torque source tracking the stretch profile θ_d: a stiff PD plus the limb's inverse dynamics
//! from the controller's model, τ = Î (θ̈_d + ω² (θ_d − θ) + 2ζω (θ̇_d − θ̇)) − ĝ(θ), with θ̇ the
//! encoder's backward difference. The patient's torques are not compensated: the PD holds the
//! profile against them.
//!
//! # The resistance, as a rig measures it
//! At each control instant k the encoder's last three angles give the acceleration about the
//! instant before, θ̈_{k−1} = (θ_k − 2θ_{k−1} + θ_{k−2}) / T² (the central second difference:
//! for a motion whose acceleration is held over each period, the mean of the two periods'
//! accelerations either side of t_{k−1}), and the motor reports the torque it delivered over
//! each period; their mean over the same two periods is the torque about t_{k−1}. The torque
//! the limb's own dynamics took, Î θ̈ − ĝ(θ), from the controller's model, is taken from the
//! motor's: what is left is the torque the patient's body opposed the motion with,
//! R = d (τ̄_motor + ĝ(θ_{k−1}) − Î θ̈_{k−1}), d = ±1 the pass's direction (R > 0 resists the
//! stretch).
//!
//! The engine is not a continuous motion: with its 4 solver iterations (substeps) a step
//! advances the position by 5/8 of the step's change of velocity, not ½, so a reading is off
//! by Î/8 of the change of acceleration from one step to the next: nothing at constant speed,
//! a few hundredths of a N·m in the fast passes' ramps (`tests/stretch_test.rs` bounds it on
//! a bare limb). The engine also holds the body's torques over each step from its start, half
//! a step behind the angle they are read at.
//!
//! The filter: the acceleration, the motor's torque and the angle pass through the same
//! second-order Butterworth low-pass ([`Butterworth`], bilinear with the cut-off pre-warped,
//! `measurement.filter_cutoff_hz`), so that the three stay in phase: all are late by the
//! filter's group delay √2/(2π f_c) (4.5 ms at 50 Hz), and the resistance is read at the
//! filtered angle. For such a filter this is a pure delay to the third order of the signal's
//! derivatives, so the resistance-against-angle curve keeps its shape; the patient model's own
//! torques are never read.

use super::protocol::Protocol;
use std::f64::consts::PI;

/// The controller's model of the limb on its joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimbModel {
    /// Moment of inertia about the joint, kg·m².
    pub inertia_kgm2: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the body frame, m.
    pub com_m: [f64; 2],
    /// Gravity in the plane of motion, along its −z, m/s² (0 in the horizontal posture).
    pub gravity_mps2: f64,
}

impl LimbModel {
    /// The torque gravity gives the limb at joint angle `q` (rad), N·m (positive flexes).
    pub fn gravity_torque_nm(&self, q: f64) -> f64 {
        let (s, c) = q.sin_cos();
        -self.mass_kg * self.gravity_mps2 * (self.com_m[0] * c - self.com_m[1] * s)
    }
}

/// The controller's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerSettings {
    /// Control period T, s.
    pub period_s: f64,
    /// ω, rad/s.
    pub omega_radps: f64,
    /// ζ.
    pub damping_ratio: f64,
    /// The filter's cut-off, Hz.
    pub filter_cutoff_hz: f64,
}

/// What the controller reads at a control instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Time, s.
    pub t_s: f64,
    /// The encoder's angle, rad.
    pub angle_rad: f64,
    /// The torque the motor delivered over the last period, N·m (`None` at the first instant).
    pub delivered_nm: Option<f64>,
}

/// One reading of the resistance, for the period before the instant that made it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measured {
    /// The time the reading is of, s (before the filter's delay).
    pub t_s: f64,
    /// The filtered angle, rad.
    pub angle_rad: f64,
    /// The filtered rate, rad/s.
    pub rate_radps: f64,
    /// The filtered motor torque, gravity's taken off (τ + ĝ), N·m.
    pub motor_nm: f64,
    /// The limb's inertial torque Î θ̈ (filtered acceleration), N·m.
    pub inertial_nm: f64,
    /// The resistance against the stretch, N·m.
    pub resistance_nm: f64,
}

/// What the controller decides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// The motor torque asked, N·m.
    pub torque_nm: f64,
    /// The profile's angle and rate now, rad and rad/s.
    pub desired: (f64, f64),
    /// The reading of the period before, once there are three angles.
    pub measured: Option<Measured>,
}

/// A second-order Butterworth low-pass, bilinear with the cut-off pre-warped, started at rest
/// on its first input.
#[derive(Clone, Debug, PartialEq)]
pub struct Butterworth {
    b: [f64; 3],
    a: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
    started: bool,
}

impl Butterworth {
    /// A filter of cut-off `cutoff_hz` at sample period `period_s` (below Nyquist).
    pub fn new(cutoff_hz: f64, period_s: f64) -> Self {
        let k = (PI * cutoff_hz * period_s).tan();
        let r = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + r * k + k * k);
        let b0 = k * k * norm;
        Self {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - r * k + k * k) * norm],
            x: [0.0; 2],
            y: [0.0; 2],
            started: false,
        }
    }

    /// The group delay at low frequencies of a cut-off `cutoff_hz`, s: √2/(2π f_c).
    pub fn delay_s(cutoff_hz: f64) -> f64 {
        std::f64::consts::SQRT_2 / (2.0 * PI * cutoff_hz)
    }

    /// Filters one sample.
    pub fn push(&mut self, x: f64) -> f64 {
        if !self.started {
            self.x = [x; 2];
            self.y = [x; 2];
            self.started = true;
        }
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[0] * self.y[0]
            - self.a[1] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

/// The motor's controller and the rig's resistance reading.
pub struct Controller {
    settings: ControllerSettings,
    model: LimbModel,
    profile: Protocol,
    /// The encoder's last two angles, newest first.
    history: Vec<f64>,
    /// The torque the motor delivered over the period before the last, N·m.
    delivered_before: Option<f64>,
    filters: [Butterworth; 4],
}

impl Controller {
    /// A controller tracking `profile` with its own `model` of the limb.
    pub fn new(settings: ControllerSettings, model: LimbModel, profile: Protocol) -> Self {
        let f = || Butterworth::new(settings.filter_cutoff_hz, settings.period_s);
        Self {
            filters: [f(), f(), f(), f()],
            settings,
            model,
            profile,
            history: Vec::with_capacity(2),
            delivered_before: None,
        }
    }

    /// The reading of the period before this instant, from the angles and the delivered torque.
    fn measure(&mut self, s: &Sensors) -> Option<Measured> {
        let before = std::mem::replace(&mut self.delivered_before, s.delivered_nm);
        let (&[q1, q2], Some(last), Some(before)) =
            (self.history.as_slice(), s.delivered_nm, before)
        else {
            return None;
        };
        let tau = 0.5 * (last + before);
        let t = self.settings.period_s;
        let acc = (s.angle_rad - 2.0 * q1 + q2) / (t * t);
        let rate = (q1 - q2) / t;
        let [fa, fm, fq, fr] = &mut self.filters;
        let acc = fa.push(acc);
        let motor = fm.push(tau + self.model.gravity_torque_nm(q1));
        let inertial = self.model.inertia_kgm2 * acc;
        let angle = fq.push(q1);
        let rate = fr.push(rate);
        Some(Measured {
            t_s: s.t_s - t,
            angle_rad: angle,
            rate_radps: rate,
            motor_nm: motor,
            inertial_nm: inertial,
            resistance_nm: self.profile.direction * (motor - inertial),
        })
    }
}

impl crate::cosim::Controller for Controller {
    type Sensors = Sensors;
    type Command = Command;

    fn update(&mut self, s: &Sensors) -> Command {
        let measured = self.measure(s);
        let rate = match self.history.first() {
            Some(&prev) => (s.angle_rad - prev) / self.settings.period_s,
            None => 0.0,
        };
        self.history.insert(0, s.angle_rad);
        self.history.truncate(2);
        let (qd, vd, ad) = self.profile.desired(s.t_s);
        let w = self.settings.omega_radps;
        let feedback =
            w * w * (qd - s.angle_rad) + 2.0 * self.settings.damping_ratio * w * (vd - rate);
        let torque_nm =
            self.model.inertia_kgm2 * (ad + feedback) - self.model.gravity_torque_nm(s.angle_rad);
        Command {
            torque_nm,
            desired: (qd, vd),
            measured,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_butterworth_passes_a_constant_and_delays_a_ramp_by_its_group_delay() {
        let (fc, t) = (50.0, 1e-3);
        let mut f = Butterworth::new(fc, t);
        for _ in 0..100 {
            assert!((f.push(3.0) - 3.0).abs() < 1e-12);
        }
        // A ramp: late by √2/(2π f_c), within the bilinear map's warping at this rate.
        let mut f = Butterworth::new(fc, t);
        let mut y = 0.0;
        for k in 0..2000 {
            y = f.push(k as f64 * t);
        }
        let lag = 1999.0 * t - y;
        let want = Butterworth::delay_s(fc);
        assert!((lag - want).abs() < 0.01 * want, "{lag} against {want}");
    }

    #[test]
    fn gravity_pulls_a_horizontal_limb_down() {
        let m = LimbModel {
            inertia_kgm2: 0.07,
            mass_kg: 1.5,
            com_m: [0.2, 0.0],
            gravity_mps2: 9.81,
        };
        assert!((m.gravity_torque_nm(0.0) + 1.5 * 9.81 * 0.2).abs() < 1e-12);
        assert!(m.gravity_torque_nm(PI / 2.0).abs() < 1e-12);
    }
}
