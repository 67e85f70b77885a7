//! The equations of motion of any planar tree read from its URDF: the mass matrix by the
//! composite-rigid-body algorithm and the bias forces by the recursive Newton–Euler algorithm,
//! as Featherstone (*Rigid Body Dynamics Algorithms*, 2008, ch. 5–6) writes them, in planar
//! spatial vectors expressed in the world frame at its origin (his "absolute coordinates").
//!
//! # Planar spatial algebra
//! A motion vector is `(ω, vₓ, v_y)`: the angular velocity and the velocity of the body point
//! passing through the world origin; a force vector is `(n, Fₓ, F_y)`: the moment about the
//! origin and the force. A revolute joint at world point `a` turning with planar sign `s` has
//! the motion subspace `S = s (1, a_y, −aₓ)`; a prismatic joint along world axis `u` has
//! `S = (0, uₓ, u_y)`. The cross products are
//! `(ω₁, v₁) ×ₘ (ω₂, v₂) = (0, ω₁ × v₂ − ω₂ × v₁)` and `(ω, v) ×_f (n, F) = (v × F, ω × F)`
//! (with `ω × v = ω (−v_y, vₓ)`), and a body of mass `m`, centre `c` and inertia `I_c` has the
//! spatial inertia `[[I_c + m|c|², −m c_y, m cₓ], [−m c_y, m, 0], [m cₓ, 0, m]]`.
//!
//! RNEA: `vᵢ = v_λ(i) + Sᵢ q̇ᵢ`, `aᵢ = a_λ(i) + Sᵢ q̈ᵢ + vᵢ ×ₘ Sᵢ q̇ᵢ` from `a₀ = −g` (gravity
//! as the base's upward acceleration), `fᵢ = Iᵢ aᵢ + vᵢ ×_f Iᵢ vᵢ`, then `τᵢ = Sᵢᵀ fᵢ` from the
//! leaves inwards with `f_λ(i) += fᵢ`. CRBA: `Iᶜᵢ = Iᵢ + Σ Iᶜ of i's children`, `Hᵢᵢ = Sᵢᵀ Iᶜᵢ Sᵢ`
//! and `Hᵢⱼ = Hⱼᵢ = Sⱼᵀ Iᶜᵢ Sᵢ` for every `j` on the path from `i` to the root.
//!
//! The joint springs and viscous damping of the URDF are [`AnalyticModel::passive`]; Coulomb
//! friction and joint limits are not in the model (a validation turns them off).

use super::{AnalyticModel, PrintedEntry};
use crate::model::{JointKind, PlanarModel, Pose2};
use nalgebra::{DMatrix, DVector};

type V3 = [f64; 3];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// Motion cross product `a ×ₘ b`.
fn crm(a: V3, b: V3) -> V3 {
    [0.0, -a[0] * b[2] + b[0] * a[2], a[0] * b[1] - b[0] * a[1]]
}
/// Force cross product `v ×_f f`.
fn crf(v: V3, f: V3) -> V3 {
    [v[1] * f[2] - v[2] * f[1], -v[0] * f[2], v[0] * f[1]]
}

/// A body's spatial inertia about the world origin.
#[derive(Clone, Copy, Debug, Default)]
struct Inertia {
    m: f64,
    /// m c (first moment), world frame.
    h: [f64; 2],
    /// I_c + m |c|².
    i_o: f64,
}

impl Inertia {
    fn of(m: f64, c: [f64; 2], ic: f64) -> Self {
        Self {
            m,
            h: [m * c[0], m * c[1]],
            i_o: ic + m * (c[0] * c[0] + c[1] * c[1]),
        }
    }
    fn apply(&self, v: V3) -> V3 {
        [
            self.i_o * v[0] - self.h[1] * v[1] + self.h[0] * v[2],
            -self.h[1] * v[0] + self.m * v[1],
            self.h[0] * v[0] + self.m * v[2],
        ]
    }
    fn plus(&self, o: &Inertia) -> Inertia {
        Inertia {
            m: self.m + o.m,
            h: [self.h[0] + o.h[0], self.h[1] + o.h[1]],
            i_o: self.i_o + o.i_o,
        }
    }
}

/// The generic analytic model of a planar tree: the URDF's bodies and joints, gravity, and
/// which passive elements count.
#[derive(Clone, Debug)]
pub struct TreeModel {
    model: PlanarModel,
    gravity: [f64; 2],
    /// Per joint, the joint of its parent body (None when the parent is a fixed root).
    parent_joint: Vec<Option<usize>>,
}

