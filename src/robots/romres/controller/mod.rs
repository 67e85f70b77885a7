//! ROMRES's controller, section 4 and Fig. 6, behind its port: it reads the pulley and elevator
//! encoders, the two load cells and the angle measurement unit ([`Sensors`]) and returns the
//! pulley motor torques and the elevator velocity references ([`Command`]). Its model of the
//! robot is the paper's point-pulley geometry ([`Geometry`]) and the pulley inertia I of
//! Table II.
//!
//! Each control step:
//! 1. the limb force calculator ([`calculator`], Eq. 23) estimates the patient's force F_p once
//!    its relaxed calibration is done;
//! 2. the state machine ([`machine`], section 2.3) gives the limb's velocity reference and the
//!    impedance; on every transition the pulley references restart from where the pulleys are
//!    (ψ_IC of Eqs. 18 and 20), so that leaving a state never pulls the limb back;
//! 3. the pulley references, Eqs. (17)–(21): the state machine's rate mapped through the
//!    Jacobian (3), the elevator compensation (21) from the elevators' measured rates, and on
//!    pulley 2 the cable-tension PD (section 4.2) on load cell 2, saturated at ±0.8 of the
//!    exercise's pulley speed;
//! 4. the pulley impedance controller (Eq. 16): τ = w T_LC r + d̂ + (I/M_d)(F_p r − D_d ė −
//!    K_d e), e = ψ − ψ_ref. The printed (16) follows from (9) and (10) if the load on the pulley
//!    is the patient's force alone; the cable also carries the pre-tension and the limb's
//!    weight, which its load cell measures: that is the feed-forward term (w = +1 on pulley 1,
//!    whose cable pulls it to pay out against winding, −1 on pulley 2). With it the pulley
//!    obeys (10), M_d ë + D_d ė + K_d e = F_p r, up to friction;
//! 5. the disturbance observer (Eqs. 27–29): d̂ = LPF(τ − w T_LC r − I ψ̈), the torque the
//!    ideal pulley I ψ̈ = τ does not explain (friction and whatever else), cancelled; off, d̂ = 0;
//! 6. the elevator PD (Eq. 24) on references that keep each cable perpendicular to the limb
//!    (the corrected (25)–(26), see [`Geometry`]) at the low-passed measured angle, clamped to
//!    each elevator's travel.
//!
//! # Active-resisted
//! The paper's impedance law (10) is a spring and a damper about the passive reference; the
//! resisted exercise is that law with its own gains in the active state (the machine enters
//! it as it enters active-assisted: the patient pushing along the motion past F_aa). Its gains
//! are given at the limb joint, K_θ and D_θ; at the pulleys K_d = K_θ r̄²/L² (and D_d alike),
//! since pulley i at rest with the patient's term F_p r̄²/rᵢ (step 4) yields by
//! eᵢ = F_p r̄²/(rᵢ K_d), which turns the limb by Δθ = eᵢ rᵢ/L = F_p L/K_θ. The resistance the
//! law commands is the spring and damper at the limb's lead over the reference,
//! d (K_θ Δθ + D_θ Δθ̇) with Δθ = J₁₁ e₁ (pulley 1's error through the Jacobian (3), as the
//! paper's e of Eq. 11 is pulley 1's), positive against the exercise's direction d.

pub mod calculator;
pub mod machine;

use super::geometry::{Geometry, WIND};
use calculator::ForceCalculator;
use machine::{Impedance, Machine, MachineSettings, State};

/// What the controller reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Time, s.
    pub t_s: f64,
    /// Pulley encoders ψ₁, ψ₂ (ψ₁ winds cable 1 in, ψ₂ pays cable 2 out), rad.
    pub pulley_rad: [f64; 2],
    /// Elevator encoders H₁, H₂, m.
    pub elevator_m: [f64; 2],
    /// Load cells on the splint, cable 1 and 2, N.
    pub load_cell_n: [f64; 2],
    /// The angle measurement unit (inclinometer) on the limb, rad.
    pub inclinometer_rad: f64,
}

