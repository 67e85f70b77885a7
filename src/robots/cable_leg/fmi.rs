//! The cable leg's FMU face (external controller): the host sends the four cable tensions the
//! switching controller would, and reads what that controller reads (encoders, the torque
//! meters' previous sample) and its model estimate (Tables 1–2 as the controller knows them).

use super::controller::{Allocation, Case, Command, Sensors};
use super::dynamics::Segment;
use super::Setup;
use crate::error::Result;
use crate::robots::fmi::{External, Port, Remote, Signal};
use crate::robots::RunOutput;

/// Outputs in the order [`read`] writes them.
const OUTPUTS: [(&str, &str, &str); 7] = [
    (
        "encoder.hip.angle",
        "rad",
        "Hip encoder: θ₁ with its noise (sensors.angle_noise_rad)",
    ),
    (
        "encoder.knee.angle",
        "rad",
        "Knee encoder: θ₂ with its noise",
    ),
    (
        "encoder.hip.rate",
        "rad/s",
        "Hip rate θ̇₁ with its noise (sensors.rate_noise_radps)",
    ),
    ("encoder.knee.rate", "rad/s", "Knee rate θ̇₂ with its noise"),
    (
        "torque_meter.hip",
        "N.m",
        "Hip torque meter, Eq. (16): τ_net of the previous control instant (one-step delay)",
    ),
    (
        "torque_meter.knee",
        "N.m",
        "Knee torque meter, Eq. (17): τ_net of the previous control instant",
    ),
    (
        "torque_meter.valid",
        "",
        "1 when the torque meters hold a sample (from the second control instant), else 0",
    ),
];

fn read(s: &Sensors, out: &mut [f64]) {
    let meter = s.torque_meter_prev;
    let m = meter.unwrap_or([0.0; 2]);
    let v = [
        s.q[0],
        s.q[1],
        s.qd[0],
        s.qd[1],
        m[0],
        m[1],
        f64::from(u8::from(meter.is_some())),
    ];
    out.copy_from_slice(&v);
}

/// The host's tensions as a command; the case recorded is the more taut cable of each segment.
fn command(u: &[f64]) -> Command {
    let f = [u[0], u[1], u[2], u[3]];
    let case = Case {
        thigh: usize::from(f[1] > f[0]),
        shank: 2 + usize::from(f[3] > f[2]),
    };
    Command {
        forces_n: f,
        allocation: Allocation {
            forces_n: f,
            case,
            unclamped_n: [f[case.thigh], f[case.shank]],
            acceptable: true,
            singular_cases: 0,
        },
        tau_hat: [0.0; 2],
        requested: [0.0; 2],
    }
}

impl External for Setup {
    fn inputs(&self) -> Vec<Signal> {
        let f0 = self.initial_forces();
        self.file
            .cables
            .iter()
            .zip(f0)
            .map(|(c, f)| {
                Signal::new(
                    format!("{}.tension", crate::robots::fmi::identifier(&c.name)),
                    "N",
                    format!("Tension of cable '{}', held over the step (a cable only pulls: below 0 it is slack)", c.name),
                )
                .start(f)
            })
            .collect()
    }

    fn outputs(&self) -> Vec<Signal> {
        OUTPUTS
            .iter()
            .map(|(n, u, d)| Signal::new(*n, u, *d))
            .collect()
    }

    fn constants(&self) -> Vec<Signal> {
        let m = self.estimate();
        let p = &m.params;
        let e = |n: &str, u, d: &str, x: f64| {
            Signal::new(
                format!("estimate.{n}"),
                u,
                format!("Controller's model estimate: {d}"),
            )
            .start(x)
        };
        let mut v = vec![
            e("thigh.mass", "kg", "m₁", p.mass_kg[0]),
            e("shank.mass", "kg", "m₂", p.mass_kg[1]),
            e("thigh.length", "m", "l₁", p.thigh_length_m),
            e("thigh.com", "m", "c₁ from the hip", p.com_m[0]),
            e("shank.com", "m", "c₂ from the knee", p.com_m[1]),
            e(
                "thigh.inertia",
                "kg.m2",
                "I₁ about the COM",
                p.inertia_kgm2[0],
            ),
            e(
                "shank.inertia",
                "kg.m2",
                "I₂ about the COM",
                p.inertia_kgm2[1],
            ),
            e("hip.stiffness", "N.m/rad", "K₁", p.stiffness_nm_per_rad[0]),
            e("knee.stiffness", "N.m/rad", "K₂", p.stiffness_nm_per_rad[1]),
            e("hip.damping", "N.m.s/rad", "C₁", p.damping_nms_per_rad[0]),
            e("knee.damping", "N.m.s/rad", "C₂", p.damping_nms_per_rad[1]),
            e("gravity", "m/s2", "g", p.gravity_mps2),
        ];
        for (c, name) in m.cables.iter().zip(&self.file.cables) {
            let n = crate::robots::fmi::identifier(&name.name);
            let seg = f64::from(u8::from(c.segment == Segment::Shank));
            v.push(e(
                &format!("{n}.segment"),
                "",
                "0 on the thigh, 1 on the shank",
                seg,
            ));
            v.push(e(
                &format!("{n}.d"),
                "m",
                "cuff distance along its segment (Table 2)",
                c.d_m,
            ));
            v.push(e(
                &format!("{n}.w"),
                "m",
                "cuff offset across its segment, + behind",
                c.w_m,
            ));
            v.push(e(
                &format!("{n}.anchor_x"),
                "m",
                "anchor Pₓ, paper frame (down) from the hip",
                c.anchor_m[0],
            ));
            v.push(e(
                &format!("{n}.anchor_y"),
                "m",
                "anchor P_y, paper frame (behind) from the hip",
                c.anchor_m[1],
            ));
        }
        v
    }

    fn parameters(&self) -> Vec<(&'static str, Signal)> {
        let s = &self.file.sensors;
        let mut v = vec![
            Signal::parameter(
                "sensors.angle_noise_rad",
                "rad",
                "Encoder angle noise, standard deviation",
                s.angle_noise_rad,
            ),
            Signal::parameter(
                "sensors.rate_noise_radps",
                "rad/s",
                "Encoder rate noise, standard deviation",
                s.rate_noise_radps,
            ),
            Signal::parameter(
                "sensors.torque_noise_nm",
                "N.m",
                "Torque meter noise, standard deviation",
                s.torque_noise_nm,
            ),
            Signal::parameter(
                "physics.gravity_mps2",
                "m/s2",
                "Gravity",
                self.file.physics.gravity_mps2,
            ),
        ];
        if self.file.resistive.enabled {
            v.push(Signal::parameter(
                "resistive.scale",
                "",
                "Scale of the natural resistive torques (Table A-1)",
                self.file.resistive.scale,
            ));
        }
        v
    }

    fn run_external(&self, port: &mut dyn Port, keep_trace: bool) -> Result<RunOutput> {
        let starts = self.initial_forces().to_vec();
        self.run_with(
            Remote::new(port, OUTPUTS.len(), starts, read, command),
            keep_trace,
        )
    }
}
