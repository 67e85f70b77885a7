//! The papers' analytic models and their integrators, independent of the physics engine.
//!
//! [`AnalyticModel`] is the interface every robot's Lagrangian implements, for any number of
//! coordinates: the cable leg's 2-DOF `M(θ)θ̈ + C θ̇ + Kθ + g = B f + τ`, a 1-DOF limb driven by
//! cable forces, or a 1-DOF closed-loop linkage `I(θ)θ̈ + ½ I′(θ) θ̇² + ∂V/∂θ = T` (mass matrix
//! `[I(θ)]`, Coriolis `[½ I′(θ) θ̇²]`, gravity `[∂V/∂θ]`).
//!
//! [`tree`] is the generic model of any planar tree read from its URDF (Featherstone's CRBA and
//! RNEA), [`loops`] its projection onto independent coordinates for a closed linkage.

pub mod loops;
pub mod tree;

use nalgebra::{DMatrix, DVector};

/// A paper's Lagrangian model `M(q) q̈ + c(q, q̇) + d(q̇) + k(q) + g(q) = Q`.
pub trait AnalyticModel {
    /// Names of the generalised coordinates (the URDF joint names).
    fn coordinates(&self) -> Vec<String>;
    /// Mass matrix M(q).
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64>;
    /// Coriolis and centrifugal forces c(q, q̇).
    fn coriolis(&self, q: &[f64], qd: &[f64]) -> DVector<f64>;
    /// Gravity forces g(q).
    fn gravity(&self, q: &[f64]) -> DVector<f64>;
    /// Passive joint forces: springs and damping, d(q̇) + k(q).
    fn passive(&self, q: &[f64], qd: &[f64]) -> DVector<f64>;
    /// Total mechanical energy, J.
    fn energy(&self, q: &[f64], qd: &[f64]) -> f64;
    /// The paper's printed matrices, entry by entry, as printed.
    fn printed(&self) -> Vec<PrintedEntry>;
    /// q̈ for generalised inputs `tau`.
    fn acceleration(&self, q: &[f64], qd: &[f64], tau: &DVector<f64>) -> DVector<f64> {
        let rhs = tau - self.coriolis(q, qd) - self.gravity(q) - self.passive(q, qd);
        self.mass_matrix(q)
            .lu()
            .solve(&rhs)
            .unwrap_or_else(|| DVector::from_element(rhs.len(), f64::NAN))
    }
}

/// What a printed entry is an entry of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// M(q)[i, j].
    Mass(usize, usize),
    /// `c(q, q̇)[i]` (the printed C′ times q̇).
    Coriolis(usize),
    /// `g(q)[i]`.
    Gravity(usize),
}

/// A scalar function of the state (q, q̇).
pub type StateFn = Box<dyn Fn(&[f64], &[f64]) -> f64>;

/// Generalised inputs of an analytic model at (t, q, q̇).
pub type InputFn<'a> = &'a dyn Fn(f64, &[f64], &[f64]) -> DVector<f64>;

/// One entry of a printed matrix, evaluated as printed.
pub struct PrintedEntry {
    /// Equation label, e.g. `(8)`.
    pub equation: String,
    /// Entry label, e.g. `M11`.
    pub entry: String,
    /// Which engine quantity it must equal.
    pub quantity: Quantity,
    /// Its value at (q, q̇).
    pub value: StateFn,
}

/// One classical Runge–Kutta (RK4) step of `ẋ = f(t, x)` from `(t, x)` over `dt`, for a state
/// of any size (an analytic model's is (q, q̇)).
pub fn rk4_step(f: &dyn Fn(f64, &[f64]) -> Vec<f64>, t: f64, x: &[f64], dt: f64) -> Vec<f64> {
    let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x + s * y).collect()
    };
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * dt, &add(x, &k1, 0.5 * dt));
    let k3 = f(t + 0.5 * dt, &add(x, &k2, 0.5 * dt));
    let k4 = f(t + dt, &add(x, &k3, dt));
    (0..x.len())
        .map(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_is_fourth_order_on_a_harmonic_oscillator() {
        let f = |_t: f64, x: &[f64]| vec![x[1], -x[0]];
        let err = |dt: f64| {
            let n = (1.0 / dt).round() as usize;
            let mut x = vec![1.0, 0.0];
            for i in 0..n {
                x = rk4_step(&f, i as f64 * dt, &x, dt);
            }
            (x[0] - 1f64.cos()).abs()
        };
        let order = (err(0.1) / err(0.05)).log2();
        assert!((order - 4.0).abs() < 0.2, "observed order {order}");
    }
}