/// Per joint at a configuration: the child's pose, its motion subspace and spatial inertia.
struct Placed {
    poses: Vec<Pose2>,
    s: Vec<V3>,
    inertia: Vec<Inertia>,
}

impl TreeModel {
    /// The model of `model`'s tree under `gravity_mps2` (in the plane, e.g. `[0, −9.81]`).
    /// Loop joints are not part of it (see [`super::loops`]).
    pub fn new(model: &PlanarModel, gravity_mps2: [f64; 2]) -> TreeModel {
        let parent_joint = model
            .joints
            .iter()
            .map(|j| model.links[j.parent].parent_joint)
            .collect();
        TreeModel {
            model: model.clone(),
            gravity: gravity_mps2,
            parent_joint,
        }
    }

    /// The same model with every mass and inertia scaled by `1 + error` (a controller's
    /// imperfect knowledge of the device).
    pub fn with_mass_error(mut self, error: f64) -> TreeModel {
        for l in &mut self.model.links {
            l.mass_kg *= 1.0 + error;
            l.inertia_kgm2 *= 1.0 + error;
        }
        self
    }

    /// The planar model it was made from.
    pub fn model(&self) -> &PlanarModel {
        &self.model
    }

    /// Number of coordinates.
    pub fn ndofs(&self) -> usize {
        self.model.joints.len()
    }

    /// Whether joint `j` is on the path from body `link` to its root.
    pub fn supports(&self, j: usize, link: usize) -> bool {
        let mut at = self.model.links[link].parent_joint;
        while let Some(k) = at {
            if k == j {
                return true;
            }
            at = self.parent_joint[k];
        }
        false
    }

    fn place(&self, q: &[f64]) -> Placed {
        let poses = self.model.forward_kinematics(q);
        let mut s = Vec::with_capacity(self.ndofs());
        let mut inertia = Vec::with_capacity(self.ndofs());
        for j in &self.model.joints {
            let frame = poses[j.parent].compose(&j.parent_from_joint);
            s.push(match j.kind {
                JointKind::Revolute { planar_sign } => {
                    let a = frame.translation;
                    [planar_sign, planar_sign * a[1], -planar_sign * a[0]]
                }
                JointKind::Prismatic { axis } => {
                    let u = frame.rotate(axis);
                    [0.0, u[0], u[1]]
                }
            });
            let l = &self.model.links[j.child];
            let c = poses[j.child].transform_point(l.com_in_link);
            inertia.push(Inertia::of(l.mass_kg, c, l.inertia_kgm2));
        }
        Placed { poses, s, inertia }
    }

    /// The joint-space mass matrix H(q), by the composite-rigid-body algorithm.
    pub fn crba(&self, q: &[f64]) -> DMatrix<f64> {
        let p = self.place(q);
        let n = self.ndofs();
        let mut ic = p.inertia.clone();
        for i in (0..n).rev() {
            if let Some(par) = self.parent_joint[i] {
                ic[par] = ic[par].plus(&ic[i]);
            }
        }
        let mut h = DMatrix::zeros(n, n);
        for i in 0..n {
            let f = ic[i].apply(p.s[i]);
            h[(i, i)] = dot(p.s[i], f);
            let mut j = self.parent_joint[i];
            while let Some(k) = j {
                let v = dot(p.s[k], f);
                h[(i, k)] = v;
                h[(k, i)] = v;
                j = self.parent_joint[k];
            }
        }
        h
    }

