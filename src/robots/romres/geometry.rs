//! ROMRES's planar geometry (Fig. 2): the limb about its joint, two pulleys on elevators X
//! apart, the cables from the pulleys to the splint. The paper's model of it, point pulleys
//! (Eqs. 1–3), which the controller uses; the physics has the cables wound on pulleys of
//! their own radius.
//!
//! Coordinates: the limb joint at the origin, x towards pulley 2, y up; θ from +x,
//! counter-clockwise (60°–120°: the limb points up, between the pulleys). Pulley 1 stands at
//! x = Z − X, pulley 2 at x = Z, each at the height of its elevator H_i above that elevator's
//! zero, which lies `zero_above_joint_m[i]` above the limb joint. The splint is at
//! L(cos θ, sin θ).
//!
//! # Where the printed equations disagree with the geometry
//! - (25)–(26): the height that makes a cable perpendicular to the limb is where the limb's
//!   normal through the splint meets the pulley's vertical: H₁ = L sin θ + (X − Z + L cos θ)
//!   cot θ and H₂ = L sin θ − (Z − L cos θ) cot θ. The printed forms have tan(π − θ) = −tan θ
//!   where −cot θ = tan(π/2 + θ) belongs: at θ = 90° (a vertical limb, horizontal cables at the
//!   splint's height) they diverge. [`Geometry::printed_height`] keeps them as printed for the
//!   check in `validate`.
//! - (1): ψ₁ r = ℓ₁ as printed, but in Table B.1 Ψ₁ grows as cable 1 shortens (it counts the
//!   cable wound in); (2) holds as printed, Ψ₂ paying cable 2 out. Both hold up to an offset
//!   (the cable already on the pulley at Ψ = 0). Here ψ₁ winds and ψ₂ pays out, as in Table B.1,
//!   so that both grow with θ.

/// The geometry of one ROMRES set-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// L: joint to splint, m.
    pub limb_length_m: f64,
    /// X: horizontal distance between the pulleys, m.
    pub pulley_spacing_m: f64,
    /// Z: horizontal distance from the limb joint to pulley 2, m.
    pub z_m: f64,
    /// How far each elevator's zero (H = 0) lies above the limb joint, m.
    pub zero_above_joint_m: [f64; 2],
    /// Effective winding radius of each pulley, m.
    pub pulley_radius_m: [f64; 2],
}

/// Cable 1 is wound in as ψ₁ grows (+1), cable 2 paid out as ψ₂ grows (−1): ℓᵢ = Cᵢ − wᵢ rᵢ ψᵢ.
pub const WIND: [f64; 2] = [1.0, -1.0];

impl Geometry {
    /// The splint, m.
    pub fn splint(&self, theta: f64) -> [f64; 2] {
        let l = self.limb_length_m;
        [l * theta.cos(), l * theta.sin()]
    }

    /// Pulley `i`'s centre at elevator height `h` (m), m.
    pub fn pulley(&self, i: usize, h: f64) -> [f64; 2] {
        let x = if i == 0 {
            self.z_m - self.pulley_spacing_m
        } else {
            self.z_m
        };
        [x, h + self.zero_above_joint_m[i]]
    }

    /// Unit vector from the splint towards pulley `i`, and the distance (the cable's length
    /// in Eqs. 1–2), m.
    pub fn cable(&self, i: usize, theta: f64, h: f64) -> ([f64; 2], f64) {
        let s = self.splint(theta);
        let p = self.pulley(i, h);
        let (dx, dy) = (p[0] - s[0], p[1] - s[1]);
        let d = dx.hypot(dy);
        ([dx / d, dy / d], d)
    }

    /// ℓᵢ (Eqs. 1–2, point pulleys), m.
    pub fn cable_length(&self, i: usize, theta: f64, h: f64) -> f64 {
        self.cable(i, theta, h).1
    }

    /// (∂ℓᵢ/∂θ, ∂ℓᵢ/∂Hᵢ), m/rad and m/m.
    pub fn cable_partials(&self, i: usize, theta: f64, h: f64) -> (f64, f64) {
        let (u, _) = self.cable(i, theta, h);
        let l = self.limb_length_m;
        // The splint moves along L(−sin θ, cos θ) per radian; the pulley straight up.
        let ds = [-l * theta.sin(), l * theta.cos()];
        (-(u[0] * ds[0] + u[1] * ds[1]), u[1])
    }

    /// The angle between cable `i` and the limb's normal at the splint (αᵢ of Fig. 2), rad.
    pub fn angle_to_normal(&self, i: usize, theta: f64, h: f64) -> f64 {
        let (u, _) = self.cable(i, theta, h);
        let n = [-theta.sin(), theta.cos()];
        // Cable 1 pulls along +n, cable 2 along −n when perpendicular.
        let c = (u[0] * n[0] + u[1] * n[1]) * if i == 0 { 1.0 } else { -1.0 };
        c.clamp(-1.0, 1.0).acos()
    }

