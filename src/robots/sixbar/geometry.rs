//! The Stephenson III six-bar's geometry (the paper's Fig. 2): ground pivots A, B and the hip
//! G (the origin); crank AD; rocker BC; ternary coupler CDE (the four-bar A-D-C-B's coupler,
//! E its coupler point); thigh link GH; ternary shank link HEK with the ankle at K.
//!
//! Sagittal plane, x forward (the walking direction), y up, metres and radians. The position
//! analysis is two dyads: C on D and B, then H on G and E. Its first and second kinematic
//! coefficients (d/dθ and d²/dθ² of every point, θ the crank angle) come from differentiating
//! the dyads' length constraints, not from finite differences: they give the reduced inertia
//! I(θ), its slope and the gravity torque of the 1-DOF model.

use crate::linkage::{dyad, transmission_angle};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// A point.
pub type P2 = [f64; 2];

/// The linkage's dimensions and assembly: what the synthesis chooses and the URDF holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Design {
    /// Crank pivot A (m, hip frame).
    pub a: P2,
    /// Rocker pivot B (m).
    pub b: P2,
    /// Crank |AD| (m).
    pub crank_m: f64,
    /// Coupler side |DC| (m).
    pub coupler_m: f64,
    /// Rocker |BC| (m).
    pub rocker_m: f64,
    /// E in the coupler's frame: origin D, first axis along D → C (m).
    pub e_in_coupler: P2,
    /// Thigh link |GH| (m).
    pub thigh_m: f64,
    /// Shank side |HE| (m).
    pub shank_he_m: f64,
    /// Shank |HK| (m): the ankle's distance from the knee.
    pub shank_hk_m: f64,
    /// Angle from H → E to H → K (rad, counter-clockwise positive).
    pub ankle_offset_rad: f64,
    /// Crank angle of AD from +x at 0 % of the gait cycle (rad).
    pub crank_at_heel_strike_rad: f64,
    /// +1: the crank turns counter-clockwise as the gait cycle advances; −1 clockwise.
    pub crank_direction: f64,
    /// Assembly branch of C (the side of D → B it lies on, ±1).
    pub branch_c: f64,
    /// Assembly branch of H (the side of G → E it lies on, ±1).
    pub branch_h: f64,
}

/// Every joint's position at one crank angle (m).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Crank pivot.
    pub a: P2,
    /// Rocker pivot.
    pub b: P2,
    /// Hip.
    pub g: P2,
    /// Crank pin.
    pub d: P2,
    /// Coupler–rocker pin.
    pub c: P2,
    /// Coupler–shank pin.
    pub e: P2,
    /// Knee.
    pub h: P2,
    /// Ankle.
    pub k: P2,
}

/// The moving links, in the order the 1-DOF model and the URDF list them.
pub const LINKS: [&str; 5] = ["crank", "coupler", "rocker", "thigh", "shank"];

impl Pose {
    /// Each moving link's pins, first the one its angle is measured from (as [`LINKS`]).
    pub fn link_pins(&self) -> [Vec<P2>; 5] {
        [
            vec![self.a, self.d],
            vec![self.d, self.c, self.e],
            vec![self.b, self.c],
            vec![self.g, self.h],
            vec![self.h, self.e, self.k],
        ]
    }
}

/// A pose with its first and second derivatives with respect to the crank angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Positions.
    pub x: Pose,
    /// d/dθ of every point (m/rad).
    pub dx: Pose,
    /// d²/dθ² of every point (m/rad²).
    pub ddx: Pose,
}

fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}
fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
fn cross(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
fn rot(v: P2, angle: f64) -> P2 {
    let (s, c) = angle.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// Angle of p → q from "straight down", positive towards +x: a segment's angle from vertical
/// as gait analysis measures it (thigh flexion +; a shank swung forward +).
pub fn angle_from_vertical(p: P2, q: P2) -> f64 {
    let v = sub(q, p);
    v[0].atan2(-v[1])
}

/// Derivatives of a dyad's pin P (|P − p| = lp, |P − q| = lq) from its ends' derivatives:
/// differentiating the two length constraints gives (P − p)·(P′ − p′) = 0 and, once more,
/// (P − p)·(P″ − p″) + |P′ − p′|² = 0 (the same for q); a 2×2 solve each time.
fn dyad_rates(pin: P2, p: [P2; 3], q: [P2; 3]) -> (P2, P2) {
    let (u, v) = (sub(pin, p[0]), sub(pin, q[0]));
    let det = cross(u, v);
    let solve = |r1: f64, r2: f64| [(r1 * v[1] - r2 * u[1]) / det, (u[0] * r2 - v[0] * r1) / det];
    let d = solve(dot(u, p[1]), dot(v, q[1]));
    let (du, dv) = (sub(d, p[1]), sub(d, q[1]));
    let dd = solve(dot(u, p[2]) - dot(du, du), dot(v, q[2]) - dot(dv, dv));
    (d, dd)
}

/// A point fixed on a link through `p0`, `p1` (its local coordinates along p0 → p1 and
/// across), with the link's point derivatives: position, first and second derivative.
pub fn on_link(local: P2, p0: [P2; 3], p1: [P2; 3]) -> [P2; 3] {
    let r = sub(p1[0], p0[0]);
    let phi = r[1].atan2(r[0]);
    let l2 = dot(r, r);
    let (dr, ddr) = (sub(p1[1], p0[1]), sub(p1[2], p0[2]));
    let w = cross(r, dr) / l2;
    let al = cross(r, ddr) / l2;
    let s = rot(local, phi);
    let x = [p0[0][0] + s[0], p0[0][1] + s[1]];
    let dx = [p0[1][0] - w * s[1], p0[1][1] + w * s[0]];
    let ddx = [
        p0[2][0] - al * s[1] - w * w * s[0],
        p0[2][1] + al * s[0] - w * w * s[1],
    ];
    [x, dx, ddx]
}

impl Design {
    /// The crank angle at a fraction of the gait cycle (0 at heel strike, 1 one stride later).
    pub fn crank_angle(&self, gait_fraction: f64) -> f64 {
        self.crank_at_heel_strike_rad + self.crank_direction * TAU * gait_fraction
    }

    /// The gait fraction in [0, 1) at a crank angle.
    pub fn gait_fraction(&self, crank_rad: f64) -> f64 {
        ((crank_rad - self.crank_at_heel_strike_rad) * self.crank_direction / TAU).rem_euclid(1.0)
    }

    /// Every joint at crank angle θ, with d/dθ and d²/dθ²; `None` where a dyad cannot
    /// assemble.
    pub fn kinematics(&self, theta: f64) -> Option<Kinematics> {
        let zero = [0.0, 0.0];
        let fixed = |p: P2| [p, zero, zero];
        let (s, c) = theta.sin_cos();
        let d = [
            [self.a[0] + self.crank_m * c, self.a[1] + self.crank_m * s],
            [-self.crank_m * s, self.crank_m * c],
            [-self.crank_m * c, -self.crank_m * s],
        ];
        let b = fixed(self.b);
        let cx = dyad(d[0], self.coupler_m, b[0], self.rocker_m, self.branch_c)?;
        let (dc, ddc) = dyad_rates(cx, d, b);
        let cp = [cx, dc, ddc];
        let e = on_link(self.e_in_coupler, d, cp);
        let g = fixed([0.0, 0.0]);
        let hx = dyad(g[0], self.thigh_m, e[0], self.shank_he_m, self.branch_h)?;
        let (dh, ddh) = dyad_rates(hx, g, e);
        let h = [hx, dh, ddh];
        let k = on_link(rot([self.shank_hk_m, 0.0], self.ankle_offset_rad), h, e);
        let pick = |i: usize| Pose {
            a: [self.a, zero, zero][i],
            b: b[i],
            g: g[i],
            d: d[i],
            c: cp[i],
            e: e[i],
            h: h[i],
            k: k[i],
        };
        Some(Kinematics {
            x: pick(0),
            dx: pick(1),
            ddx: pick(2),
        })
    }

    /// Every joint at crank angle θ (positions only: the synthesis' inner loop).
    pub fn pose(&self, theta: f64) -> Option<Pose> {
        let (s, c) = theta.sin_cos();
        let d = [self.a[0] + self.crank_m * c, self.a[1] + self.crank_m * s];
        let cp = dyad(d, self.coupler_m, self.b, self.rocker_m, self.branch_c)?;
        let u = sub(cp, d);
        let phi = u[1].atan2(u[0]);
        let e = rot(self.e_in_coupler, phi);
        let e = [d[0] + e[0], d[1] + e[1]];
        let h = dyad([0.0, 0.0], self.thigh_m, e, self.shank_he_m, self.branch_h)?;
        let v = sub(e, h);
        let k = rot(
            [self.shank_hk_m, 0.0],
            self.ankle_offset_rad + v[1].atan2(v[0]),
        );
        Some(Pose {
            a: self.a,
            b: self.b,
            g: [0.0, 0.0],
            d,
            c: cp,
            e,
            h,
            k: [h[0] + k[0], h[1] + k[1]],
        })
    }

    /// The transmission angles (rad) at C (between CD and CB) and at H (between HG and HE).
    pub fn transmission(pose: &Pose) -> [f64; 2] {
        [
            transmission_angle(pose.d, pose.c, pose.b),
            transmission_angle(pose.g, pose.h, pose.e),
        ]
    }

    /// The thigh angle from vertical (GH; flexion +) and the knee flexion (thigh minus the
    /// shank's angle from vertical, H → K), rad.
    pub fn leg_angles(pose: &Pose) -> (f64, f64) {
        let thigh = angle_from_vertical(pose.g, pose.h);
        let shank = angle_from_vertical(pose.h, pose.k);
        let knee = thigh - shank;
        (
            thigh,
            (knee + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-made design that assembles over the whole turn.
    pub(crate) fn sample() -> Design {
        Design {
            a: [0.12, 0.08],
            b: [0.40, -0.05],
            crank_m: 0.06,
            coupler_m: 0.35,
            rocker_m: 0.30,
            e_in_coupler: [0.20, -0.25],
            thigh_m: 0.42,
            shank_he_m: 0.20,
            shank_hk_m: 0.43,
            ankle_offset_rad: 0.3,
            crank_at_heel_strike_rad: 0.4,
            crank_direction: -1.0,
            branch_c: 1.0,
            branch_h: 1.0,
        }
    }

    fn dist(a: P2, b: P2) -> f64 {
        (a[0] - b[0]).hypot(a[1] - b[1])
    }

    #[test]
    fn both_loops_close_over_the_whole_turn_and_the_rates_match_differences() {
        let d = sample();
        let mut worst = 0.0f64;
        let (mut rate_err, mut acc_err) = (0.0f64, 0.0f64);
        let h = 1e-5;
        for i in 0..720 {
            let th = TAU * i as f64 / 720.0;
            let k = d.kinematics(th).expect("assembles");
            let p = k.x;
            for (x, y, l) in [
                (p.a, p.d, d.crank_m),
                (p.d, p.c, d.coupler_m),
                (p.b, p.c, d.rocker_m),
                (p.g, p.h, d.thigh_m),
                (p.h, p.e, d.shank_he_m),
                (p.h, p.k, d.shank_hk_m),
            ] {
                worst = worst.max((dist(x, y) - l).abs());
            }
            let (lo, hi) = (d.pose(th - h).unwrap(), d.pose(th + h).unwrap());
            for (f, (l, u), (dd, x)) in [
                (k.dx.e, (lo.e, hi.e), (k.ddx.e, p.e)),
                (k.dx.h, (lo.h, hi.h), (k.ddx.h, p.h)),
                (k.dx.k, (lo.k, hi.k), (k.ddx.k, p.k)),
            ] {
                for j in 0..2 {
                    rate_err = rate_err.max((f[j] - (u[j] - l[j]) / (2.0 * h)).abs());
                    let fd2 = (u[j] - 2.0 * x[j] + l[j]) / (h * h);
                    acc_err = acc_err.max((dd[j] - fd2).abs());
                }
            }
        }
        assert!(worst < 1e-12, "{worst}");
        assert!(rate_err < 1e-8, "{rate_err}");
        assert!(acc_err < 1e-4, "{acc_err}");
    }

    #[test]
    fn the_positions_only_pose_is_the_kinematics_pose() {
        let d = sample();
        for i in 0..100 {
            let th = 0.0628 * i as f64;
            let (a, b) = (d.pose(th).unwrap(), d.kinematics(th).unwrap().x);
            for (p, q) in a
                .link_pins()
                .iter()
                .flatten()
                .zip(b.link_pins().iter().flatten())
            {
                assert!(dist(*p, *q) < 1e-14, "{th}: {p:?} {q:?}");
            }
        }
    }

    #[test]
    fn gait_fraction_inverts_crank_angle() {
        let d = sample();
        for f in [0.0, 0.25, 0.731] {
            assert!((d.gait_fraction(d.crank_angle(f)) - f).abs() < 1e-12);
        }
    }
}
