//! Fatigue: the three-compartment model of Xia & Frey Law (2008), *A theoretical approach for
//! modeling peripheral muscle fatigue and recovery*, J Biomech 41(14):3046–3052, with the
//! joint-specific rates of Frey-Law, Looft & Heitsman (2012), J Biomech 45(10):1803–1808
//! (`assets/patient_fatigue_3cc.csv`, which says how its numbers were read).
//!
//! The motor-unit pool is active (M_A), fatigued (M_F) or resting (M_R), M_A + M_F + M_R = 1:
//! dM_A/dt = C − F M_A, dM_F/dt = F M_A − R M_F, dM_R/dt = R M_F − C, where the controller C
//! drives M_A towards the target load TL (the torque asked as a share of the healthy maximum at
//! the joint's angle and speed): C = L_D (TL − M_A) while M_A < TL and M_R has enough, L_D M_R
//! when it has not, L_R (TL − M_A) once M_A ≥ TL. The residual capacity RC = M_A + M_R is the
//! share of the joint's maximum it can still give; it falls with the work done and recovers at
//! rest. Holding a constant TL from rest, once M_A has reached TL (within about 1/L_D),
//! M_F = (F TL / R)(1 − e^{−R t}) until RC = 1 − M_F falls to TL: the endurance time
//! ET = −ln(1 − R (1 − TL)/(F TL)) / R ([`Fatigue::endurance_time_s`]), infinite where
//! F TL ≤ R (1 − TL).

use super::LimbJoint;
use crate::error::Result;
use crate::human::table::Table;

/// The bundled rates.
pub const RATES: &str = include_str!("../../../assets/patient_fatigue_3cc.csv");
const RATES_FILE: &str = "assets/patient_fatigue_3cc.csv";

/// The model's rates (the model).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fatigue {
    /// F, 1/s.
    pub f_per_s: f64,
    /// R, 1/s.
    pub r_per_s: f64,
    /// L_D, 1/s.
    pub ld_per_s: f64,
    /// L_R, 1/s.
    pub lr_per_s: f64,
}

/// The pool's state in a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pool {
    /// M_A.
    pub active: f64,
    /// M_F.
    pub fatigued: f64,
    /// M_R.
    pub resting: f64,
}

impl Default for Pool {
    fn default() -> Self {
        Pool {
            active: 0.0,
            fatigued: 0.0,
            resting: 1.0,
        }
    }
}

impl Pool {
    /// RC = M_A + M_R.
    pub fn capacity(&self) -> f64 {
        self.active + self.resting
    }
}

impl Fatigue {
    /// The published rates of `joint`.
    pub fn of(joint: LimbJoint) -> Result<Fatigue> {
        let t = Table::parse(RATES, RATES_FILE);
        let r = t.row(&[joint.name()], joint.name())?;
        Ok(Fatigue {
            f_per_s: r.number("f_per_s")?,
            r_per_s: r.number("r_per_s")?,
            ld_per_s: r.number("ld_per_s")?,
            lr_per_s: r.number("lr_per_s")?,
        })
    }

    /// The rates of change of (M_A, M_F, M_R) at target load `tl`.
    pub fn rates(&self, p: &Pool, tl: f64) -> [f64; 3] {
        let c = if p.active < tl {
            if p.resting > tl - p.active {
                self.ld_per_s * (tl - p.active)
            } else {
                self.ld_per_s * p.resting
            }
        } else {
            self.lr_per_s * (tl - p.active)
        };
        [
            c - self.f_per_s * p.active,
            self.f_per_s * p.active - self.r_per_s * p.fatigued,
            self.r_per_s * p.fatigued - c,
        ]
    }

    /// One step of `dt_s` at target load `tl` ∈ [0, 1] (explicit midpoint; the fastest rate,
    /// L_D = 10/s, is well resolved at a millisecond's step).
    pub fn step(&self, p: &mut Pool, tl: f64, dt_s: f64) {
        let tl = tl.clamp(0.0, 1.0);
        let k1 = self.rates(p, tl);
        let mid = Pool {
            active: p.active + 0.5 * dt_s * k1[0],
            fatigued: p.fatigued + 0.5 * dt_s * k1[1],
            resting: p.resting + 0.5 * dt_s * k1[2],
        };
        let k2 = self.rates(&mid, tl);
        p.active = (p.active + dt_s * k2[0]).clamp(0.0, 1.0);
        p.fatigued = (p.fatigued + dt_s * k2[1]).clamp(0.0, 1.0);
        p.resting = (1.0 - p.active - p.fatigued).max(0.0);
    }

