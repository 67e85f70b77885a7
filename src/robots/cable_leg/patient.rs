//! The patient's own joint torques, Appendix B.
//!
//! In the active-assistive mode the patient supplies a random fraction, between τ*_min = 0.2 and
//! τ*_max = 0.6, of the torque the cables supplied in the passive run (τ_d = B f of that run,
//! Eq. B-1), changing at most τ̇_max·T per control step (B-3).
//!
//! # Where the printed equations disagree, and what is implemented
//! - (B-2) prints the random gain as (τ*_max − τ*_min)R + τ*_max, which lies in [0.6, 1.0], not in
//!   the stated band; the gain here is τ*_min + (τ*_max − τ*_min)R ∈ [0.2, 0.6].
//! - R is drawn afresh for each joint at each control step from the scenario's seeded generator.

use super::reference::Reference;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Settings of the Appendix-B patient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EffortModel {
    /// τ*_min, fraction.
    pub fraction_min: f64,
    /// τ*_max, fraction.
    pub fraction_max: f64,
    /// τ̇_p max per joint, N·m/s.
    pub rate_max_nm_per_s: [f64; 2],
}

/// The active-assistive patient: a state machine over control steps.
pub struct AssistivePatient {
    model: EffortModel,
    /// τ_d(k): the passive run's cable torques at each control step.
    reference: Reference,
    previous: [f64; 2],
    rng: ChaCha8Rng,
}

impl AssistivePatient {
    /// A patient following `reference` (one entry per control step of the passive run).
    pub fn new(model: EffortModel, reference: Reference, rng: ChaCha8Rng) -> Self {
        Self {
            model,
            reference,
            previous: [0.0; 2],
            rng,
        }
    }

    /// τ_p(k) for control step `k` with control period `period_s` (B-2, B-4); an error when
    /// the reference has no value for `k` (its run stopped early), saying why.
    pub fn torque(&mut self, k: usize, period_s: f64) -> Result<[f64; 2], String> {
        let now = self.reference.at(k)?;
        let before = if k == 0 {
            now
        } else {
            self.reference.at(k - 1)?
        };
        let m = self.model;
        let mut out = [0.0; 2];
        for j in 0..2 {
            let r: f64 = self.rng.random();
            let gain = m.fraction_min + (m.fraction_max - m.fraction_min) * r;
            let step = period_s * m.rate_max_nm_per_s[j];
            let candidate = self.previous[j] + (gain * (now[j] - before[j])).clamp(-step, step);
            let td = now[j];
            out[j] = if td > 0.0 {
                candidate.clamp(m.fraction_min * td, m.fraction_max * td)
            } else if td < 0.0 {
                candidate.clamp(m.fraction_max * td, m.fraction_min * td)
            } else {
                0.0
            };
        }
        self.previous = out;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn stays_in_the_band_of_the_reference() {
        let reference: Vec<[f64; 2]> = (0..500)
            .map(|k| {
                let t = k as f64 * 0.01;
                [10.0 * (t * 3.0).sin(), -4.0 + 3.0 * t.cos()]
            })
            .collect();
        let model = EffortModel {
            fraction_min: 0.2,
            fraction_max: 0.6,
            rate_max_nm_per_s: [800.0, 500.0],
        };
        let mut p = AssistivePatient::new(
            model,
            Reference::recorded(reference.clone().into()),
            ChaCha8Rng::seed_from_u64(3),
        );
        for (k, r) in reference.iter().enumerate() {
            let Ok(tau) = p.torque(k, 0.01) else {
                panic!("the reference covers step {k}");
            };
            for j in 0..2 {
                let (lo, hi) = if r[j] >= 0.0 {
                    (0.2 * r[j], 0.6 * r[j])
                } else {
                    (0.6 * r[j], 0.2 * r[j])
                };
                assert!(tau[j] >= lo - 1e-12 && tau[j] <= hi + 1e-12, "k={k} j={j}");
            }
        }
        // Past the end of the reference the patient has nothing to follow: an error.
        assert!(p.torque(reference.len(), 0.01).is_err());
    }
}
