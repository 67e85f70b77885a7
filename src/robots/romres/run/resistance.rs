//! The resistance the robot delivers, measured from the physics: the torque the cables
//! exerted about the limb's joint over a physics step, as the engine received them, less
//! the torque the limb's own motion over that step needed.
//!
//! The limb turns about a fixed joint: I θ̈ = τ_cables + τ_patient + τ_gravity(θ) − b θ̇. The
//! torque its motion needs is τ_need = I θ̈ − τ_gravity(θ) + b θ̇ (I about the joint, the mass
//! and centre of mass of the model's limb, gravity in the rig's frame; θ̈ from the engine's
//! rates before and after the step; gravity at the step's start and rapier's implicit damping
//! at its end, as the semi-implicit step applies them). What the cables did beyond it,
//! τ_cables − τ_need, is what the robot opposed to whatever else pushed the limb: against the
//! exercise's direction d, the delivered resistance is −d (τ_cables − τ_need). (By the same
//! equation it is d τ_patient: what the patient worked against.)

/// The limb's inertial properties about its joint, and gravity.
#[derive(Clone, Copy, Debug)]
pub struct JointTorqueMeter {
    inertia_kgm2: f64,
    mass_kg: f64,
    com_m: [f64; 2],
    damping: f64,
    gravity_mps2: [f64; 2],
}

impl JointTorqueMeter {
    /// A meter for a limb of `mass_kg` with its centre at `com_m` in its link frame, `inertia`
    /// about that centre, joint damping `damping`, under `gravity_mps2` (the rig's frame).
    pub fn new(
        mass_kg: f64,
        com_m: [f64; 2],
        inertia_kgm2: f64,
        damping: f64,
        gravity_mps2: [f64; 2],
    ) -> Self {
        Self {
            inertia_kgm2: inertia_kgm2 + mass_kg * (com_m[0].powi(2) + com_m[1].powi(2)),
            mass_kg,
            com_m,
            damping,
            gravity_mps2,
        }
    }

    /// Gravity's torque about the joint at θ, N·m (counter-clockwise positive).
    pub fn gravity_torque(&self, theta: f64) -> f64 {
        let (s, c) = theta.sin_cos();
        let r = [
            self.com_m[0] * c - self.com_m[1] * s,
            self.com_m[0] * s + self.com_m[1] * c,
        ];
        self.mass_kg * (r[0] * self.gravity_mps2[1] - r[1] * self.gravity_mps2[0])
    }

    /// The torque the limb's motion over a step of `dt_s` needed: from θ (at its start) with
    /// the rate `rate_before` to `rate_after`, N·m.
    pub fn needed(&self, theta: f64, rate_before: f64, rate_after: f64, dt_s: f64) -> f64 {
        self.inertia_kgm2 * (rate_after - rate_before) / dt_s - self.gravity_torque(theta)
            + self.damping * rate_after
    }
}

/// A force's torque about the origin (the limb's joint) at `point`, N·m.
pub fn torque_about_joint(point: [f64; 2], force: [f64; 2]) -> f64 {
    point[0] * force[1] - point[1] * force[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_limb_held_horizontal_needs_its_weights_moment_and_an_accelerated_one_its_inertia() {
        let m = JointTorqueMeter::new(4.0, [0.25, 0.0], 0.05, 0.0, [0.0, -9.81]);
        // Horizontal and still: the need is the moment that holds the weight up.
        assert!((m.needed(0.0, 0.0, 0.0, 1e-3) - 4.0 * 9.81 * 0.25).abs() < 1e-12);
        // Upright: no moment; accelerated at 2 rad/s²: I about the joint times it.
        let i = 0.05 + 4.0 * 0.0625;
        let need = m.needed(std::f64::consts::FRAC_PI_2, 0.0, 2e-3, 1e-3);
        assert!((need - 2.0 * i).abs() < 1e-9, "{need}");
        // Gravity up (the rig turned over): the moment changes sign.
        let up = JointTorqueMeter::new(4.0, [0.25, 0.0], 0.05, 0.0, [0.0, 9.81]);
        assert!((up.gravity_torque(0.0) - 4.0 * 9.81 * 0.25).abs() < 1e-12);
        assert_eq!(torque_about_joint([0.3, 0.0], [0.0, 10.0]), 3.0);
    }
}
