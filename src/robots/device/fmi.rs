//! The device's FMU face (external controller), read from its URDF and scenario alone: the
//! host sends what the library's controller would (an effort per motor, a tension per cable),
//! the plant applies it as it applies the library's (a motor's effort and speed limits and
//! friction, a cable's tension range and rate limit), and the host reads what the library's
//! controller reads ([`Sensors`]: every device joint's sensed coordinate and rate, and the
//! brace's load cell when a human holds the device).

use super::controller::{Command, Sensors};
use super::setup::Setup;
use crate::error::Result;
use crate::model::JointKind;
use crate::robots::fmi::{identifier, joint_signals, joint_units, External, Port, Remote, Signal};
use crate::robots::RunOutput;

/// A limit for a description: `∞` reads as "none".
fn limit(x: f64, unit: &str) -> String {
    if x.is_finite() {
        format!("{x} {unit}")
    } else {
        "none".into()
    }
}

/// The sensors as outputs, in the order [`read`] writes them: each device joint's coordinate
/// and rate, then the brace force's x and z components.
fn read(s: &Sensors, out: &mut [f64]) {
    let joints = s.q.iter().zip(&s.qd).flat_map(|(q, qd)| [*q, *qd]);
    let brace = s.brace_force_n.into_iter().flatten();
    for (o, x) in out.iter_mut().zip(joints.chain(brace)) {
        *o = x;
    }
}

impl Setup {
    /// The FMU's inputs' start values: no motor effort, every cable at its least tension (what
    /// the plant holds before the first command).
    fn fmi_starts(&self) -> Vec<f64> {
        let hw = &self.hardware;
        let motors = hw.motors.iter().map(|_| 0.0);
        motors.chain(hw.cables.iter().map(|c| c.f_min)).collect()
    }

    /// The brace's load cell, described.
    fn brace_cell(&self) -> String {
        let cell = self
            .hardware
            .load_cells
            .iter()
            .find(|c| c.path == super::hardware::LoadPath::Brace);
        match cell {
            Some(c) => {
                let filter = if c.cutoff_hz > 0.0 {
                    format!("a first-order filter at {} Hz", c.cutoff_hz)
                } else {
                    "no filter".into()
                };
                format!("load cell '{}' ({} N noise SD, {filter})", c.name, c.noise)
            }
            None => "no load cell in the URDF: the brace's force, without noise".into(),
        }
    }
}

impl External for Setup {
    fn inputs(&self) -> Vec<Signal> {
        let d = &self.device;
        let motors = self.hardware.motors.iter().map(|m| {
            let j = &d.joints[m.joint];
            let (_, qd, e, _) = joint_units(j.kind);
            Signal::new(
                format!("motor.{}.effort", identifier(&j.name)),
                e,
                format!(
                    "Effort asked of the motor on joint '{}', held over the step (the plant saturates it at effort_max {}, gives none that speeds the joint beyond speed_max {}, and subtracts Coulomb friction {})",
                    j.name,
                    limit(m.effort_max, e),
                    limit(m.speed_max, qd),
                    limit(m.friction, e),
                ),
            )
        });
        let cables = self.hardware.cables.iter().map(|c| {
            Signal::new(
                format!("cable.{}.tension", identifier(&c.name)),
                "N",
                format!(
                    "Tension asked of cable '{}', held over the step (the plant keeps it in [{}, {}] N and changes it by at most rate_max {})",
                    c.name,
                    c.f_min,
                    c.f_max,
                    limit(c.rate_max, "N/s"),
                ),
            )
            .start(c.f_min)
        });
        motors.chain(cables).collect()
    }

    fn outputs(&self) -> Vec<Signal> {
        let hw = &self.hardware;
        let mut v = Vec::new();
        for (i, j) in self.device.joints.iter().enumerate() {
            let per = match j.kind {
                JointKind::Revolute { .. } => "revolution",
                JointKind::Prismatic { .. } => "metre",
            };
            let sensed = match hw.encoders.iter().find(|e| e.joint == i) {
                Some(e) => format!("its encoder, quantised to {} counts per {per}", e.counts),
                None => "no encoder in the URDF, the engine's coordinate".into(),
            };
            v.extend(joint_signals(
                "sensed",
                j,
                |what| format!("Sensed {what} of joint '{}' ({sensed})", j.name),
                format!("Sensed rate of joint '{}' (the engine's)", j.name),
            ));
        }
        if self.human.is_some() {
            let cell = self.brace_cell();
            for axis in ["x", "z"] {
                v.push(Signal::new(
                    format!("brace.force.{axis}"),
                    "N",
                    format!("Force the human's hand puts on the held frame through the brace, world {axis}: {cell}"),
                ));
            }
        }
        v
    }

    fn parameters(&self) -> Vec<(&'static str, Signal)> {
        let p = Signal::parameter;
        let mut v = vec![p(
            "physics.gravity_mps2",
            "m/s2",
            "Gravity, along −z (the engine's and the controller's model's)",
            self.file.physics.gravity_mps2,
        )];
        if let Some(h) = &self.file.human {
            v.push(p(
                "human.mass_kg",
                "kg",
                "The subject's body mass (the arm's segments scale with it)",
                h.mass_kg,
            ));
            v.push(p(
                "human.brace_stiffness_n_per_m",
                "N/m",
                "Stiffness of the brace between the hand and the held frame",
                h.brace_stiffness_n_per_m,
            ));
            v.push(p(
                "human.brace_damping_ns_per_m",
                "N.s/m",
                "Damping of the brace",
                h.brace_damping_ns_per_m,
            ));
        }
        v
    }

    fn run_external(&self, port: &mut dyn Port, keep_trace: bool) -> Result<RunOutput> {
        let motors = self.hardware.motors.len();
        let command = move |u: &[f64]| {
            let (motor, tension) = u.split_at(motors.min(u.len()));
            Command {
                motor: motor.to_vec(),
                tension: tension.to_vec(),
                desired: Vec::new(),
            }
        };
        let n_outputs = self.outputs().len();
        let remote = Remote::new(port, n_outputs, self.fmi_starts(), read, command);
        super::run::run_controlled(self, remote, keep_trace, None)
    }
}
