//! The run's physical state: a rapier multibody world built from a [`PlanarModel`].
//!
//! This is rehabsim's `mjData`. [`World`] owns the rapier sets; everything outside this module
//! talks to it in the model's terms: joint coordinates in URDF's convention, frames by index,
//! forces in the plane. Controllers never see it: they get sensor readings from the robot module.
//!
//! # How the model maps onto rapier
//! - The root link is a fixed rigid body; every moving link is a dynamic rigid body with the
//!   URDF's mass, centre of mass and `iyy` as its additional mass properties (no colliders), and
//!   `can_sleep(false)` (bodies without colliders would otherwise fall asleep and freeze).
//! - Every moving joint is a multibody joint (reduced coordinates). Its damping is the URDF's
//!   `<dynamics damping>` or zero: rapier's default of 0.1 per DOF is overwritten. Damping and
//!   joint springs are rapier's implicit per-DOF damping and springs (stable at any stiffness);
//!   limits use the joint's limit constraint; `<dynamics friction>` is a velocity motor towards
//!   zero speed whose force is bounded by the friction (implicit Coulomb friction).
//! - Applied loads (cable tensions, joint efforts, the [`force`] elements) are user forces that
//!   act for **one** step: [`World::step`] clears them afterwards, so callers re-apply what they
//!   mean every step.
//! - Every subtree hanging from a fixed root link (the root of each URDF combined into the
//!   model, see [`PlanarModel::combine`]) is its own rapier multibody, rooted at a fixed body
//!   of its own: a human limb beside a robot linkage, or the branches of one robot (ROMRES's
//!   limb and its two elevators), each with the mass matrix of its own DOFs only. Joints,
//!   links and frames are addressed by their index in the combined model.
//!
//! - A closed loop ([`crate::model::LoopJoint`], URDF's `<rehabsim:loop>`) is a rapier impulse
//!   joint (a revolute pin) between the two bodies, on top of their multibodies: the tree keeps
//!   its reduced coordinates and the solver holds each loop closed to within a gap that
//!   [`World::loop_gap_m`] measures (it shrinks with the step and the solver iterations).
//!
//! # Limitations
//! - Loop joints are revolute pins in the plane; a loop that must also hold an angle (a weld)
//!   is not supported.

pub mod force;
mod loads;

use crate::error::{Error, Result};
use crate::model::{JointKind, PlanarModel, Pose2};
use rapier2d_f64::prelude::*;

/// Settings of the rigid-body integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsSettings {
    /// Physics step, s. Default 1 ms.
    pub dt_s: f64,
    /// rapier's `num_solver_iterations` (its substeps). Default 4, rapier's own default.
    pub solver_iterations: usize,
    /// Gravity in the plane, m/s². Default `[0, -9.81]` (URDF −z).
    pub gravity_mps2: [f64; 2],
    /// rapier's `num_internal_pgs_iterations`: Gauss–Seidel sweeps over the constraints (the
    /// loop closures, limits, friction) in each substep. Default 1, rapier's own. A sweep
    /// costs far less than a substep (no mass matrix, no kinematics): a linkage's loop gaps
    /// close with sweeps at a fraction of the substeps' cost.
    pub pgs_iterations: usize,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            solver_iterations: 4,
            gravity_mps2: [0.0, -9.81],
            pgs_iterations: 1,
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct JointSlot {
    handle: MultibodyJointHandle,
    kind: JointKind,
    /// Index of the free DOF in rapier's spatial coordinates (0 = x, 1 = y, 2 = angle).
    axis: usize,
    /// rapier coordinate = `sign` × model coordinate.
    sign: f64,
    /// The multibody link id of the child body (filled in once the trees are built).
    link_id: usize,
    /// The multibody (tree) the joint belongs to (filled in once the trees are built).
    multibody: Option<MultibodyIndex>,
    child: usize,
    parent: usize,
    /// The joint frame in the parent body's frame.
    parent_from_joint: Pose2,
    /// The limits in rapier's coordinate (lower, upper), if the joint has any.
    limits: Option<[f64; 2]>,
    /// Its rate (rapier's coordinate) before the last step, for the reach of the next.
    last_rate: f64,
}

