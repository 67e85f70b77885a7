//! The patient who drives the limb (`[scripted.drive]`): a scripted force at the splint,
//! perpendicular to the limb, along the motion the patient feels.
//!
//! The patient feels the limb's rate (the engine's) through a first-order low-pass of time
//! constant `reaction_s`, and pushes along it in proportion to it up to the exercise's speed W,
//! with the whole force from W on: F = F_drive · clamp(ω_felt / W, −1, 1). So the push follows
//! the limb through a turn without a step (a step of twice the force at every turn would ring
//! the cables), and waits for the limb to move. It is a script, beside the patient layer's body
//! (`[patient]`, whose voluntary effort it does not use).

/// The driving patient's state.
#[derive(Clone, Debug)]
pub struct Driver {
    start_s: f64,
    end_s: f64,
    force_n: f64,
    reaction_s: f64,
    speed_radps: f64,
    felt_radps: f64,
}

impl Driver {
    /// A patient pushing with `force_n` from `start_s` to `end_s`, feeling the rate over
    /// `reaction_s`, in an exercise at `speed_radps`.
    pub fn new(start_s: f64, end_s: f64, force_n: f64, reaction_s: f64, speed_radps: f64) -> Self {
        Self {
            start_s,
            end_s,
            force_n,
            reaction_s,
            speed_radps,
            felt_radps: 0.0,
        }
    }

    /// The push at time `t_s` (N, positive towards flexion), the limb turning at `rate_radps`,
    /// `dt_s` after the last call.
    pub fn force(&mut self, t_s: f64, dt_s: f64, rate_radps: f64) -> f64 {
        let a = if self.reaction_s > 0.0 {
            dt_s / (dt_s + self.reaction_s)
        } else {
            1.0
        };
        self.felt_radps += a * (rate_radps - self.felt_radps);
        if t_s >= self.start_s && t_s < self.end_s {
            self.force_n * (self.felt_radps / self.speed_radps).clamp(-1.0, 1.0)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_patient_pushes_along_the_motion_felt_in_proportion_up_to_the_exercises_speed() {
        let mut d = Driver::new(1.0, 10.0, 15.0, 0.2, 0.1);
        let dt = 0.001;
        let mut t = 0.0;
        let mut step = |rate: f64, s: f64| {
            let mut f = 0.0;
            for _ in 0..(s / dt) as usize {
                f = d.force(t, dt, rate);
                t += dt;
            }
            f
        };
        // Before the start: nothing, whatever the motion.
        assert_eq!(step(0.1, 0.5), 0.0);
        assert!((step(0.1, 1.0) - 15.0).abs() < 0.01);
        // At half the exercise's speed, after the reaction: half the force.
        assert!((step(0.05, 2.0) - 7.5).abs() < 1e-3);
        // Still: nothing; the other way: the push follows.
        assert!(step(0.0, 2.0).abs() < 1e-3);
        assert_eq!(step(-0.2, 2.0), -15.0);
        // After the end: nothing.
        assert_eq!(step(-0.1, 6.0), 0.0);
    }
}