    /// The elevator height (above its zero) that makes cable `i` perpendicular to the limb at
    /// angle θ: where the limb's normal through the splint meets the pulley's vertical, m.
    pub fn perpendicular_height(&self, i: usize, theta: f64) -> f64 {
        let (l, x, z) = (self.limb_length_m, self.pulley_spacing_m, self.z_m);
        let cot = theta.cos() / theta.sin();
        let above_joint = if i == 0 {
            l * theta.sin() + (x - z + l * theta.cos()) * cot
        } else {
            l * theta.sin() - (z - l * theta.cos()) * cot
        };
        above_joint - self.zero_above_joint_m[i]
    }

    /// Eqs. (25)–(26) as printed (with tan(π − θ)), above the elevator's zero, m.
    pub fn printed_height(&self, i: usize, theta: f64) -> f64 {
        let (l, x, z) = (self.limb_length_m, self.pulley_spacing_m, self.z_m);
        let t = (std::f64::consts::PI - theta).tan();
        let above_joint = if i == 0 {
            l * theta.sin() + (x - z + l * theta.cos()) * t
        } else {
            l * theta.sin() + (z - l * theta.cos()) * t
        };
        above_joint - self.zero_above_joint_m[i]
    }

    /// The Jacobian (3) of pulley `i`: θ̇ = J₁ ψ̇ᵢ + J₂ Ḣᵢ, from ℓᵢ(θ, Hᵢ) = Cᵢ − wᵢ rᵢ ψᵢ.
    pub fn jacobian(&self, i: usize, theta: f64, h: f64) -> [f64; 2] {
        let (dl_dth, dl_dh) = self.cable_partials(i, theta, h);
        [-WIND[i] * self.pulley_radius_m[i] / dl_dth, -dl_dh / dl_dth]
    }

    /// ψ̇ᵢ that moves the limb at θ̇ = `limb_rate` with the elevator still, rad/s.
    pub fn pulley_rate(&self, i: usize, theta: f64, h: f64, limb_rate: f64) -> f64 {
        limb_rate / self.jacobian(i, theta, h)[0]
    }

    /// Eq. (21): ψ̇ᵢ,comp = −Ḣᵢ J₂/J₁, the pulley rate that keeps the limb still while the
    /// elevator moves at `elevator_rate`, rad/s.
    pub fn compensation_rate(&self, i: usize, theta: f64, h: f64, elevator_rate: f64) -> f64 {
        let j = self.jacobian(i, theta, h);
        -elevator_rate * j[1] / j[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g() -> Geometry {
        Geometry {
            limb_length_m: 0.46,
            pulley_spacing_m: 2.53,
            z_m: 1.72,
            zero_above_joint_m: [0.2, 0.18],
            pulley_radius_m: [0.008, 0.01],
        }
    }

    #[test]
    fn the_perpendicular_height_makes_the_cable_perpendicular_and_the_printed_one_does_not() {
        let g = g();
        for deg in [62.0f64, 75.0, 90.0, 104.0, 118.0] {
            let th = deg.to_radians();
            for i in 0..2 {
                let h = g.perpendicular_height(i, th);
                assert!(g.angle_to_normal(i, th, h) < 1e-6, "{deg} {i}");
                if (deg - 90.0).abs() > 1.0 {
                    let printed = g.printed_height(i, th);
                    assert!(g.angle_to_normal(i, th, printed) > 0.05, "{deg} {i}");
                }
            }
        }
        // A vertical limb: horizontal cables at the splint's height.
        let h = g.perpendicular_height(1, 90f64.to_radians());
        assert!((h + 0.18 - 0.46).abs() < 1e-12);
    }

    #[test]
    fn the_jacobian_and_the_compensation_agree_with_finite_differences_of_the_length() {
        let g = g();
        let (th, h) = (80f64.to_radians(), 0.4);
        for i in 0..2 {
            let e = 1e-7;
            let dth = (g.cable_length(i, th + e, h) - g.cable_length(i, th - e, h)) / (2.0 * e);
            let dh = (g.cable_length(i, th, h + e) - g.cable_length(i, th, h - e)) / (2.0 * e);
            let (a, b) = g.cable_partials(i, th, h);
            assert!((a - dth).abs() < 1e-7 && (b - dh).abs() < 1e-7);
            // Moving the elevator by dh with the pulley compensating keeps ℓ - as (1)-(2) need.
            let psi_dot = g.compensation_rate(i, th, h, 1.0);
            let dl = dh * 1.0 + WIND[i] * g.pulley_radius_m[i] * psi_dot;
            assert!(dl.abs() < 1e-9, "{i}: {dl}");
        }
        // Both pulleys turn forwards as the limb flexes (ψ₁ winds in, ψ₂ pays out).
        assert!(g.pulley_rate(0, th, 0.5, 0.01) > 0.0 && g.pulley_rate(1, th, 0.3, 0.01) > 0.0);
    }
}