/// A multibody world in motion: bodies, joints and the loads applied this step.
pub struct World {
    physics: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    /// Per body: mass (kg), COM in the link frame (m) and inertia about it (kg·m²).
    inertia: Vec<(f64, [f64; 2], f64)>,
    /// Per body: its joint's slot (None for a fixed root).
    body_joint: Vec<Option<usize>>,
    joints: Vec<JointSlot>,
    frames: Vec<(usize, [f64; 2])>,
    /// Each loop joint's bodies and pins: (link a, point a, link b, point b).
    loops: Vec<(usize, [f64; 2], usize, [f64; 2])>,
    steps: u64,
}

fn v(p: [f64; 2]) -> Vector {
    Vector::new(p[0], p[1])
}

/// rapier's pipeline with the step, the solver iterations and gravity of `settings`.
fn pipeline(settings: &PhysicsSettings) -> Result<PhysicsWorld> {
    if !(settings.dt_s.is_finite() && settings.dt_s > 0.0) {
        return Err(Error::Simulation(format!(
            "physics step must be positive, got {} s",
            settings.dt_s
        )));
    }
    if settings.solver_iterations == 0 || settings.pgs_iterations == 0 {
        return Err(Error::Simulation(
            "solver_iterations and pgs_iterations must be at least 1".into(),
        ));
    }
    let mut physics = PhysicsWorld::new();
    physics.gravity = v(settings.gravity_mps2);
    physics.integration_parameters.dt = settings.dt_s;
    physics.integration_parameters.num_solver_iterations = settings.solver_iterations;
    physics.integration_parameters.num_internal_pgs_iterations = settings.pgs_iterations;
    // No body has a collider: continuous collision detection has nothing to do, and 0 is
    // rapier's switch that skips it altogether. The pipeline's timers (two clock reads per
    // stage and step) are for profiling tools this crate does not use.
    physics.integration_parameters.max_ccd_substeps = 0;
    physics.physics_pipeline.counters.disable();
    Ok(physics)
}

/// A link's rigid body at `pose`: fixed for a root, else dynamic with the link's mass
/// properties and no colliders.
fn insert_body(
    physics: &mut PhysicsWorld,
    link: &crate::model::Link,
    pose: &Pose2,
) -> RigidBodyHandle {
    let pose = Pose::new(v(pose.translation), pose.angle);
    let builder = if link.parent_joint.is_none() {
        RigidBodyBuilder::fixed().pose(pose)
    } else {
        RigidBodyBuilder::dynamic()
            .pose(pose)
            .can_sleep(false)
            .additional_mass_properties(MassProperties::new(
                v(link.com_in_link),
                link.mass_kg,
                link.inertia_kgm2,
            ))
    };
    let handle = physics.bodies.insert(builder.build());
    // Fold the additional mass properties in now rather than at the first step, so the
    // engine's inertia can be read (and checked) before the run starts.
    let colliders = &physics.colliders;
    if let Some(rb) = physics.bodies.get_mut(handle) {
        rb.recompute_mass_properties_from_colliders(colliders);
    }
    handle
}

