//! A subject's leg as a planar 2-DOF chain (hip, knee) hanging from a fixed hip: its segment
//! parameters from the anthropometric tables, its URDF, its inverse dynamics, and the joint
//! torques of a relaxed or a walking human.
//!
//! # Conventions
//! Joint coordinates are **hip flexion** (the thigh's angle from the downward vertical,
//! positive with the knee forward of the hip, +x being the walking direction) and **knee
//! flexion** (thigh angle minus shank angle, positive flexed). The plane is x forward, y up.
//!
//! # The shank carries the foot
//! The chain has no ankle: the foot (strapped to a footplate in a gait trainer) is lumped into
//! the shank body with its centre of mass at the ankle and its own inertia added by the
//! parallel-axis theorem. (Its true centre is a few centimetres forward of and below the
//! ankle; that offset is left out.)
//!
//! # Dynamics (Lagrange, absolute angles)
//! With φ₁ = hip flexion, φ₂ = φ₁ − knee (the shank from vertical), L₁ the thigh's length,
//! cᵢ the centres of mass from the proximal joints, mᵢ, Iᵢ masses and central inertias:
//! M₁₁ = I₁ + m₁c₁² + m₂L₁², M₁₂ = m₂L₁c₂ cos(φ₁−φ₂), M₂₂ = I₂ + m₂c₂²,
//! Q₁ = M₁₁φ̈₁ + M₁₂φ̈₂ + m₂L₁c₂ sin(φ₁−φ₂) φ̇₂² + (m₁c₁ + m₂L₁) g sin φ₁,
//! Q₂ = M₁₂φ̈₁ + M₂₂φ̈₂ − m₂L₁c₂ sin(φ₁−φ₂) φ̇₁² + m₂c₂ g sin φ₂,
//! and by virtual work the joint torques are τ_knee = −Q₂, τ_hip = Q₁ + Q₂.

use super::anthropometry::{self, Segment, Sex};
use super::resistive::ResistiveParams;
use crate::error::Result;

/// A subject's leg.
#[derive(Clone, Debug, PartialEq)]
pub struct Leg {
    /// The thigh, hip to knee.
    pub thigh: Segment,
    /// The shank with the foot lumped in (mass, centre and inertia of both), knee to ankle.
    pub shank: Segment,
    /// Body mass, kg.
    pub body_mass_kg: f64,
    /// Stature, m.
    pub height_m: f64,
}

impl Leg {
    /// The leg of a subject of `mass_kg` and `height_m` (errors name `keys`: the scenario keys
    /// of the mass and the height, when outside the tables' range).
    pub fn of_subject(mass_kg: f64, height_m: f64, sex: Sex, keys: (&str, &str)) -> Result<Leg> {
        let seg = |name| anthropometry::segment(name, sex, mass_kg, height_m, keys);
        let (thigh, shank, foot) = (seg("Thigh")?, seg("Shank")?, seg("Foot")?);
        let m = shank.mass_kg + foot.mass_kg;
        let c = (shank.mass_kg * shank.com_m + foot.mass_kg * shank.length_m) / m;
        let inertia = shank.inertia_kgm2
            + shank.mass_kg * (shank.com_m - c).powi(2)
            + foot.inertia_kgm2
            + foot.mass_kg * (shank.length_m - c).powi(2);
        Ok(Leg {
            thigh,
            shank: Segment {
                length_m: shank.length_m,
                mass_kg: m,
                com_m: c,
                inertia_kgm2: inertia,
            },
            body_mass_kg: mass_kg,
            height_m,
        })
    }

    /// The leg as a URDF: a fixed root `human_pelvis`, the hip joint `human_hip` at `hip`
    /// (world x, y), links `human_thigh` and `human_shank` hanging straight down at zero, the
    /// knee joint `human_knee`, and a frame `human_<segment>_brace` on each segment `brace_m`
    /// (thigh, shank) from its proximal joint. Hip flexion turns counter-clockwise (axis
    /// 0 −1 0), knee flexion clockwise (0 1 0).
    pub fn urdf(&self, hip: [f64; 2], brace_m: [f64; 2]) -> String {
        self.urdf_suffixed(hip, brace_m, "")
    }

