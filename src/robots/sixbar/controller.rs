//! The crank controller behind the controller port: it reads the crank encoder, differences
//! it into a filtered speed, and drives the crank along a constant-speed reference (ramped up
//! from rest) with the 1-DOF model's torque for the reference (T_rob, Eqs. 6–8, from its own
//! copy of the model) plus a PD on the error; or holds a constant torque, open loop; or,
//! with a human strapped in, stiffness control (section 2.4, Fig. 3): T_rob, plus the human
//! torque its estimator reads from the load cells and the crank, plus a stiffness on the
//! crank's error that rises while the robot carries the leg and falls when the human walks.
//! On the bilateral trainer the one motor drives both linkages: its model is their sum
//! ([`Shaft`]), its estimator reads both legs' load cells, its one stiffness law sees both
//! legs' load.

use super::config::{ControllerSection, Mode, MotorSection};
use super::estimator::Estimator;
use super::model::Shaft;
use crate::cosim;
use crate::cosim::noise::low_pass_weight as blend;
use crate::error::Result;
use crate::scenario::Scenario;

/// What the controller reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Time, s.
    pub t_s: f64,
    /// The crank encoder: its angle from heel strike, quantised (rad).
    pub crank_rad: f64,
    /// The thigh and shank load cells (F_th, F_sh) of each leg, N: the right (or only) leg's,
    /// then the left's; 0 without a human, the left's 0 on the one-leg trainer.
    pub load_cells_n: [[f64; 2]; 2],
    /// The true human torque at the crank (N·m), delivered only to a controller whose
    /// estimator is `truth` (the ceiling a learned estimator is compared with).
    pub true_human_torque_nm: Option<f64>,
}

/// What it decides.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// Crank torque asked of the motor, N·m (the motor saturates it).
    pub torque_nm: f64,
    /// The feed-forward part (T_rob for the reference), N·m.
    pub feedforward_nm: f64,
    /// The reference's angle (rad), speed (rad/s) and acceleration (rad/s²).
    pub reference: [f64; 3],
    /// The controller's estimate of the crank speed, rad/s.
    pub speed_estimate_radps: f64,
    /// The estimated human torque τ̂_h (N·m), when there is an estimator.
    pub human_estimate_nm: f64,
    /// The stiffness in use, N·m/rad, and the assistance a in [0, 1] (stiffness mode).
    pub stiffness: [f64; 2],
}

/// Checks what the controller is set up with: `[motor]` and `[controller]`, its stiffness
/// schedule in `stiffness` mode (which needs an `[estimator]`, `estimator`: whether the file
/// has one).
pub fn check(
    scenario: &Scenario,
    c: &ControllerSection,
    motor: &MotorSection,
    estimator: bool,
) -> Result<()> {
    for (key, value, range, what) in [
        (
            "motor.peak_torque_nm",
            motor.peak_torque_nm,
            1e-6..1e4,
            "a positive torque (N·m)",
        ),
        (
            "controller.speed_radps",
            c.speed_radps,
            0.0..50.0,
            "a crank speed (rad/s)",
        ),
        ("controller.ramp_s", c.ramp_s, 0.0..1e3, "a duration (s)"),
        (
            "controller.kp_nm_per_rad",
            c.kp_nm_per_rad,
            0.0..1e6,
            "a stiffness (N·m/rad)",
        ),
        (
            "controller.kd_nms_per_rad",
            c.kd_nms_per_rad,
            0.0..1e5,
            "a damping (N·m·s/rad)",
        ),
        (
            "controller.torque_nm",
            c.torque_nm,
            -1e4..1e4,
            "a torque (N·m)",
        ),
    ] {
        scenario.check_range(key, value, range, what)?;
    }
    match c.mode {
        Mode::Speed if c.kp_nm_per_rad == 0.0 && c.kd_nms_per_rad == 0.0 && !c.feedforward => {
            Err(scenario.error_at(
                "controller.kp_nm_per_rad",
                "controller.mode = \"speed\" needs kp_nm_per_rad, kd_nms_per_rad or feedforward: nothing drives the crank",
            ))
        }
        Mode::Stiffness if !estimator => Err(scenario.error_at(
            "controller.mode",
            "controller.mode = \"stiffness\" needs an [estimator] (kind = \"learned\" with its weights, or \"truth\")",
        )),
        Mode::Stiffness => check_stiffness(scenario, c),
        Mode::Speed | Mode::ConstantTorque => Ok(()),
    }
}

/// Checks `[controller.stiffness]`.
fn check_stiffness(scenario: &Scenario, c: &ControllerSection) -> Result<()> {
    let st = &c.stiffness;
    let key = |k: &str| format!("controller.stiffness.{k}");
    // k_min may equal k_max (a constant stiffness): the range's end is k_max and a little.
    let k_min_end = st.k_max_nm_per_rad + 1e-9;
    for (k, value, range, what) in [
        (
            "k_max_nm_per_rad",
            st.k_max_nm_per_rad,
            0.0..1e6,
            "a stiffness (N·m/rad)",
        ),
        (
            "k_min_nm_per_rad",
            st.k_min_nm_per_rad,
            0.0..k_min_end,
            "a stiffness (N·m/rad) no larger than k_max_nm_per_rad",
        ),
        (
            "carry_torque_nm",
            st.carry_torque_nm,
            1e-6..1e4,
            "a positive torque (N·m)",
        ),
        ("average_s", st.average_s, 0.0..1e3, "a time constant (s)"),
        (
            "human_filter_s",
            st.human_filter_s,
            0.0..10.0,
            "a time constant (s)",
        ),
    ] {
        scenario.check_range(&key(k), value, range, what)?;
    }
    Ok(())
}

