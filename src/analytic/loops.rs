//! A closed planar linkage projected onto independent coordinates: the tree's equations of
//! motion ([`super::tree::TreeModel`]) under the loop joints' constraints, as Simbody and Drake
//! treat constraints in their "assembly" step, here by a numerical position analysis.
//!
//! Each loop joint pins two points: `φ(q) = p_a(q) − p_b(q) = 0`, two equations per loop. With
//! the coordinates split into `k` independent ones `u` (chosen: the actuated joints) and the
//! dependent rest `w`, Newton's method on `φ(u, w) = 0` for `w` at fixed `u` assembles the
//! linkage; `Φ_w` must be square and regular there (a singular pose is an error naming it).
//! Velocities follow from `Φ q̇ = 0`: `q̇ = G u̇` with `G = [I; −Φ_w⁻¹ Φ_u]` (rows in the tree's
//! joint order), and accelerations `q̈ = G ü + γ` with `γ_w = −Φ_w⁻¹ (J̇q̇)` of the pins. The
//! reduced model is then
//!
//! `Gᵀ H G ü + Gᵀ (C + H γ) + Gᵀ g = Gᵀ τ`,
//!
//! d'Alembert's principle in the independent coordinates. Newton starts each solve from the
//! last pose it assembled (the reference at first, and again after a failed solve or a
//! clone), so it follows the assembly branch continuously along a motion (from one fixed
//! start, a long motion's solve falls into the other branch or fails); the same sequence of
//! calls gives the same poses, bit for bit.

use super::tree::TreeModel;
use super::{AnalyticModel, PrintedEntry};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};
use std::sync::Mutex;

/// Newton's tolerance on the loop gaps, m.
pub const ASSEMBLY_TOLERANCE_M: f64 = 1e-12;

/// A tree with loop constraints in independent coordinates.
#[derive(Debug)]
pub struct Projection {
    tree: TreeModel,
    independent: Vec<usize>,
    dependent: Vec<usize>,
    reference: Vec<f64>,
    /// The last pose assembled: the next solve's start.
    last: Mutex<Vec<f64>>,
}

impl Clone for Projection {
    /// A clone starts its solves from the reference again (so that a run's poses do not
    /// depend on what another run solved before).
    fn clone(&self) -> Self {
        Projection {
            tree: self.tree.clone(),
            independent: self.independent.clone(),
            dependent: self.dependent.clone(),
            reference: self.reference.clone(),
            last: Mutex::new(self.reference.clone()),
        }
    }
}

impl Projection {
    /// The projection of `tree` (with its model's loops) onto the joints `independent`, every
    /// solve starting at the tree's coordinates `reference` (an assembled pose, or near one).
    /// The loops' constraints must number as many as the dependent joints.
    pub fn new(tree: TreeModel, independent: Vec<usize>, reference: Vec<f64>) -> Result<Self> {
        let m = tree.model();
        let err = |message: String| Error::Urdf {
            file: m.source.clone(),
            message,
        };
        let n = m.ndofs();
        if independent.iter().any(|&i| i >= n) {
            return Err(err("an independent coordinate is not a joint".into()));
        }
        let dependent: Vec<usize> = (0..n).filter(|i| !independent.contains(i)).collect();
        let constraints = 2 * m.loops.len();
        if constraints != dependent.len() {
            let names: Vec<&str> = independent
                .iter()
                .map(|&i| m.joints[i].name.as_str())
                .collect();
            return Err(err(format!(
                "{} loop joint(s) give {constraints} constraint equations, but with the independent coordinates [{}] {} of the {n} joints are dependent: the actuated joints must be the linkage's degrees of freedom ({} of them)",
                m.loops.len(),
                names.join(", "),
                dependent.len(),
                n.saturating_sub(constraints)
            )));
        }
        let mut p = Projection {
            tree,
            independent,
            dependent,
            reference: Vec::new(),
            last: Mutex::new(reference.clone()),
        };
        let u: Vec<f64> = p.independent.iter().map(|&i| reference[i]).collect();
        p.reference = reference;
        p.reference = p.assemble(&u)?;
        p.restart();
        Ok(p)
    }

    /// The tree's model.
    pub fn tree(&self) -> &TreeModel {
        &self.tree
    }

    /// The independent joints.
    pub fn independent(&self) -> &[usize] {
        &self.independent
    }