/// What it decides, and what it computed on the way (for the record).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Pulley motor torques, N·m.
    pub pulley_torque_nm: [f64; 2],
    /// Elevator velocity references, m/s.
    pub elevator_rate_mps: [f64; 2],
    /// The state machine's state.
    pub state: State,
    /// The transition taken at this step.
    pub transition: Option<(State, State)>,
    /// Whether an impulsive reversal is under way.
    pub impulse: bool,
    /// Pulley position references, rad.
    pub pulley_ref_rad: [f64; 2],
    /// Elevator height references (clamped to the travel), m.
    pub elevator_ref_m: [f64; 2],
    /// Whether each elevator's reference is at the end of its travel.
    pub elevator_saturated: [bool; 2],
    /// F_p, N (`None` while calibrating).
    pub force_estimate_n: Option<f64>,
    /// The disturbance observer's estimate, N·m.
    pub disturbance_nm: [f64; 2],
    /// The cable-tension controller's pulley-2 rate, rad/s.
    pub tension_rate_radps: f64,
    /// In the active-resisted state: the resistance the impedance law commands about the limb
    /// joint, against the exercise's direction, N·m.
    pub resistance_nm: Option<f64>,
}

/// The controller's settings (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerSettings {
    /// Control period, s.
    pub period_s: f64,
    /// The controller's model of the geometry.
    pub geometry: Geometry,
    /// The state machine's settings.
    pub machine: MachineSettings,
    /// M_d, kg·m².
    pub md: f64,
    /// The pulley inertia of its model, I, kg·m².
    pub inertia_kgm2: f64,
    /// K_d,high, D_d,high (N·m/rad, N·m·s/rad).
    pub high: [f64; 2],
    /// K_d,low, D_d,low.
    pub low: [f64; 2],
    /// The active-resisted state's K_d and D_d at the pulleys.
    pub resisted: [f64; 2],
    /// The same at the limb joint, K_θ (N·m/rad) and D_θ (N·m·s/rad).
    pub resistance_joint: [f64; 2],
    /// Disturbance observer on.
    pub observer: bool,
    /// Its low-pass cut-off, Hz.
    pub observer_cutoff_hz: f64,
    /// Tension reference on load cell 2, N.
    pub tension_ref_n: f64,
    /// Tension PD gains: (rad/s)/N and (rad/s)/(N/s).
    pub tension_pd: [f64; 2],
    /// Elevator PD (Eq. 24) gains C_p (1/s) and C_d (dimensionless).
    pub elevator_pd: [f64; 2],
    /// Elevator travel [[lo, hi]; 2], m.
    pub travel_m: [[f64; 2]; 2],
    /// Largest elevator velocity reference, m/s.
    pub elevator_rate_max_mps: f64,
    /// Time constant of the low-pass on the angle the elevator references use, s.
    pub elevator_angle_filter_s: f64,
    /// Largest motor torque, N·m.
    pub max_torque_nm: f64,
    /// The force calculator: calibration until (s), table range and bin (rad), filter (s).
    pub calibration_until_s: f64,
    /// Lookup-table bin, rad.
    pub table_bin_rad: f64,
    /// Low-pass time constant of F_p, s.
    pub force_filter_s: f64,
    /// Low-pass time constant of the load cells in the pulleys' feed-forward, s.
    pub load_cell_filter_s: f64,
    /// A step test instead of the exercise: pulley 1's reference steps by the first (rad) at
    /// the second (s); pulley 2 and the elevators hold.
    pub step: Option<[f64; 2]>,
}

/// The controller's memory.
pub struct Controller {
    s: ControllerSettings,
    machine: Machine,
    calculator: ForceCalculator,
    psi_ref: [f64; 2],
    psi0: [f64; 2],
    previous: Option<Previous>,
    disturbance: [f64; 2],
    angle_filtered: Option<f64>,
    load_filtered: Option<[f64; 2]>,
}

/// What the last step left for this one.
#[derive(Clone, Copy)]
struct Previous {
    psi: [f64; 2],
    psi_rate: [f64; 2],
    elevator: [f64; 2],
    torque_nm: [f64; 2],
    feed_forward_nm: [f64; 2],
    tension_error_n: f64,
    elevator_error_m: [f64; 2],
}