    /// [`Leg::urdf`] with every name (the robot's, its links', joints' and frames') ending in
    /// `suffix`: one leg of two in one world (`_right`, `_left`), whose names must differ.
    pub fn urdf_suffixed(&self, hip: [f64; 2], brace_m: [f64; 2], suffix: &str) -> String {
        let (t, s) = (&self.thigh, &self.shank);
        let inertial = |seg: &Segment| {
            format!(
                "<inertial><origin xyz=\"0 0 {:.9}\" rpy=\"0 0 0\"/><mass value=\"{:.9}\"/><inertia ixx=\"{i:.9e}\" ixy=\"0\" ixz=\"0\" iyy=\"{i:.9e}\" iyz=\"0\" izz=\"{i:.9e}\"/></inertial>",
                -seg.com_m,
                seg.mass_kg,
                i = seg.inertia_kgm2
            )
        };
        let frame = |name: &str, parent: &str, z: f64| {
            format!(
                "  <joint name=\"{name}{suffix}_joint\" type=\"fixed\"><parent link=\"{parent}{suffix}\"/><child link=\"{name}{suffix}\"/><origin xyz=\"0 0 {z:.9}\" rpy=\"0 0 0\"/></joint>\n  <link name=\"{name}{suffix}\"/>\n"
            )
        };
        format!(
            "<?xml version=\"1.0\"?>\n<!-- A {:.1} kg, {:.3} m subject's leg (de Leva 1996, Winter 2009), written by rehabsim -->\n<robot name=\"human_leg{suffix}\">\n  <link name=\"human_pelvis{suffix}\"/>\n  <joint name=\"human_hip{suffix}\" type=\"continuous\"><parent link=\"human_pelvis{suffix}\"/><child link=\"human_thigh{suffix}\"/><origin xyz=\"{:.9} 0 {:.9}\" rpy=\"0 0 0\"/><axis xyz=\"0 -1 0\"/></joint>\n  <link name=\"human_thigh{suffix}\">{}</link>\n  <joint name=\"human_knee{suffix}\" type=\"continuous\"><parent link=\"human_thigh{suffix}\"/><child link=\"human_shank{suffix}\"/><origin xyz=\"0 0 {:.9}\" rpy=\"0 0 0\"/><axis xyz=\"0 1 0\"/></joint>\n  <link name=\"human_shank{suffix}\">{}</link>\n{}{}</robot>\n",
            self.body_mass_kg,
            self.height_m,
            hip[0],
            hip[1],
            inertial(t),
            -t.length_m,
            inertial(s),
            frame("human_thigh_brace", "human_thigh", -brace_m[0]),
            frame("human_shank_brace", "human_shank", -brace_m[1]),
        )
    }

    /// Hip and knee torques (N·m, flexion positive) that give joint accelerations `qdd` at
    /// `q`, `qd` under gravity `g` (m/s², downward), with nothing else acting on the leg.
    pub fn inverse_dynamics(&self, q: [f64; 2], qd: [f64; 2], qdd: [f64; 2], g: f64) -> [f64; 2] {
        let (t, s) = (&self.thigh, &self.shank);
        let (p1, p2) = (q[0], q[0] - q[1]);
        let (w1, w2) = (qd[0], qd[0] - qd[1]);
        let (a1, a2) = (qdd[0], qdd[0] - qdd[1]);
        let (l1, c1, c2, m1, m2) = (t.length_m, t.com_m, s.com_m, t.mass_kg, s.mass_kg);
        let (sn, cs) = (p1 - p2).sin_cos();
        let m11 = t.inertia_kgm2 + m1 * c1 * c1 + m2 * l1 * l1;
        let m12 = m2 * l1 * c2 * cs;
        let m22 = s.inertia_kgm2 + m2 * c2 * c2;
        let q1 =
            m11 * a1 + m12 * a2 + m2 * l1 * c2 * sn * w2 * w2 + (m1 * c1 + m2 * l1) * g * p1.sin();
        let q2 = m12 * a1 + m22 * a2 - m2 * l1 * c2 * sn * w1 * w1 + m2 * c2 * g * p2.sin();
        [q1 + q2, -q2]
    }

    /// Kinetic and gravitational potential energy (J, zero height at the hip).
    pub fn energy(&self, q: [f64; 2], qd: [f64; 2], g: f64) -> (f64, f64) {
        let (t, s) = (&self.thigh, &self.shank);
        let (p1, p2) = (q[0], q[0] - q[1]);
        let (w1, w2) = (qd[0], qd[0] - qd[1]);
        let (l1, c1, c2, m1, m2) = (t.length_m, t.com_m, s.com_m, t.mass_kg, s.mass_kg);
        let ke = 0.5 * (t.inertia_kgm2 + m1 * c1 * c1 + m2 * l1 * l1) * w1 * w1
            + m2 * l1 * c2 * (p1 - p2).cos() * w1 * w2
            + 0.5 * (s.inertia_kgm2 + m2 * c2 * c2) * w2 * w2;
        let pe = -g * ((m1 * c1 + m2 * l1) * p1.cos() + m2 * c2 * p2.cos());
        (ke, pe)
    }
}