/// The constant-speed reference from `q0` at rest: the speed ramps linearly to `speed` over
/// `ramp` seconds. Angle, speed, acceleration at `t`.
pub fn reference(q0: f64, speed: f64, ramp: f64, t: f64) -> [f64; 3] {
    if ramp <= 0.0 {
        [q0 + speed * t, speed, 0.0]
    } else if t < ramp {
        [
            q0 + 0.5 * speed * t * t / ramp,
            speed * t / ramp,
            speed / ramp,
        ]
    } else {
        [q0 + speed * (t - 0.5 * ramp), speed, 0.0]
    }
}

/// The crank controller.
pub struct Controller {
    cfg: ControllerSection,
    model: Shaft,
    q0: f64,
    period_s: f64,
    filter_s: f64,
    last: Option<f64>,
    speed: f64,
    estimator: Option<Estimator>,
    human_filtered: f64,
    human_average: f64,
}

impl Controller {
    /// A controller with its own model of what the crank turns, starting from crank angle
    /// `q0` at speed `w0`.
    pub fn new(cfg: &ControllerSection, model: Shaft, q0: f64, w0: f64, filter_s: f64) -> Self {
        Controller {
            cfg: cfg.clone(),
            model,
            q0,
            period_s: cfg.period_s,
            filter_s,
            last: None,
            speed: w0,
            estimator: None,
            human_filtered: 0.0,
            human_average: 0.0,
        }
    }

    /// The same with a human-torque estimator.
    pub fn with_estimator(mut self, estimator: Option<Estimator>) -> Self {
        self.estimator = estimator;
        self
    }
}

impl cosim::Controller for Controller {
    type Sensors = Sensors;
    type Command = Command;

    fn update(&mut self, s: &Sensors) -> Command {
        // Speed from the encoder's difference, first-order filtered.
        if let Some(prev) = self.last {
            let raw = (s.crank_rad - prev) / self.period_s;
            self.speed += blend(self.period_s, self.filter_s) * (raw - self.speed);
        }
        self.last = Some(s.crank_rad);
        let human = match &self.estimator {
            Some(e) => e.estimate(
                s.load_cells_n,
                s.crank_rad,
                self.speed,
                s.true_human_torque_nm,
            ),
            None => 0.0,
        };
        let c = &self.cfg;
        let r = reference(self.q0, c.speed_radps, c.ramp_s, s.t_s);
        match c.mode {
            Mode::ConstantTorque => Command {
                torque_nm: c.torque_nm,
                feedforward_nm: 0.0,
                reference: r,
                speed_estimate_radps: self.speed,
                human_estimate_nm: human,
                stiffness: [0.0; 2],
            },
            Mode::Stiffness => {
                let st = &c.stiffness;
                self.human_filtered +=
                    blend(self.period_s, st.human_filter_s) * (human - self.human_filtered);
                self.human_average +=
                    blend(self.period_s, st.average_s) * (human.abs() - self.human_average);
                let a = (self.human_average / st.carry_torque_nm).clamp(0.0, 1.0);
                let k = st.k_min_nm_per_rad + (st.k_max_nm_per_rad - st.k_min_nm_per_rad) * a;
                let ff = self
                    .model
                    .torque(s.crank_rad, self.speed, r[2])
                    .unwrap_or(0.0);
                let h = if st.human_feedforward {
                    self.human_filtered
                } else {
                    0.0
                };
                let pd = k * (r[0] - s.crank_rad) + c.kd_nms_per_rad * (r[1] - self.speed);
                Command {
                    torque_nm: ff + h + pd,
                    feedforward_nm: ff,
                    reference: r,
                    speed_estimate_radps: self.speed,
                    human_estimate_nm: human,
                    stiffness: [k, a],
                }
            }
            Mode::Speed => {
                let ff = if c.feedforward {
                    self.model
                        .torque(s.crank_rad, self.speed, r[2])
                        .unwrap_or(0.0)
                } else {
                    0.0
                };
                let pd =
                    c.kp_nm_per_rad * (r[0] - s.crank_rad) + c.kd_nms_per_rad * (r[1] - self.speed);
                Command {
                    torque_nm: ff + pd,
                    feedforward_nm: ff,
                    reference: r,
                    speed_estimate_radps: self.speed,
                    human_estimate_nm: human,
                    stiffness: [c.kp_nm_per_rad, 1.0],
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_ramps_continuously_to_its_speed() {
        let (q0, w, ramp) = (0.3, 3.0, 1.0);
        let h = 1e-6;
        for t in [0.0, 0.2, 0.999, 1.0, 1.001, 2.5] {
            let [q, v, a] = reference(q0, w, ramp, t);
            let (lo, hi) = (reference(q0, w, ramp, t - h), reference(q0, w, ramp, t + h));
            assert!(((hi[0] - lo[0]) / (2.0 * h) - v).abs() < 1e-6, "{t}");
            if (t - ramp).abs() > 1e-3 {
                assert!(((hi[1] - lo[1]) / (2.0 * h) - a).abs() < 1e-6, "{t}");
            }
            assert!(q >= q0 && v <= w + 1e-12);
        }
        assert_eq!(reference(q0, w, 0.0, 2.0), [q0 + 6.0, 3.0, 0.0]);
    }
}