impl Controller {
    /// A controller starting from the pulley angles `psi0` at limb angle `theta0`.
    pub fn new(s: ControllerSettings, psi0: [f64; 2], theta0: f64) -> Self {
        let margin = TABLE_MARGIN_DEG.to_radians();
        Self {
            machine: Machine::new(s.machine, theta0),
            calculator: ForceCalculator::new(
                s.machine.theta_min - margin,
                s.machine.theta_max + margin,
                s.table_bin_rad,
                s.calibration_until_s,
                s.force_filter_s,
            ),
            s,
            psi_ref: psi0,
            psi0,
            previous: None,
            disturbance: [0.0; 2],
            angle_filtered: None,
            load_filtered: None,
        }
    }

    /// The force calculator (its table, for checks).
    pub fn calculator(&self) -> &ForceCalculator {
        &self.calculator
    }

    /// The cable-tension PD (section 4.2): pulley 2's extra rate, paying out when the
    /// tension is above its reference, saturated at ±`limit_radps`.
    pub fn tension_rate(pd: [f64; 2], error_n: f64, error_rate: f64, limit_radps: f64) -> f64 {
        (pd[0] * error_n + pd[1] * error_rate).clamp(-limit_radps, limit_radps)
    }
}

/// The elevators' part of a command.
struct Elevators {
    reference_m: [f64; 2],
    saturated: [bool; 2],
    rate_mps: [f64; 2],
    error_m: [f64; 2],
}

/// The pulleys' references at a step (Eqs. 17–21) and the tension PD's part of them.
struct References {
    rate_radps: [f64; 2],
    tension_rate_radps: f64,
    tension_error_n: f64,
}

impl Controller {
    /// Step 2, the state machine's output at the measured angle with the force estimate (a step
    /// test holds the machine in its first state, steps pulley 1's reference and holds pulley
    /// 2's); every transition restarts the pulley references from where the pulleys are.
    fn machine_output(&mut self, sn: &Sensors, theta: f64, force: Option<f64>) -> machine::Output {
        let s = self.s;
        let out = match s.step {
            None => self.machine.step(s.period_s, theta, force),
            Some(_) => machine::Output {
                state: self.machine.state(),
                limb_rate: 0.0,
                impedance: Impedance::High,
                impulse: false,
                transition: None,
            },
        };
        if let Some([step, at]) = s.step {
            self.psi_ref = [
                self.psi0[0] + if sn.t_s >= at { step } else { 0.0 },
                self.psi0[1],
            ];
        }
        if out.transition.is_some() && !out.keeps_reference() {
            self.psi_ref = sn.pulley_rad;
        }
        out
    }

    /// Step 3, the pulley references, Eqs. (17)–(21): the machine's limb rate through the Jacobian,
    /// the elevators' compensation, and on pulley 2 the tension PD on load cell 2 (saturated
    /// at [`TENSION_RATE_LIMIT`] of the exercise's pulley speed); integrated into `psi_ref`.
    fn references(
        &mut self,
        sn: &Sensors,
        theta: f64,
        h_rate: [f64; 2],
        limb_rate: f64,
    ) -> References {
        let s = self.s;
        let g = &s.geometry;
        let dt = s.period_s;
        let h = sn.elevator_m;
        let tension_error = sn.load_cell_n[1] - s.tension_ref_n;
        let tension_error_rate = self
            .previous
            .map_or(0.0, |p| (tension_error - p.tension_error_n) / dt);
        let exercise_rate = g.pulley_rate(1, theta, h[1], s.machine.speed_radps).abs();
        let tension_rate = Self::tension_rate(
            s.tension_pd,
            tension_error,
            tension_error_rate,
            TENSION_RATE_LIMIT * exercise_rate,
        );
        let mut ref_rate = [0.0; 2];
        if s.step.is_none() {
            for (i, r) in ref_rate.iter_mut().enumerate() {
                *r = g.pulley_rate(i, theta, h[i], limb_rate)
                    + g.compensation_rate(i, theta, h[i], h_rate[i]);
            }
            ref_rate[1] += tension_rate;
            for i in 0..2 {
                self.psi_ref[i] += ref_rate[i] * dt;
            }
        }
        References {
            rate_radps: ref_rate,
            tension_rate_radps: tension_rate,
            tension_error_n: tension_error,
        }
    }