    /// The endurance time of a constant target load `tl` held from rest, s (infinite where the
    /// recovery keeps up).
    pub fn endurance_time_s(&self, tl: f64) -> f64 {
        let x = self.r_per_s * (1.0 - tl) / (self.f_per_s * tl);
        if x >= 1.0 {
            f64::INFINITY
        } else {
            -(1.0 - x).ln() / self.r_per_s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_load_fails_at_the_closed_form_endurance_time_and_recovers_at_rest() {
        for joint in [LimbJoint::Elbow, LimbJoint::Knee, LimbJoint::Shoulder] {
            let f = Fatigue::of(joint).unwrap();
            for tl in [0.3, 0.5, 0.8] {
                let et = f.endurance_time_s(tl);
                let (mut p, dt, mut t) = (Pool::default(), 1e-3, 0.0);
                while p.capacity() > tl && t < 10.0 * et {
                    f.step(&mut p, tl, dt);
                    t += dt;
                }
                // The closed form starts with M_A already at TL; the model gets there within a
                // few 1/L_D = 0.1 s.
                assert!(
                    (t - et).abs() < 0.01 * et + 0.3,
                    "{joint:?} at {tl}: failed at {t} s, closed form {et} s"
                );
            }
            // After failing at 50 %, a minute at rest gives back capacity.
            let mut p = Pool::default();
            for _ in 0..(f.endurance_time_s(0.5) * 1e3) as usize {
                f.step(&mut p, 0.5, 1e-3);
            }
            let tired = p.capacity();
            for _ in 0..60_000 {
                f.step(&mut p, 0.0, 1e-3);
            }
            assert!(
                p.capacity() > tired,
                "{joint:?}: {tired} -> {}",
                p.capacity()
            );
            assert!((p.active + p.fatigued + p.resting - 1.0).abs() < 1e-12);
        }
    }

    /// The capacity along the way, not only where it ends: holding TL from rest, the fatigued
    /// share follows the ODE's solution M_F = (F TL / R)(1 − e^{−R t}) (once M_A is at TL) and,
    /// at rest afterwards, M_F(t₁) e^{−R (t − t₁)} (once M_A has decayed), so RC = 1 − M_F.
    #[test]
    fn the_capacity_follows_the_odes_solution_under_a_held_load_and_at_rest() {
        for joint in [LimbJoint::Elbow, LimbJoint::Knee, LimbJoint::Shoulder] {
            let f = Fatigue::of(joint).unwrap();
            let (tl, dt) = (0.4, 1e-3);
            let hold = f.endurance_time_s(tl).min(600.0);
            let (mut p, mut worst) = (Pool::default(), 0.0f64);
            let steps = (hold / dt) as usize;
            for k in 1..=steps {
                f.step(&mut p, tl, dt);
                let t = k as f64 * dt;
                let m_f = f.f_per_s * tl / f.r_per_s * (1.0 - (-f.r_per_s * t).exp());
                if t > 1.0 {
                    worst = worst.max((p.capacity() - (1.0 - m_f)).abs());
                }
            }
            assert!(
                worst < 2e-3,
                "{joint:?} holding {tl}: RC off its ODE solution by {worst}"
            );
            let m_f1 = p.fatigued;
            assert!(m_f1 > 0.05, "{joint:?}: the hold tired nothing ({m_f1})");
            let mut worst = 0.0f64;
            for k in 1..=120_000 {
                f.step(&mut p, 0.0, dt);
                let t = k as f64 * dt;
                if t > 1.0 {
                    let rc = 1.0 - m_f1 * (-f.r_per_s * t).exp();
                    worst = worst.max((p.capacity() - rc).abs());
                }
            }
            assert!(
                worst < 2e-3,
                "{joint:?} at rest: RC off its ODE solution by {worst}"
            );
        }
    }
}
