//! The patient layer's body on the limb joint (`[patient]`): every physics step the joint's
//! anatomical angle (θ less the posture's θ at the joint's neutral) and its rate, from the
//! engine, go to the patient model, and its torques (tissue, reflex, rigidity; no voluntary
//! torque: a ROMRES subject's own pushes are `[scripted]`) act on the limb joint in the engine
//! for the step.

use super::RomresPlant;
use crate::cosim::JointState;
use crate::human::patient::{JointInput, PatientState};
use crate::physics::World;
use crate::robots::romres::setup::Setup;

impl Setup {
    /// θ at the joint's neutral (0° of flexion), rad: the posture's.
    fn neutral_rad(&self) -> f64 {
        self.limb
            .as_ref()
            .map_or(0.0, |l| l.posture.theta_at_neutral_deg.to_radians())
    }

    /// The patient layer's state at rest at the start's joint state `q0`.
    pub(super) fn patient_state(&self, q0: &[f64]) -> Option<PatientState> {
        let model = self.patient.as_ref()?;
        let angle = q0[self.parts.limb] - self.neutral_rad();
        Some(model.start(self.file.scenario.seed, &[angle], self.schedule.dt_s))
    }
}

impl RomresPlant<'_> {
    /// One physics step of the patient layer at `t_s`: its torque on the limb joint applied.
    pub(super) fn body_torque(&mut self, world: &mut World, state: &JointState, t_s: f64) {
        let setup = self.setup;
        let (Some(model), Some(body)) = (setup.patient.as_ref(), self.body.as_mut()) else {
            return;
        };
        let limb = setup.parts.limb;
        let input = [JointInput {
            angle_rad: state.q[limb] - setup.neutral_rad(),
            rate_radps: state.qd[limb],
            voluntary_nm: 0.0,
        }];
        model.step(body, t_s, setup.schedule.dt_s, &input);
        let tau = body.out[0].total_nm();
        world.apply_joint_effort(limb, tau);
        self.loads.body_nm = tau;
    }

    /// The patient layer's force at the splint in its last step (its torque over the splint's
    /// lever), N, towards flexion; 0 without one.
    pub(super) fn body_force_n(&self) -> f64 {
        self.loads.body_nm / self.setup.geometry.limb_length_m
    }
}

impl RomresPlant<'_> {
    /// The pulley motors' torques and the elevators' rates the plant applies at `t_s`: the
    /// command's, or what the safety layer leaves of it (its faults, the supervisor's brakes).
    pub(super) fn drives(&mut self, state: &JointState, t_s: f64) -> ([f64; 2], [f64; 2]) {
        let (p, c) = (&self.setup.parts, &self.setup.file.controller);
        let Some(s) = self.safety.as_mut() else {
            return (self.motor_nm, self.drive_rate);
        };
        let psi = [state.q[p.pulley[0]], state.q[p.pulley[1]]];
        let rate = [state.qd[p.pulley[0]], state.qd[p.pulley[1]]];
        let gains = [c.k_high_nm_per_rad, c.d_high_nms_per_rad];
        let asked = (self.motor_nm, self.drive_rate);
        s.drives(asked, (psi, rate), (gains, c.max_torque_nm), t_s)
    }
}