    /// Steps 4–5, the pulley torques: impedance control (Eq. 16) with the load-cell feed-forward
    /// (low-passed: cancelling a stiff cable's pull with a sample's delay at full bandwidth
    /// sets the pulley ringing at half the control rate) and the disturbance observer,
    /// saturated at the motors' largest torque. Returns the torques and the feed-forwards.
    fn pulley_torques(
        &mut self,
        sn: &Sensors,
        psi_rate: [f64; 2],
        ref_rate: [f64; 2],
        impedance: Impedance,
        force: Option<f64>,
    ) -> ([f64; 2], [f64; 2]) {
        let s = self.s;
        let g = &s.geometry;
        let dt = s.period_s;
        let prev = self.previous;
        let a = dt / (dt + s.load_cell_filter_s);
        let load: [f64; 2] = match self.load_filtered {
            Some(l) => std::array::from_fn(|i| l[i] + a * (sn.load_cell_n[i] - l[i])),
            None => sn.load_cell_n,
        };
        self.load_filtered = Some(load);
        let [k, d] = match impedance {
            Impedance::High => s.high,
            Impedance::Low => s.low,
            Impedance::Resisted => s.resisted,
        };
        let f_p = force.unwrap_or(0.0);
        let mut torque = [0.0; 2];
        let mut feed_forward = [0.0; 2];
        for i in 0..2 {
            let r = g.pulley_radius_m[i];
            let e = sn.pulley_rad[i] - self.psi_ref[i];
            let e_rate = psi_rate[i] - ref_rate[i];
            feed_forward[i] = WIND[i] * load[i] * r;
            // The patient's force on this pulley, F_p r in Eq. (10). The paper's two pulleys
            // share a radius; with two, F_p r_i would make them yield by limb angles in the
            // ratio of r_i², and they would pull against each other (both cables at 115 N in
            // the assisted exercise). F_p r̄²/r_i, r̄ the radii's geometric mean, makes both
            // yield by the same angle.
            let r_mean_sq = g.pulley_radius_m[0] * g.pulley_radius_m[1];
            let impedance = s.inertia_kgm2 / s.md * (f_p * r_mean_sq / r - d * e_rate - k * e);
            if let (true, Some(p)) = (s.observer, prev) {
                let accel = (psi_rate[i] - p.psi_rate[i]) / dt;
                let raw = p.torque_nm[i] - p.feed_forward_nm[i] - s.inertia_kgm2 * accel;
                let tau = 1.0 / (2.0 * std::f64::consts::PI * s.observer_cutoff_hz);
                let a = dt / (dt + tau);
                self.disturbance[i] += a * (raw - self.disturbance[i]);
            }
            torque[i] = (feed_forward[i] + impedance + self.disturbance[i])
                .clamp(-s.max_torque_nm, s.max_torque_nm);
        }
        (torque, feed_forward)
    }

    /// Step 6, the elevators, Eq. (24), on perpendicular references from the low-passed angle,
    /// clamped to each elevator's travel (held still in a step test).
    fn elevators(&mut self, theta: f64, h: [f64; 2]) -> Elevators {
        let s = self.s;
        let dt = s.period_s;
        let angle = match self.angle_filtered {
            Some(a) => a + dt / (dt + s.elevator_angle_filter_s) * (theta - a),
            None => theta,
        };
        self.angle_filtered = Some(angle);
        let mut el = Elevators {
            reference_m: [0.0; 2],
            saturated: [false; 2],
            rate_mps: [0.0; 2],
            error_m: [0.0; 2],
        };
        for i in 0..2 {
            let [lo, hi] = s.travel_m[i];
            let want = s.geometry.perpendicular_height(i, angle);
            el.reference_m[i] = want.clamp(lo, hi);
            el.saturated[i] = want < lo || want > hi;
            el.error_m[i] = el.reference_m[i] - h[i];
            let e_rate = self
                .previous
                .map_or(0.0, |p| (el.error_m[i] - p.elevator_error_m[i]) / dt);
            el.rate_mps[i] = if s.step.is_some() {
                0.0
            } else {
                (s.elevator_pd[0] * el.error_m[i] + s.elevator_pd[1] * e_rate)
                    .clamp(-s.elevator_rate_max_mps, s.elevator_rate_max_mps)
            };
        }
        el
    }
}