/// A model joint as a multibody joint (its free axis, sign and limits); `poses` are the
/// links' poses at the zero configuration, `bodies` their rigid bodies.
fn insert_joint(
    physics: &mut PhysicsWorld,
    model: &PlanarModel,
    poses: &[Pose2],
    bodies: &[RigidBodyHandle],
    joint: &crate::model::Joint,
) -> Result<JointSlot> {
    let (locked, axis, sign, frame_angle) = match joint.kind {
        JointKind::Revolute { planar_sign } => (
            JointAxesMask::LOCKED_REVOLUTE_AXES,
            2usize,
            planar_sign,
            0.0,
        ),
        JointKind::Prismatic { axis } => (
            JointAxesMask::LOCKED_PRISMATIC_AXES,
            0usize,
            1.0,
            axis[1].atan2(axis[0]),
        ),
    };
    // The free axis of a prismatic joint is the joint frame's x: rotate both local frames
    // so that x is the URDF axis.
    let frame1 = Pose::new(
        v(joint.parent_from_joint.translation),
        joint.parent_from_joint.angle + frame_angle,
    );
    let frame2 = Pose::new(Vector::ZERO, frame_angle);
    let mut data = GenericJointBuilder::new(locked)
        .local_frame1(frame1)
        .local_frame2(frame2)
        .build();
    let limits = joint.limits.map(|[lo, hi]| {
        let (a, b) = (sign * lo, sign * hi);
        [a.min(b), a.max(b)]
    });
    if let Some(limits) = limits {
        data.set_limits(joint_axis(axis), limits);
    }
    // A subtree hanging from a fixed root is a multibody of its own, rooted at a fixed
    // copy of the root: rapier would otherwise make every branch of the root one
    // multibody, whose mass matrix and Jacobians cost grow with all its DOFs together.
    let parent = if model.links[joint.parent].parent_joint.is_none() {
        let p = poses[joint.parent];
        physics.bodies.insert(
            RigidBodyBuilder::fixed()
                .pose(Pose::new(v(p.translation), p.angle))
                .build(),
        )
    } else {
        bodies[joint.parent]
    };
    let handle = physics
        .multibody_joints
        .insert(parent, bodies[joint.child], data, true)
        .ok_or_else(|| {
            Error::Simulation(format!(
                "joint '{}' would close a kinematic loop; rapier multibodies are trees",
                joint.name
            ))
        })?;
    Ok(JointSlot {
        handle,
        link_id: 0,
        multibody: None,
        kind: joint.kind,
        axis,
        sign,
        child: joint.child,
        parent: joint.parent,
        parent_from_joint: joint.parent_from_joint,
        limits,
        last_rate: 0.0,
    })
}

/// rapier's axis of a free DOF (0 = x, 2 = the angle).
fn joint_axis(axis: usize) -> JointAxis {
    if axis == 2 {
        JointAxis::AngX
    } else {
        JointAxis::LinX
    }
}

/// An acceleration no joint reaches, rad/s² or m/s², for [`World::gate_limits`]: a joint this
/// far from a bound, beyond twice what its rate and its last change of rate carry it in a step,
/// cannot reach the bound within the step.
const LIMIT_REACH_ACCELERATION: f64 = 1e4;

impl World {
    /// Builds the rapier world for `model`, at its zero configuration.
    pub fn new(model: &PlanarModel, settings: &PhysicsSettings) -> Result<Self> {
        let mut physics = pipeline(settings)?;
        let poses = model.forward_kinematics(&vec![0.0; model.ndofs()]);
        let bodies: Vec<RigidBodyHandle> = model
            .links
            .iter()
            .zip(&poses)
            .map(|(link, pose)| insert_body(&mut physics, link, pose))
            .collect();
        let joints = model
            .joints
            .iter()
            .map(|joint| insert_joint(&mut physics, model, &poses, &bodies, joint))
            .collect::<Result<Vec<_>>>()?;
        let mut world = Self {
            physics,
            bodies,
            inertia: model
                .links
                .iter()
                .map(|l| (l.mass_kg, l.com_in_link, l.inertia_kgm2))
                .collect(),
            body_joint: model.links.iter().map(|l| l.parent_joint).collect(),
            joints,
            frames: model
                .frames
                .iter()
                .map(|f| (f.link, f.point_in_link))
                .collect(),
            loops: model
                .loops
                .iter()
                .map(|c| (c.link_a, c.point_a, c.link_b, c.point_b))
                .collect(),
            steps: 0,
        };
        world.close_loops(model);
        world.set_joint_dynamics(model)?;
        world.set_state(&vec![0.0; model.ndofs()], &vec![0.0; model.ndofs()])?;
        Ok(world)
    }

    /// Loop-closing pins: impulse joints between the two bodies, on top of the trees.
    fn close_loops(&mut self, model: &PlanarModel) {
        for c in &model.loops {
            let pin = RevoluteJointBuilder::new()
                .local_anchor1(v(c.point_a))
                .local_anchor2(v(c.point_b))
                .contacts_enabled(false);
            let (a, b) = (self.bodies[c.link_a], self.bodies[c.link_b]);
            self.physics.insert_impulse_joint(a, b, pin);
        }
    }

