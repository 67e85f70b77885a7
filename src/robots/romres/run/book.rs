//! The energy book of the whole rig: every step, the work the motors, the elevator drives and
//! the patient (the scripted forces and the patient layer's torques) put in and what friction,
//! joint damping and the cables' damping took, against the rig's energy (every body's motion
//! and height, and the cables' elastic energy).

use super::{RomresPlant, BOOK_EVERY};
use crate::cosim::JointState;
use crate::physics::force::CableState;
use crate::physics::World;

impl RomresPlant<'_> {
    /// The rig's mechanical energy with the cables' elastic energy, J (the cables as
    /// `self.tensions` holds them).
    pub(super) fn energy(&self, world: &World) -> f64 {
        let elastic: f64 = (0..2)
            .map(|i| self.cables[i].energy_j(&self.tensions[i]))
            .sum();
        world.kinetic_energy() + world.gravity_potential_energy() + elastic
    }

    /// Before a step: the loads' work will be counted against the displacement it makes.
    pub(super) fn book_before(
        &mut self,
        world: &World,
        state: &JointState,
        applied: &[CableState; 2],
    ) {
        if self.acc.energy_mut().start_j.is_none() {
            let rest = self.rest(&state.q);
            self.tensions = std::array::from_fn(|i| self.cables[i].state(world, rest[i]));
            let e = self.energy(world);
            self.acc.energy_mut().start_j = Some(e);
        }
        let damping: [f64; 2] = std::array::from_fn(|i| {
            let c = self.cables[i].damping_ns_per_m;
            let rate = applied[i].rate_mps;
            if applied[i].tension_n > 0.0 {
                c * rate * rate
            } else {
                0.0
            }
        });
        self.before_q.copy_from_slice(&state.q);
        self.before_loss = Some(damping);
    }

    /// After a step: the work done over it, and the book's residual.
    pub(super) fn book_after(&mut self, world: &World, state: &JointState) {
        let Some(cable_loss) = self.before_loss.take() else {
            return;
        };
        let q0 = &self.before_q;
        let setup = self.setup;
        let p = &setup.parts;
        let dt = world.dt_s();
        let dq = |j: usize| state.q[j] - q0[j];
        let mut input = 0.0;
        let mut lost = 0.0;
        let mut moved = 0.0;
        for i in 0..2 {
            let w_motor = self.loads.motor_nm[i] * dq(p.pulley[i]);
            let w_drive = self.loads.drive_n[i] * dq(p.elevator[i]);
            input += w_motor + w_drive;
            lost += cable_loss[i] * dt;
            moved += w_motor.abs() + w_drive.abs();
        }
        let w_patient =
            (self.loads.patient_n * setup.geometry.limb_length_m + self.loads.body_nm) * dq(p.limb);
        input += w_patient;
        moved += w_patient.abs();
        // The joints' own damping and Coulomb friction (the URDF's), which the engine applies:
        // sliding, friction takes its whole torque times the way slid.
        for (j, joint) in setup.model.joints.iter().enumerate() {
            lost += joint.damping * state.qd[j] * dq(j) + joint.friction * dq(j).abs();
        }
        let elastic: f64 = self
            .tensions
            .iter()
            .zip(&self.cables)
            .map(|(s, c)| c.energy_j(s))
            .sum();
        let book = self.acc.energy_mut();
        book.input_j += input;
        book.dissipated_j += lost;
        book.exchanged_j += moved + lost.abs();
        book.elastic_j.push(elastic);
        // The rig's energy (every body's motion and height) is checked against the book every
        // few steps: the work is summed every step.
        self.book_steps += 1;
        if self.book_steps.is_multiple_of(BOOK_EVERY) {
            let e = self.energy(world);
            let book = self.acc.energy_mut();
            let residual = e - book.start_j.unwrap_or(e) - book.input_j + book.dissipated_j;
            book.residual_j.push(residual);
        }
    }
}