    /// The assembled reference pose (every joint).
    pub fn reference(&self) -> &[f64] {
        &self.reference
    }

    /// The loop gaps φ(q) (two per loop), m.
    pub fn constraint(&self, q: &[f64]) -> DVector<f64> {
        let m = self.tree.model();
        let mut phi = DVector::zeros(2 * m.loops.len());
        for (i, c) in m.loops.iter().enumerate() {
            let a = self.tree.point(q, c.link_a, c.point_a);
            let b = self.tree.point(q, c.link_b, c.point_b);
            phi[2 * i] = a[0] - b[0];
            phi[2 * i + 1] = a[1] - b[1];
        }
        phi
    }

    /// Φ = ∂φ/∂q.
    pub fn constraint_jacobian(&self, q: &[f64]) -> DMatrix<f64> {
        let m = self.tree.model();
        let mut j = DMatrix::zeros(2 * m.loops.len(), m.ndofs());
        for (i, c) in m.loops.iter().enumerate() {
            let d = self.tree.point_jacobian(q, c.link_a, c.point_a)
                - self.tree.point_jacobian(q, c.link_b, c.point_b);
            j.rows_mut(2 * i, 2).copy_from(&d);
        }
        j
    }

    fn columns(&self, m: &DMatrix<f64>, cols: &[usize]) -> DMatrix<f64> {
        DMatrix::from_fn(m.nrows(), cols.len(), |r, c| m[(r, cols[c])])
    }

    /// The next solve starts from the reference again.
    pub fn restart(&self) {
        if let Ok(mut last) = self.last.lock() {
            last.clone_from(&self.reference);
        }
    }

    /// Every joint's coordinate with the independent ones at `u`: Newton from the last pose
    /// assembled (or the reference), the pose kept for the next solve.
    pub fn assemble(&self, u: &[f64]) -> Result<Vec<f64>> {
        let start = match self.last.lock() {
            Ok(last) => last.clone(),
            Err(_) => self.reference.clone(),
        };
        let solved = self.assemble_from(start, u);
        if let Ok(mut last) = self.last.lock() {
            match &solved {
                Ok(q) => last.clone_from(q),
                Err(_) => last.clone_from(&self.reference),
            }
        }
        solved
    }

    fn assemble_from(&self, mut q: Vec<f64>, u: &[f64]) -> Result<Vec<f64>> {
        for (k, &i) in self.independent.iter().enumerate() {
            q[i] = u[k];
        }
        if self.dependent.is_empty() {
            return Ok(q);
        }
        for _ in 0..50 {
            let phi = self.constraint(&q);
            if phi.amax() < ASSEMBLY_TOLERANCE_M {
                return Ok(q);
            }
            let jw = self.columns(&self.constraint_jacobian(&q), &self.dependent);
            let step = jw.lu().solve(&(-phi)).ok_or_else(|| self.singular(&q))?;
            for (k, &i) in self.dependent.iter().enumerate() {
                q[i] += step[k];
            }
        }
        if self.constraint(&q).amax() < 1e3 * ASSEMBLY_TOLERANCE_M {
            return Ok(q);
        }
        Err(self.singular(&q))
    }

    fn singular(&self, q: &[f64]) -> Error {
        let m = self.tree.model();
        let at: Vec<String> = self
            .independent
            .iter()
            .map(|&i| format!("{} = {:.2} deg", m.joints[i].name, q[i].to_degrees()))
            .collect();
        Error::Simulation(format!(
            "{}: the loops do not assemble at {} (a singular or unreachable pose)",
            m.source,
            at.join(", ")
        ))
    }

    /// G (n × k): q̇ = G u̇ at q.
    pub fn velocity_map(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        let n = self.tree.ndofs();
        let k = self.independent.len();
        let phi = self.constraint_jacobian(q);
        let jw = self.columns(&phi, &self.dependent);
        let ju = self.columns(&phi, &self.independent);
        let lu = jw.lu();
        let gw = lu.solve(&(-ju)).ok_or_else(|| self.singular(q))?;
        let mut g = DMatrix::zeros(n, k);
        for (c, &i) in self.independent.iter().enumerate() {
            g[(i, c)] = 1.0;
        }
        for (r, &i) in self.dependent.iter().enumerate() {
            for c in 0..k {
                g[(i, c)] = gw[(r, c)];
            }
        }
        Ok(g)
    }