    /// Damping, friction and springs, per DOF of the multibodies: what the model says, so that
    /// rapier's default damping of 0.1 never leaks in. Also fills in each slot's multibody
    /// and link id, known once the trees are built.
    fn set_joint_dynamics(&mut self, model: &PlanarModel) -> Result<()> {
        for (slot, joint) in self.joints.iter_mut().zip(&model.joints) {
            slot.multibody = self
                .physics
                .multibody_joints
                .rigid_body_link(self.bodies[slot.child])
                .map(|l| l.multibody);
            let (mb, link_id) = self
                .physics
                .multibody_joints
                .get_mut(slot.handle)
                .ok_or_else(|| Error::Simulation("multibody joint vanished".into()))?;
            let dof = mb
                .link(link_id)
                .map(|l| l.assembly_id())
                .ok_or_else(|| Error::Simulation("multibody link vanished".into()))?;
            slot.link_id = link_id;
            mb.damping_mut()[dof] = joint.damping;
            if joint.friction > 0.0 {
                if let Some(link) = mb.link_mut(link_id) {
                    // Coulomb friction as an implicit velocity motor: a (nearly) hard constraint
                    // to zero speed whose impulse is bounded by the friction, so that the joint
                    // sticks below it and slides against exactly it above; an explicit friction
                    // torque would need a smoothing far wider than the step allows.
                    let axis = joint_axis(slot.axis);
                    link.joint.data.set_motor_velocity(axis, 0.0, 1e9);
                    link.joint.data.set_motor_max_force(axis, joint.friction);
                }
            }
            if let (Some(spring), Some(link)) = (joint.spring, mb.link_mut(link_id)) {
                link.joint
                    .set_spring(slot.axis, spring.stiffness, slot.sign * spring.reference);
            }
        }
        Ok(())
    }

    /// How far apart loop joint `i`'s two pins are now, m.
    pub fn loop_gap_m(&self, i: usize) -> f64 {
        let (la, pa, lb, pb) = self.loops[i];
        let a = self.link_pose(la).transform_point(pa);
        let b = self.link_pose(lb).transform_point(pb);
        (a[0] - b[0]).hypot(a[1] - b[1])
    }

    /// Number of physics steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The engine's mass properties of a body: (mass kg, COM in the link frame m, inertia about
    /// the COM kg·m²), as rapier holds them.
    pub fn body_mass_properties(&self, link: usize) -> (f64, [f64; 2], f64) {
        let rb = &self.physics.bodies[self.bodies[link]];
        let mp = rb.mass_properties().local_mprops;
        (
            mp.mass(),
            [mp.local_com.x, mp.local_com.y],
            mp.principal_inertia(),
        )
    }

    /// The damping rapier applies to a joint's DOF, N·m·s/rad or N·s/m.
    pub fn joint_damping(&self, joint: usize) -> f64 {
        let slot = &self.joints[joint];
        self.physics
            .multibody_joints
            .get(slot.handle)
            .and_then(|(mb, link_id)| mb.link(link_id).map(|l| mb.damping()[l.assembly_id()]))
            .unwrap_or(f64::NAN)
    }

    /// Physics step, s.
    pub fn dt_s(&self) -> f64 {
        self.physics.integration_parameters.dt
    }

    /// How far ahead of the step's start a force that depends on position is evaluated, s:
    /// dt·(N − 1)/(2N) for rapier's N substeps (`solver_iterations`). rapier holds a user
    /// force constant over its N substeps while the bodies move; a force taken at the step's
    /// start then does more work than the potential it comes from gives back, and a stiff
    /// spring-damper gains energy linearly in time (measured: +0.5 J in 1.5 s for a 200 N/m
    /// bushing between two pendulums at dt = 0.5 ms, N = 4). Taken at the mean of the substeps'
    /// start positions, it does the work that evaluating it at every substep would: the
    /// energy then stays within ±0.02 J, as with N = 1 (`tests/physics_elements.rs`).
    pub fn force_lookahead_s(&self) -> f64 {
        let n = self
            .physics
            .integration_parameters
            .num_solver_iterations
            .max(1) as f64;
        self.dt_s() * (n - 1.0) / (2.0 * n)
    }