/// The cable-tension PD's pulley-2 rate is saturated at this fraction of the exercise's
/// pulley speed (section 4.2's ±0.8).
pub const TENSION_RATE_LIMIT: f64 = 0.8;

/// The force calculator's table reaches this far beyond the exercise's range on either side,
/// deg (the limb may overshoot the range's ends).
pub const TABLE_MARGIN_DEG: f64 = 10.0;

impl crate::cosim::Controller for Controller {
    type Sensors = Sensors;
    type Command = Command;

    fn update(&mut self, sn: &Sensors) -> Command {
        let s = self.s;
        let g = &s.geometry;
        let dt = s.period_s;
        let theta = sn.inclinometer_rad;
        let h = sn.elevator_m;
        let prev = self.previous;
        let psi_rate = prev.map_or([0.0; 2], |p| {
            [
                (sn.pulley_rad[0] - p.psi[0]) / dt,
                (sn.pulley_rad[1] - p.psi[1]) / dt,
            ]
        });
        let h_rate = prev.map_or([0.0; 2], |p| {
            [(h[0] - p.elevator[0]) / dt, (h[1] - p.elevator[1]) / dt]
        });
        // 1. The patient's force.
        let alpha = [
            g.angle_to_normal(0, theta, h[0]),
            g.angle_to_normal(1, theta, h[1]),
        ];
        let force = self
            .calculator
            .step(sn.t_s, dt, theta, sn.load_cell_n, alpha);
        let out = self.machine_output(sn, theta, force);
        let refs = self.references(sn, theta, h_rate, out.limb_rate);
        let (torque, feed_forward) =
            self.pulley_torques(sn, psi_rate, refs.rate_radps, out.impedance, force);
        let el = self.elevators(theta, h);
        let resistance_nm = (out.state.mode == machine::Mode::ActiveResisted).then(|| {
            let j = g.jacobian(0, theta, h[0])[0];
            let lead = j * (sn.pulley_rad[0] - self.psi_ref[0]);
            let lead_rate = j * (psi_rate[0] - refs.rate_radps[0]);
            let [k, d] = s.resistance_joint;
            out.state.direction.sign() * (k * lead + d * lead_rate)
        });
        self.previous = Some(Previous {
            psi: sn.pulley_rad,
            psi_rate,
            elevator: h,
            torque_nm: torque,
            feed_forward_nm: feed_forward,
            tension_error_n: refs.tension_error_n,
            elevator_error_m: el.error_m,
        });
        Command {
            pulley_torque_nm: torque,
            elevator_rate_mps: el.rate_mps,
            state: out.state,
            transition: out.transition,
            impulse: out.impulse,
            pulley_ref_rad: self.psi_ref,
            elevator_ref_m: el.reference_m,
            elevator_saturated: el.saturated,
            force_estimate_n: force,
            disturbance_nm: self.disturbance,
            tension_rate_radps: refs.tension_rate_radps,
            resistance_nm,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tension_pd_pays_out_above_its_reference_and_saturates() {
        let pd = [0.02, 0.0];
        assert!(Controller::tension_rate(pd, 5.0, 0.0, 1.0) > 0.0);
        assert!(Controller::tension_rate(pd, -5.0, 0.0, 1.0) < 0.0);
        // At ±0.8 of the exercise's pulley speed, whatever the error.
        assert_eq!(Controller::tension_rate(pd, 1e6, 0.0, 0.4), 0.4);
        assert_eq!(Controller::tension_rate(pd, -1e6, 0.0, 0.4), -0.4);
        assert_eq!(Controller::tension_rate([0.0, 0.01], 0.0, 1e6, 0.4), 0.4);
    }
}
