//! Natural resistive joint torques, Appendix A, Eqs. –(A-6), Tables.
//!
//! Outside the pain-threshold band of an angle the joint stiffens and damps exponentially.
//!
//! # Where the printed equations disagree, and what is implemented
//! - –(A-5): the upper branches read "θⱼ < θⱼ"; they apply when θ > θ_H.
//! - the upper branches normalise by θ_max j − θ_H j; the angle is θ₃, so
//!   θ_max 3 − θ_H 3 is used.
//! - as printed, the damping coefficient is −C·exp(·)(θ − θ_thr), which is positive
//!   below θ_L but **negative** above θ_H, i.e. the upper branch would inject energy. A resistive
//!   torque must dissipate, so the coefficient is C·exp(·)|θ − θ_thr| on both sides (the lower
//!   branch as printed).

use serde::Deserialize;

/// One side (lower or upper) of a threshold: stiffness, damping and exponent.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Side {
    /// Stiffness at the threshold, N·m/rad.
    pub k: f64,
    /// Damping coefficient scale, N·m·s/rad².
    pub c: f64,
    /// Exponent a.
    pub a: f64,
}

/// Table. Angles in rad.
#[derive(Clone, Debug, PartialEq)]
pub struct ResistiveParams {
    /// Per joint j (hip, knee): its own angle's lower and upper sides (K_pL, C_pL, a_pL; K_pH…).
    pub own: [[Side; 2]; 2],
    /// Per joint j: the absolute shank angle's lower and upper sides (K_sL, C_sL, a_sL; K_sH…).
    pub shank: [[Side; 2]; 2],
    /// θ_min for (θ₁, θ₂, θ₃), rad.
    pub theta_min: [f64; 3],
    /// θ_L (lower pain threshold), rad.
    pub theta_low: [f64; 3],
    /// θ_H (upper pain threshold), rad.
    pub theta_high: [f64; 3],
    /// θ_max, rad.
    pub theta_max: [f64; 3],
}

impl ResistiveParams {
    /// The paper's values (Tables ).
    pub fn paper() -> Self {
        let s = |k: f64, a: f64| Side { k, c: k, a };
        let d = |x: f64| x.to_radians();
        Self {
            own: [[s(1e-3, 4.0), s(1e-3, 4.0)], [s(1e-2, 4.5), s(1e-2, 4.5)]],
            shank: [[s(1e-3, 4.0), s(1e-3, 4.0)], [s(1e-3, 4.0), s(1e-3, 4.0)]],
            theta_min: [d(-90.0), d(-5.0), d(-60.0)],
            theta_low: [d(-80.0), d(0.0), d(-45.0)],
            theta_high: [d(10.0), d(110.0), d(100.0)],
            theta_max: [d(20.0), d(120.0), d(120.0)],
        }
    }

    /// Scales every stiffness and damping coefficient by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        let mut p = self.clone();
        for side in p.own.iter_mut().chain(p.shank.iter_mut()).flatten() {
            side.k *= factor;
            side.c *= factor;
        }
        p
    }

    /// These coefficients with every stiffness and damping scaled by `1 + eᵢ`, each relative
    /// error eᵢ from `draw` (App. A's tolerance of the estimates of ).
    pub fn perturbed(&self, mut draw: impl FnMut() -> f64) -> Self {
        let mut p = self.clone();
        for side in p.own.iter_mut().chain(p.shank.iter_mut()).flatten() {
            side.k *= 1.0 + draw();
            side.c *= 1.0 + draw();
        }
        p
    }

    /// (stiffness torque, damping coefficient) for angle `x` against thresholds of angle `a`.
    fn branch(&self, sides: &[Side; 2], a: usize, x: f64) -> (f64, f64) {
        let (lo, hi) = (self.theta_low[a], self.theta_high[a]);
        let (side, thr, span) = if x < lo {
            (&sides[0], lo, self.theta_min[a] - lo)
        } else if x > hi {
            (&sides[1], hi, self.theta_max[a] - hi)
        } else {
            return (0.0, 0.0);
        };
        let r = (x - thr) / span;
        let grow = (side.a * r * r).exp();
        (-side.k * grow * (x - thr), side.c * grow * (x - thr).abs())
    }

    /// τ_m = (τ_m1, τ_m2) of at joint angles `q` and rates `qd`, N·m.
    pub fn torques(&self, q: &[f64; 2], qd: &[f64; 2]) -> [f64; 2] {
        let t3 = q[0] + q[1];
        let td3 = qd[0] + qd[1];
        let mut out = [0.0; 2];
        for (j, o) in out.iter_mut().enumerate() {
            let (k_own, c_own) = self.branch(&self.own[j], j, q[j]);
            let (k_sh, c_sh) = self.branch(&self.shank[j], 2, t3);
            *o = k_own + k_sh - c_own * qd[j] - c_sh * td3;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_inside_the_band_and_restoring_outside() {
        let p = ResistiveParams::paper();
        assert_eq!(p.torques(&[-0.5, 0.3], &[1.0, -1.0]), [0.0, 0.0]);
        // Knee hyper-extended (θ₂ < θ_L2 = 0): knee torque pushes it back (positive).
        let t = p.torques(&[0.0, -0.05], &[0.0, 0.0]);
        assert!(t[1] > 0.0, "{t:?}");
        // Past the upper hip threshold, restoring is negative and damping dissipates.
        let q = [15f64.to_radians(), 0.0];
        let t_still = p.torques(&q, &[0.0, 0.0]);
        let t_moving = p.torques(&q, &[1.0, 0.0]);
        assert!(t_still[0] < 0.0);
        assert!(
            t_moving[0] < t_still[0],
            "damping must oppose motion above θ_H"
        );
    }
}