    /// A frame's position [`World::force_lookahead_s`] ahead at its current velocity, m: where
    /// a position-dependent force on it is evaluated.
    pub fn frame_position_ahead(&self, frame: usize) -> [f64; 2] {
        let p = self.frame_position(frame);
        let h = self.force_lookahead_s();
        if h == 0.0 {
            return p;
        }
        let v = self.frame_velocity(frame);
        [p[0] + h * v[0], p[1] + h * v[1]]
    }

    /// Sets joint coordinates `q` and rates `qd` (model convention, one per joint).
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<()> {
        if q.len() != self.joints.len() || qd.len() != self.joints.len() {
            return Err(Error::Simulation(format!(
                "expected {} joint coordinates, got {} and {}",
                self.joints.len(),
                q.len(),
                qd.len()
            )));
        }
        let vanished = || Error::Simulation("multibody vanished".into());
        // One multibody per tree: each gets its own joints' coordinates.
        let mut multibodies: Vec<MultibodyIndex> = Vec::new();
        for slot in &self.joints {
            let index = slot.multibody.ok_or_else(vanished)?;
            if !multibodies.contains(&index) {
                multibodies.push(index);
            }
        }
        for index in multibodies {
            let bodies = &mut self.physics.bodies;
            let mb = self
                .physics
                .multibody_joints
                .get_multibody_mut(index)
                .ok_or_else(vanished)?;
            // Fixes the root's type and the DOF count before displacements (see NOTES).
            mb.forward_kinematics(bodies, true);
            let n = mb.ndofs();
            let mut disp = vec![0.0; n];
            let mut vel = vec![0.0; n];
            for (i, slot) in self.joints.iter().enumerate() {
                if slot.multibody != Some(index) {
                    continue;
                }
                let link = mb
                    .link(slot.link_id)
                    .ok_or_else(|| Error::Simulation("multibody link vanished".into()))?;
                let dof = link.assembly_id();
                let current = link.joint.coords()[slot.axis];
                disp[dof] = slot.sign * q[i] - current;
                vel[dof] = slot.sign * qd[i];
            }
            mb.apply_displacements(&disp);
            mb.generalized_velocity_mut().copy_from_slice(&vel);
            mb.forward_kinematics(bodies, true);
            mb.update_rigid_bodies(bodies, true);
        }
        Ok(())
    }

    fn coord(&self, i: usize) -> (f64, f64) {
        let slot = &self.joints[i];
        match self.physics.multibody_joints.get(slot.handle) {
            Some((mb, link_id)) => match mb.link(link_id) {
                Some(link) => (
                    slot.sign * link.joint.coords()[slot.axis],
                    slot.sign * mb.joint_velocity(link)[0],
                ),
                None => (f64::NAN, f64::NAN),
            },
            None => (f64::NAN, f64::NAN),
        }
    }