    /// Inverse dynamics τ(q, q̇, q̈) by the recursive Newton–Euler algorithm, with gravity when
    /// `with_gravity` (no passive forces).
    pub fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], with_gravity: bool) -> DVector<f64> {
        let p = self.place(q);
        let n = self.ndofs();
        let a0 = if with_gravity {
            [0.0, -self.gravity[0], -self.gravity[1]]
        } else {
            [0.0; 3]
        };
        let mut v = vec![[0.0; 3]; n];
        let mut a = vec![[0.0; 3]; n];
        let mut f = vec![[0.0; 3]; n];
        for i in 0..n {
            let (vp, ap) = match self.parent_joint[i] {
                Some(k) => (v[k], a[k]),
                None => ([0.0; 3], a0),
            };
            let vj = scale(p.s[i], qd[i]);
            v[i] = add(vp, vj);
            a[i] = add(add(ap, scale(p.s[i], qdd[i])), crm(v[i], vj));
            let iv = p.inertia[i].apply(v[i]);
            f[i] = add(p.inertia[i].apply(a[i]), crf(v[i], iv));
        }
        let mut tau = DVector::zeros(n);
        for i in (0..n).rev() {
            tau[i] = dot(p.s[i], f[i]);
            if let Some(k) = self.parent_joint[i] {
                f[k] = add(f[k], f[i]);
            }
        }
        tau
    }

    /// World position of a point fixed to body `link` (`point` in its link frame), m.
    pub fn point(&self, q: &[f64], link: usize, point: [f64; 2]) -> [f64; 2] {
        self.model.forward_kinematics(q)[link].transform_point(point)
    }

    /// The 2 × n Jacobian of that point's world position in q.
    pub fn point_jacobian(&self, q: &[f64], link: usize, point: [f64; 2]) -> DMatrix<f64> {
        let p = self.place(q);
        let x = p.poses[link].transform_point(point);
        let mut jac = DMatrix::zeros(2, self.ndofs());
        for (j, s) in p.s.iter().enumerate() {
            if self.supports(j, link) {
                // Velocity of the point for a unit rate: v_O + ω × x.
                jac[(0, j)] = s[1] - s[0] * x[1];
                jac[(1, j)] = s[2] + s[0] * x[0];
            }
        }
        jac
    }

    /// That point's acceleration at q̈ = 0 (J̇ q̇), m/s².
    pub fn point_bias_acceleration(
        &self,
        q: &[f64],
        qd: &[f64],
        link: usize,
        point: [f64; 2],
    ) -> [f64; 2] {
        let p = self.place(q);
        let x = p.poses[link].transform_point(point);
        let (mut v, mut a) = ([0.0; 3], [0.0; 3]);
        // Walk the joints that support the body in tree order (parents first).
        for (i, s) in p.s.iter().enumerate() {
            if self.supports(i, link) {
                let vj = scale(*s, qd[i]);
                v = add(v, vj);
                a = add(a, crm(v, vj));
            }
        }
        // Classical acceleration of the body point at x: a_O + α × x + ω × ẋ.
        let xd = [v[1] - v[0] * x[1], v[2] + v[0] * x[0]];
        [
            a[1] - a[0] * x[1] - v[0] * xd[1],
            a[2] + a[0] * x[0] + v[0] * xd[0],
        ]
    }

    /// Kinetic energy ½ q̇ᵀ H q̇ and gravitational potential −Σ m g·c, J.
    pub fn energies(&self, q: &[f64], qd: &[f64]) -> (f64, f64) {
        let h = self.crba(q);
        let v = DVector::from_column_slice(qd);
        let kinetic = 0.5 * (v.transpose() * &h * &v)[0];
        let poses = self.model.forward_kinematics(q);
        let potential = self
            .model
            .joints
            .iter()
            .map(|j| {
                let l = &self.model.links[j.child];
                let c = poses[j.child].transform_point(l.com_in_link);
                -l.mass_kg * (self.gravity[0] * c[0] + self.gravity[1] * c[1])
            })
            .sum();
        (kinetic, potential)
    }

    /// The springs' potential, J.
    fn spring_energy(&self, q: &[f64]) -> f64 {
        self.model
            .joints
            .iter()
            .zip(q)
            .filter_map(|(j, &x)| {
                j.spring
                    .map(|s| 0.5 * s.stiffness * (x - s.reference).powi(2))
            })
            .sum()
    }
}

impl AnalyticModel for TreeModel {
    fn coordinates(&self) -> Vec<String> {
        self.model.joints.iter().map(|j| j.name.clone()).collect()
    }
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        self.crba(q)
    }
    fn coriolis(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        self.rnea(q, qd, &vec![0.0; self.ndofs()], false)
    }
    fn gravity(&self, q: &[f64]) -> DVector<f64> {
        let z = vec![0.0; self.ndofs()];
        self.rnea(q, &z, &z, true)
    }
    fn passive(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        DVector::from_iterator(
            self.ndofs(),
            self.model.joints.iter().enumerate().map(|(i, j)| {
                let k = j
                    .spring
                    .map(|s| s.stiffness * (q[i] - s.reference))
                    .unwrap_or(0.0);
                k + j.damping * qd[i]
            }),
        )
    }
    fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let (k, v) = self.energies(q, qd);
        k + v + self.spring_energy(q)
    }
    fn printed(&self) -> Vec<PrintedEntry> {
        Vec::new()
    }
    fn acceleration(&self, q: &[f64], qd: &[f64], tau: &DVector<f64>) -> DVector<f64> {
        let bias = self.rnea(q, qd, &vec![0.0; self.ndofs()], true);
        let rhs = tau - bias - self.passive(q, qd);
        self.crba(q)
            .cholesky()
            .map(|c| c.solve(&rhs))
            .unwrap_or_else(|| DVector::from_element(rhs.len(), f64::NAN))
    }
}