    /// Every joint's coordinates and rates at the independent state (u, u̇).
    pub fn full_state(&self, u: &[f64], ud: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        let q = self.assemble(u)?;
        let g = self.velocity_map(&q)?;
        let qd = &g * DVector::from_column_slice(ud);
        Ok((q, qd.as_slice().to_vec()))
    }

    /// γ: q̈ at ü = 0 (the dependent joints' part of it), at (q, q̇).
    fn gamma(&self, q: &[f64], qd: &[f64]) -> Result<DVector<f64>> {
        let m = self.tree.model();
        let mut bias = DVector::zeros(2 * m.loops.len());
        for (i, c) in m.loops.iter().enumerate() {
            let a = self
                .tree
                .point_bias_acceleration(q, qd, c.link_a, c.point_a);
            let b = self
                .tree
                .point_bias_acceleration(q, qd, c.link_b, c.point_b);
            bias[2 * i] = a[0] - b[0];
            bias[2 * i + 1] = a[1] - b[1];
        }
        let jw = self.columns(&self.constraint_jacobian(q), &self.dependent);
        let gw = jw.lu().solve(&(-bias)).ok_or_else(|| self.singular(q))?;
        let mut gamma = DVector::zeros(self.tree.ndofs());
        for (r, &i) in self.dependent.iter().enumerate() {
            gamma[i] = gw[r];
        }
        Ok(gamma)
    }

    /// The reduced mass matrix Gᵀ H G, velocity terms Gᵀ (C + H γ), gravity Gᵀ g and passive
    /// forces Gᵀ (d + k) at the independent state; NaN where the linkage does not assemble.
    pub fn reduced(&self, u: &[f64], ud: &[f64]) -> Reduced {
        let k = self.independent.len();
        let nan = || Reduced {
            mass: DMatrix::from_element(k, k, f64::NAN),
            velocity: DVector::from_element(k, f64::NAN),
            gravity: DVector::from_element(k, f64::NAN),
            passive: DVector::from_element(k, f64::NAN),
        };
        let Ok((q, qd)) = self.full_state(u, ud) else {
            return nan();
        };
        let (Ok(g), Ok(gamma)) = (self.velocity_map(&q), self.gamma(&q, &qd)) else {
            return nan();
        };
        let h = self.tree.crba(&q);
        let gt = g.transpose();
        let c = self.tree.coriolis(&q, &qd) + &h * gamma;
        Reduced {
            mass: &gt * &h * &g,
            velocity: &gt * c,
            gravity: &gt * self.tree.gravity(&q),
            passive: &gt * self.tree.passive(&q, &qd),
        }
    }
}

/// The reduced model's terms at one state ([`Projection::reduced`]).
#[derive(Clone, Debug)]
pub struct Reduced {
    /// Gᵀ H G.
    pub mass: DMatrix<f64>,
    /// Gᵀ (C + H γ).
    pub velocity: DVector<f64>,
    /// Gᵀ g.
    pub gravity: DVector<f64>,
    /// Gᵀ (d + k).
    pub passive: DVector<f64>,
}

impl AnalyticModel for Projection {
    fn coordinates(&self) -> Vec<String> {
        let m = self.tree.model();
        self.independent
            .iter()
            .map(|&i| m.joints[i].name.clone())
            .collect()
    }
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        self.reduced(q, &vec![0.0; q.len()]).mass
    }
    fn coriolis(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        self.reduced(q, qd).velocity
    }
    fn gravity(&self, q: &[f64]) -> DVector<f64> {
        self.reduced(q, &vec![0.0; q.len()]).gravity
    }
    fn passive(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        self.reduced(q, qd).passive
    }
    fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        match self.full_state(q, qd) {
            Ok((fq, fqd)) => self.tree.energy(&fq, &fqd),
            Err(_) => f64::NAN,
        }
    }
    fn printed(&self) -> Vec<PrintedEntry> {
        Vec::new()
    }
    fn acceleration(&self, q: &[f64], qd: &[f64], tau: &DVector<f64>) -> DVector<f64> {
        let r = self.reduced(q, qd);
        let rhs = tau - r.velocity - r.gravity - r.passive;
        r.mass
            .lu()
            .solve(&rhs)
            .unwrap_or_else(|| DVector::from_element(rhs.len(), f64::NAN))
    }
}
