//! The paper's Lagrangian model of the 2-link leg with four cables, derived from the energies
//! (3)–(4) and the virtual work (5), in the paper's coordinates.
//!
//! # Axes: paper ↔ URDF
//! The paper's x points **down** (gravity is +x: P.E. = −m g x, Eq. 4) and its y points
//! **backwards** (w > 0 "behind the limb" is +y at θ = 0, and θ₁ < 0 lifts the thigh forwards).
//! URDF's x is forward and z up, so with the hip at the origin
//!
//! ```text
//! x_urdf = −y_paper,   z_urdf = −x_paper       (an involution: the inverse is the same map)
//! ```
//!
//! a reflection, so the paper's counter-clockwise θ is a right-handed rotation about URDF's **+y**:
//! both joints have axis `0 1 0`. A cuff at (d along the segment, w across it) sits at
//! `xyz = (−w, 0, −d)` in its segment's frame, and a world anchor (Pₓ, P_y) at
//! `xyz = (−P_y, 0, −Pₓ)` relative to the hip.
//!
//! # Where the printed equations disagree with the derivation
//! - (8): M₁₁ carries `m₂c₂l₁cos θ₂` once; the kinetic energy (3) gives **2**·m₂c₂l₁cos θ₂.
//! - (13)–(14): B as printed is ∂|rᵢ|/∂θⱼ, the rate of change of cable length; the virtual work
//!   (5) of a tension fᵢ is −fᵢ δ|rᵢ|, so the generalised force is **−**B f, not +B f. Here
//!   [`LegModel::cable_jacobian`] returns the moment arms −∂|rᵢ|/∂θⱼ so that Q = B f.
//!   The printed index order is also inconsistent (Bᵢⱼ with i the cable, but B is 2 × 4).
//! - (12): the printed C′ is not the Christoffel form but C′θ̇ is the correct Coriolis vector.

use nalgebra::{Matrix2, Matrix2x4, Vector2};

/// Which segment a cable's cuff is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Segment {
    /// Thigh (moves with θ₁).
    Thigh,
    /// Shank (moves with θ₁ and θ₂).
    Shank,
}

/// Table 1: the leg's inertial and passive parameters (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegParams {
    /// Segment masses m₁, m₂, kg.
    pub mass_kg: [f64; 2],
    /// Thigh length l₁ (hip to knee), m.
    pub thigh_length_m: f64,
    /// COM distances c₁, c₂ from the proximal joint, m.
    pub com_m: [f64; 2],
    /// Moments of inertia about the COMs, m·R², kg·m².
    pub inertia_kgm2: [f64; 2],
    /// Joint spring stiffnesses K₁, K₂, N·m/rad.
    pub stiffness_nm_per_rad: [f64; 2],
    /// Joint damping C₁, C₂ (C″), N·m·s/rad.
    pub damping_nms_per_rad: [f64; 2],
    /// Gravity, m/s².
    pub gravity_mps2: f64,
}

/// One cable in the paper's terms (Table 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableGeometry {
    /// Segment of the cuff.
    pub segment: Segment,
    /// Distance of the cuff along the segment from its proximal joint, m.
    pub d_m: f64,
    /// Offset across the segment, positive behind, m.
    pub w_m: f64,
    /// World anchor (Pₓ, P_y) in paper coordinates relative to the hip, m.
    pub anchor_m: [f64; 2],
}

/// The analytic leg-and-cables model.
#[derive(Clone, Debug, PartialEq)]
pub struct LegModel {
    /// Table 1.
    pub params: LegParams,
    /// Table 2, in cable order.
    pub cables: Vec<CableGeometry>,
}

/// Maps a paper-frame point to the URDF plane (x forward, z up) and back (it is an involution).
pub fn paper_to_plane(p: [f64; 2]) -> [f64; 2] {
    [-p[1], -p[0]]
}

fn e(angle: f64) -> Vector2<f64> {
    Vector2::new(angle.cos(), angle.sin())
}
fn n(angle: f64) -> Vector2<f64> {
    Vector2::new(-angle.sin(), angle.cos())
}

impl LegModel {
    /// Mass matrix M(θ) from the kinetic energy (3).
    pub fn mass_matrix(&self, q: &[f64; 2]) -> Matrix2<f64> {
        let p = &self.params;
        let [m1, m2] = p.mass_kg;
        let [c1, c2] = p.com_m;
        let [i1, i2] = p.inertia_kgm2;
        let l1 = p.thigh_length_m;
        let cos2 = q[1].cos();
        let m22 = m2 * c2 * c2 + i2;
        let m12 = m22 + m2 * l1 * c2 * cos2;
        let m11 = m1 * c1 * c1 + i1 + m2 * l1 * l1 + m22 + 2.0 * m2 * l1 * c2 * cos2;
        Matrix2::new(m11, m12, m12, m22)
    }

    /// Coriolis and centrifugal vector C′(θ, θ̇)θ̇.
    pub fn coriolis(&self, q: &[f64; 2], qd: &[f64; 2]) -> Vector2<f64> {
        let h =
            self.params.mass_kg[1] * self.params.thigh_length_m * self.params.com_m[1] * q[1].sin();
        Vector2::new(
            -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            h * qd[0] * qd[0],
        )
    }