    /// Joint coordinates (rad or m), model convention, into `out`.
    pub fn joint_positions(&self, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.joints.len()) {
            *o = self.coord(i).0;
        }
    }

    /// Joint rates (rad/s or m/s), model convention, into `out`.
    pub fn joint_velocities(&self, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.joints.len()) {
            *o = self.coord(i).1;
        }
    }

    /// World pose of a body's link frame.
    pub fn link_pose(&self, link: usize) -> Pose2 {
        let p = self.physics.bodies[self.bodies[link]].position();
        Pose2::new([p.translation.x, p.translation.y], p.rotation.angle())
    }

    /// World position of a frame, m.
    pub fn frame_position(&self, frame: usize) -> [f64; 2] {
        let (link, p) = self.frames[frame];
        // rapier's pose holds the rotation as (cos, sin): no angle round trip.
        let w = self.physics.bodies[self.bodies[link]]
            .position()
            .transform_point(v(p));
        [w.x, w.y]
    }

    /// A body's state of motion: its centre of mass in the world (m), the COM's velocity (m/s)
    /// and its angular velocity (rad/s). Velocities come from the multibody's generalised
    /// velocities through its body Jacobian: rapier's own rigid-body velocities lag behind by a
    /// substep after a step (it does not refresh them on the last substep).
    fn body_motion(&self, link: usize) -> ([f64; 2], [f64; 2], f64) {
        let pose = self.physics.bodies[self.bodies[link]].position();
        let com = pose.transform_point(v(self.inertia[link].1));
        let com = [com.x, com.y];
        let Some(slot) = self.body_joint[link].map(|j| &self.joints[j]) else {
            return (com, [0.0, 0.0], 0.0);
        };
        let Some(mb) = slot
            .multibody
            .and_then(|i| self.physics.multibody_joints.get_multibody(i))
        else {
            return (com, [f64::NAN, f64::NAN], f64::NAN);
        };
        let vel = mb.body_jacobian(slot.link_id) * mb.generalized_velocity();
        (com, [vel[0], vel[1]], vel[2])
    }

    /// World velocity of the material point of body `link` now at world point `point`, m/s.
    pub fn velocity_at_point(&self, link: usize, point: [f64; 2]) -> [f64; 2] {
        let (com, vc, w) = self.body_motion(link);
        let r = [point[0] - com[0], point[1] - com[1]];
        [vc[0] - w * r[1], vc[1] + w * r[0]]
    }

    /// World velocity of a frame's point, m/s.
    pub fn frame_velocity(&self, frame: usize) -> [f64; 2] {
        let (link, _) = self.frames[frame];
        self.velocity_at_point(link, self.frame_position(frame))
    }

    /// The body a frame is fixed to.
    pub fn frame_link(&self, frame: usize) -> usize {
        self.frames[frame].0
    }

    /// Angular velocity of a body, rad/s (counter-clockwise in the plane).
    pub fn link_angular_velocity(&self, link: usize) -> f64 {
        self.body_motion(link).2
    }

    /// Kinetic energy of every moving body, J.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.bodies.len())
            .filter(|&l| self.body_joint[l].is_some())
            .map(|l| {
                let (_, vc, w) = self.body_motion(l);
                let (m, _, i) = self.inertia[l];
                0.5 * m * (vc[0] * vc[0] + vc[1] * vc[1]) + 0.5 * i * w * w
            })
            .sum()
    }

    /// Gravitational potential energy of every moving body, −m g·x_com, J (zero at the origin
    /// of the world frame).
    pub fn gravity_potential_energy(&self) -> f64 {
        let g = self.physics.gravity;
        (0..self.bodies.len())
            .filter(|&l| self.body_joint[l].is_some())
            .map(|l| {
                let (com, _, _) = self.body_motion(l);
                -self.inertia[l].0 * (g.x * com[0] + g.y * com[1])
            })
            .sum()
    }

    /// Switches each joint limit on only while the joint may reach its bound within the coming
    /// step. rapier builds, solves (an LU solve of the mass matrix) and iterates a limit row at
    /// every substep, also inside the range, where its impulse bounds are [0, 0] and it adds
    /// nothing: without the row the step's result is the same to the bit. The reach is
    /// 2·dt·(|rate| + |last change of rate|) + dt²·[`LIMIT_REACH_ACCELERATION`].
    fn gate_limits(&mut self) {
        let dt = self.physics.integration_parameters.dt;
        for slot in self.joints.iter_mut() {
            let Some([lo, hi]) = slot.limits else {
                continue;
            };
            let Some((mb, link_id)) = self.physics.multibody_joints.get_mut(slot.handle) else {
                continue;
            };
            let Some(dof) = mb.link(link_id).map(|l| l.assembly_id()) else {
                continue;
            };
            let rate = mb.generalized_velocity()[dof];
            let reach = 2.0 * dt * (rate.abs() + (rate - slot.last_rate).abs())
                + dt * dt * LIMIT_REACH_ACCELERATION;
            slot.last_rate = rate;
            let Some(link) = mb.link_mut(link_id) else {
                continue;
            };
            let q = link.joint.coords()[slot.axis];
            let mask: JointAxesMask = joint_axis(slot.axis).into();
            if q - lo > reach && hi - q > reach {
                link.joint.data.limit_axes.remove(mask);
            } else {
                link.joint.data.limit_axes.insert(mask);
            }
        }
    }

    /// Advances one physics step with the loads applied since the last step, then clears them.
    // Not inlined: `benches/step_instructions.sh` counts the instructions under this symbol.
    #[inline(never)]
    pub fn step(&mut self) {
        self.gate_limits();
        self.physics.step();
        self.clear_loads();
        self.steps += 1;
    }
}