/// Appendix A's natural resistive torques in this module's convention. Appendix A measures
/// θ₁ from the downward vertical with flexion negative (its hip band is −80° to 10°) and θ₂ as
/// knee flexion (0° to 110°), so θ₁ = −hip flexion, θ₂ = knee flexion, and its hip torque
/// changes sign back.
pub fn resistive_torques(p: &ResistiveParams, q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
    let t = p.torques(&[-q[0], q[1]], &[-qd[0], qd[1]]);
    [-t[0], t[1]]
}

/// A periodic curve as a Fourier series in the phase (fraction of the cycle), with its first
/// two derivatives: the walking human's smooth reference (the gait table's linear
/// interpolation has no usable second derivative).
#[derive(Clone, Debug, PartialEq)]
pub struct Periodic {
    /// Mean.
    pub a0: f64,
    /// Cosine and sine coefficients of harmonics 1..=n.
    pub ab: Vec<(f64, f64)>,
}

impl Periodic {
    /// The least-squares fit of `harmonics` harmonics to samples evenly spread over a cycle
    /// (`values[i]` at phase `i / n`): for even spacing, the discrete Fourier coefficients.
    pub fn fit(values: &[f64], harmonics: usize) -> Periodic {
        let n = values.len() as f64;
        let a0 = values.iter().sum::<f64>() / n;
        let ab = (1..=harmonics)
            .map(|k| {
                values
                    .iter()
                    .enumerate()
                    .fold((0.0, 0.0), |(a, b), (i, &v)| {
                        let w = std::f64::consts::TAU * k as f64 * i as f64 / n;
                        (a + 2.0 * v * w.cos() / n, b + 2.0 * v * w.sin() / n)
                    })
            })
            .collect();
        Periodic { a0, ab }
    }