    /// Gravity vector g(θ) = ∂(P.E.)/∂θ without the springs (Eq. 7).
    pub fn gravity(&self, q: &[f64; 2]) -> Vector2<f64> {
        let p = &self.params;
        let g = p.gravity_mps2;
        let [m1, m2] = p.mass_kg;
        let [c1, c2] = p.com_m;
        let s3 = (q[0] + q[1]).sin();
        Vector2::new(
            (m1 * c1 + m2 * p.thigh_length_m) * g * q[0].sin() + m2 * c2 * g * s3,
            m2 * c2 * g * s3,
        )
    }

    /// Spring torques Kθ.
    pub fn spring(&self, q: &[f64; 2]) -> Vector2<f64> {
        let k = self.params.stiffness_nm_per_rad;
        Vector2::new(k[0] * q[0], k[1] * q[1])
    }

    /// Damping torques C″θ̇.
    pub fn damping(&self, qd: &[f64; 2]) -> Vector2<f64> {
        let c = self.params.damping_nms_per_rad;
        Vector2::new(c[0] * qd[0], c[1] * qd[1])
    }

    /// Cuff position of cable `i` in paper coordinates (hip at the origin).
    pub fn attachment(&self, q: &[f64; 2], i: usize) -> [f64; 2] {
        let c = &self.cables[i];
        let a = match c.segment {
            Segment::Thigh => c.d_m * e(q[0]) + c.w_m * n(q[0]),
            Segment::Shank => {
                let t3 = q[0] + q[1];
                self.params.thigh_length_m * e(q[0]) + c.d_m * e(t3) + c.w_m * n(t3)
            }
        };
        [a.x, a.y]
    }

    /// Knee position in paper coordinates.
    pub fn knee(&self, q: &[f64; 2]) -> [f64; 2] {
        let k = self.params.thigh_length_m * e(q[0]);
        [k.x, k.y]
    }

    /// Moment arms B(θ): generalised force (N·m) per newton of tension in each cable
    /// (B = −∂|rᵢ|/∂θ, see the module docs on the sign of Eq. 13).
    pub fn cable_jacobian(&self, q: &[f64; 2]) -> Matrix2x4<f64> {
        let mut b = Matrix2x4::zeros();
        for (i, c) in self.cables.iter().enumerate() {
            let a = self.attachment(q, i);
            let u = Vector2::new(c.anchor_m[0] - a[0], c.anchor_m[1] - a[1]);
            let len = u.norm();
            if len <= 0.0 {
                continue;
            }
            let u = u / len;
            match c.segment {
                Segment::Thigh => {
                    let da1 = c.d_m * n(q[0]) - c.w_m * e(q[0]);
                    b[(0, i)] = u.dot(&da1);
                }
                Segment::Shank => {
                    let t3 = q[0] + q[1];
                    let da2 = c.d_m * n(t3) - c.w_m * e(t3);
                    let da1 = self.params.thigh_length_m * n(q[0]) + da2;
                    b[(0, i)] = u.dot(&da1);
                    b[(1, i)] = u.dot(&da2);
                }
            }
        }
        b
    }

    /// Forward dynamics of (14): θ̈ for joint torques `tau` (cables, patient, resistive, all
    /// generalised forces on θ).
    pub fn acceleration(&self, q: &[f64; 2], qd: &[f64; 2], tau: &Vector2<f64>) -> Vector2<f64> {
        let rhs = tau - self.coriolis(q, qd) - self.damping(qd) - self.spring(q) - self.gravity(q);
        self.mass_matrix(q)
            .lu()
            .solve(&rhs)
            .unwrap_or_else(|| Vector2::new(f64::NAN, f64::NAN))
    }

    /// Total mechanical energy: kinetic + gravity + springs, J (zero hanging at rest).
    pub fn energy(&self, q: &[f64; 2], qd: &[f64; 2]) -> f64 {
        let v = Vector2::new(qd[0], qd[1]);
        let ke = 0.5 * v.dot(&(self.mass_matrix(q) * v));
        let p = &self.params;
        let [m1, m2] = p.mass_kg;
        let [c1, c2] = p.com_m;
        let x1 = c1 * q[0].cos();
        let x2 = p.thigh_length_m * q[0].cos() + c2 * (q[0] + q[1]).cos();
        let pe_g =
            -m1 * p.gravity_mps2 * (x1 - c1) - m2 * p.gravity_mps2 * (x2 - p.thigh_length_m - c2);
        let k = p.stiffness_nm_per_rad;
        ke + pe_g + 0.5 * k[0] * q[0] * q[0] + 0.5 * k[1] * q[1] * q[1]
    }

    /// This model with every inertial and passive parameter scaled by `1 + eᵢ`, where each
    /// relative error eᵢ comes from `draw` (used for the controller's imperfect estimate).
    pub fn perturbed(&self, mut draw: impl FnMut() -> f64) -> LegModel {
        let mut m = self.clone();
        let p = &mut m.params;
        for x in p
            .mass_kg
            .iter_mut()
            .chain(p.com_m.iter_mut())
            .chain(p.inertia_kgm2.iter_mut())
            .chain(p.stiffness_nm_per_rad.iter_mut())
            .chain(p.damping_nms_per_rad.iter_mut())
        {
            *x *= 1.0 + draw();
        }
        m
    }
}