    /// Value, d/dphase and d²/dphase² at `phase` (fraction of the cycle). The harmonics'
    /// sines and cosines come from the first by the angle-addition recurrence (one `sin_cos`
    /// per call: this runs every physics step).
    pub fn at(&self, phase: f64) -> [f64; 3] {
        let mut out = [self.a0, 0.0, 0.0];
        let (s1, c1) = (std::f64::consts::TAU * phase).sin_cos();
        let (mut s, mut c) = (s1, c1);
        for (k, &(a, b)) in self.ab.iter().enumerate() {
            let w = std::f64::consts::TAU * (k + 1) as f64;
            out[0] += a * c + b * s;
            out[1] += w * (-a * s + b * c);
            out[2] -= w * w * (a * c + b * s);
            (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
        }
        out
    }
}

/// A walking human's hip and knee torques: phase-locked to the gait cycle it is moved
/// through, it follows a reference by computed torque on its own body (its inverse dynamics
/// at the state it feels with the reference's acceleration, cancelling the resistance it
/// feels, plus a PD on the error from the reference), scaled by its effort, on top of the
/// natural resistive torques that are always there. Effort 0 is relaxed (only the resistive
/// torques); 1 carries the leg itself.
#[derive(Clone, Debug, PartialEq)]
pub struct Walker {
    /// The leg.
    pub leg: Leg,
    /// Hip and knee references over the cycle, rad.
    pub reference: [Periodic; 2],
    /// Stiffness of the human's tracking, N·m/rad.
    pub kp_nm_per_rad: f64,
    /// Its damping, N·m·s/rad.
    pub kd_nms_per_rad: f64,
    /// The resistive torques (Appendix A).
    pub resistive: ResistiveParams,
    /// Gravity, m/s².
    pub g_mps2: f64,
}

impl Walker {
    /// Joint torques (N·m) at joint state `q`, `qd` when the cycle is at `phase` (fraction)
    /// advancing at `phase_rate` (cycles per second), with `effort` in [0, 1].
    pub fn torques(
        &self,
        q: [f64; 2],
        qd: [f64; 2],
        phase: f64,
        phase_rate: f64,
        effort: f64,
    ) -> [f64; 2] {
        let passive = resistive_torques(&self.resistive, q, qd);
        if effort == 0.0 {
            return passive;
        }
        let r = self.reference.each_ref().map(|p| p.at(phase));
        let qr = [r[0][0], r[1][0]];
        let qdr = [r[0][1] * phase_rate, r[1][1] * phase_rate];
        let qddr = [
            r[0][2] * phase_rate * phase_rate,
            r[1][2] * phase_rate * phase_rate,
        ];
        // Computed torque on the human's own body: its dynamics at the state it feels with
        // the reference's acceleration, cancelling the resistance it feels, a PD on the error.
        let id = self.leg.inverse_dynamics(q, qd, qddr, self.g_mps2);
        let mut out = passive;
        for j in 0..2 {
            out[j] += effort
                * (id[j] - passive[j]
                    + self.kp_nm_per_rad * (qr[j] - q[j])
                    + self.kd_nms_per_rad * (qdr[j] - qd[j]));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg() -> Leg {
        Leg::of_subject(75.0, 1.75, Sex::Male, ("m", "h")).unwrap()
    }

    #[test]
    fn the_foot_is_lumped_at_the_ankle_and_the_mass_adds_up() {
        let l = leg();
        let k = ("m", "h");
        let s = anthropometry::segment("Shank", Sex::Male, 75.0, 1.75, k).unwrap();
        let f = anthropometry::segment("Foot", Sex::Male, 75.0, 1.75, k).unwrap();
        assert!((l.shank.mass_kg - s.mass_kg - f.mass_kg).abs() < 1e-12);
        let moment = l.shank.mass_kg * l.shank.com_m;
        assert!((moment - s.mass_kg * s.com_m - f.mass_kg * s.length_m).abs() < 1e-12);
        assert!(l.shank.com_m > s.com_m && l.shank.inertia_kgm2 > s.inertia_kgm2);
    }

    #[test]
    fn inverse_dynamics_is_the_energy_rate() {
        // Power of the joint torques = d(KE + PE)/dt along any motion.
        let l = leg();
        let g = 9.81;
        let traj = |t: f64| {
            (
                [0.4 * (2.0 * t).sin(), 0.6 + 0.5 * (3.0 * t).cos()],
                [0.8 * (2.0 * t).cos(), -1.5 * (3.0 * t).sin()],
                [-1.6 * (2.0 * t).sin(), -4.5 * (3.0 * t).cos()],
            )
        };
        for t in [0.0, 0.3, 1.1, 2.0] {
            let (q, qd, qdd) = traj(t);
            let tau = l.inverse_dynamics(q, qd, qdd, g);
            let power = tau[0] * qd[0] + tau[1] * qd[1];
            let h = 1e-6;
            let e = |t| {
                let (q, qd, _) = traj(t);
                let (k, p) = l.energy(q, qd, g);
                k + p
            };
            let rate = (e(t + h) - e(t - h)) / (2.0 * h);
            assert!(
                (power - rate).abs() < 1e-5 * (1.0 + rate.abs()),
                "{power} {rate}"
            );
        }
        // Hanging still: no torque; held horizontal: the static moment.
        assert_eq!(
            l.inverse_dynamics([0.0; 2], [0.0; 2], [0.0; 2], g),
            [0.0, 0.0]
        );
        let h = l.inverse_dynamics([std::f64::consts::FRAC_PI_2, 0.0], [0.0; 2], [0.0; 2], g);
        let moment = g
            * (l.thigh.mass_kg * l.thigh.com_m
                + l.shank.mass_kg * (l.thigh.length_m + l.shank.com_m));
        assert!((h[0] - moment).abs() < 1e-9, "{h:?} {moment}");
    }

    #[test]
    fn a_fourier_fit_reproduces_a_band_limited_curve_and_its_derivatives() {
        let f = |p: f64| {
            0.3 + 0.2 * (std::f64::consts::TAU * p).cos()
                - 0.1 * (std::f64::consts::TAU * 3.0 * p).sin()
        };
        let v: Vec<f64> = (0..100).map(|i| f(i as f64 / 100.0)).collect();
        let fit = Periodic::fit(&v, 8);
        for p in [0.0, 0.137, 0.5, 0.93] {
            let [x, d, dd] = fit.at(p);
            let h = 1e-5;
            assert!((x - f(p)).abs() < 1e-12);
            assert!((d - (f(p + h) - f(p - h)) / (2.0 * h)).abs() < 1e-6);
            assert!((dd - (f(p + h) - 2.0 * f(p) + f(p - h)) / (h * h)).abs() < 1e-2);
        }
    }

    #[test]
    fn the_resistive_torques_resist_hip_extension_past_ten_degrees() {
        let p = ResistiveParams::paper();
        // Hip extended 15° (flexion −15°): App. A's θ₁ = +15° > θ_H = 10°, a flexing torque.
        let t = resistive_torques(&p, [-15f64.to_radians(), 0.3], [0.0, 0.0]);
        assert!(t[0] > 0.0 && t[1] == 0.0, "{t:?}");
        assert_eq!(resistive_torques(&p, [0.3, 0.5], [1.0, 1.0]), [0.0, 0.0]);
    }
}
