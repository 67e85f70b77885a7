//! The engine's mass matrix, gravity and Coriolis forces identified from its response to unit
//! generalised forces over one tiny step, and the derived model and the paper's printed
//! entries checked against them.

use super::{Experiment, Identification, Mismatch, Quantity};
use crate::error::{Error, Result};
use crate::model::PlanarModel;
use crate::physics::{PhysicsSettings, World};
use nalgebra::{DMatrix, DVector};

/// The model with nothing but inertia: no damping, friction, springs or limits (for
/// identification).
fn bare(model: &PlanarModel) -> PlanarModel {
    let mut m = model.clone();
    for j in &mut m.joints {
        j.damping = 0.0;
        j.friction = 0.0;
        j.spring = None;
        j.limits = None;
    }
    m
}

/// One step of `IDENT_DT` from (q, q̇) with efforts `tau`; returns the rate change per second.
fn response(
    model: &PlanarModel,
    gravity: [f64; 2],
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<DVector<f64>> {
    const IDENT_DT: f64 = 1e-7;
    let settings = PhysicsSettings {
        dt_s: IDENT_DT,
        solver_iterations: 4,
        gravity_mps2: gravity,
        ..PhysicsSettings::default()
    };
    let mut w = World::new(model, &settings)?;
    w.set_state(q, qd)?;
    for (j, t) in tau.iter().enumerate() {
        if *t != 0.0 {
            w.apply_joint_effort(j, *t);
        }
    }
    w.step();
    let mut v = vec![0.0; q.len()];
    w.joint_velocities(&mut v);
    Ok(DVector::from_iterator(
        q.len(),
        v.iter().zip(qd).map(|(a, b)| (a - b) / IDENT_DT),
    ))
}

/// The engine's mass matrix at q, from its accelerations under unit generalised forces.
pub fn identify_mass_matrix(model: &PlanarModel, q: &[f64]) -> Result<DMatrix<f64>> {
    let m = bare(model);
    let n = q.len();
    let zero = vec![0.0; n];
    let mut inv = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut tau = vec![0.0; n];
        tau[j] = 1.0;
        let a = response(&m, [0.0, 0.0], q, &zero, &tau)?;
        inv.set_column(j, &a);
    }
    inv.try_inverse()
        .ok_or_else(|| Error::Simulation("identified inverse mass matrix is singular".into()))
}

/// The engine's gravity forces at q: g = −M q̈ at rest with no input.
pub fn identify_gravity(
    model: &PlanarModel,
    gravity: [f64; 2],
    q: &[f64],
    m: &DMatrix<f64>,
) -> Result<DVector<f64>> {
    let zero = vec![0.0; q.len()];
    Ok(-(m * response(&bare(model), gravity, q, &zero, &zero)?))
}

/// The engine's Coriolis forces at (q, q̇) without gravity: c = −M q̈.
pub fn identify_coriolis(
    model: &PlanarModel,
    q: &[f64],
    qd: &[f64],
    m: &DMatrix<f64>,
) -> Result<DVector<f64>> {
    let zero = vec![0.0; q.len()];
    Ok(-(m * response(&bare(model), [0.0, 0.0], q, qd, &zero)?))
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-12)
}

/// The engine's mass matrix, gravity and Coriolis forces identified at the experiment's
/// states, against the derived model's and the paper's printed entries.
pub fn identify(exp: &Experiment) -> Result<Identification> {
    let printed = exp.analytic.printed();
    let mut printed_err = vec![0.0f64; printed.len()];
    let (mut m_err, mut g_err, mut c_err) = (0.0f64, 0.0f64, 0.0f64);
    for (q, qd) in &exp.identification_states {
        let m_engine = identify_mass_matrix(exp.model, q)?;
        let g_engine = identify_gravity(exp.model, exp.physics.gravity_mps2, q, &m_engine)?;
        let c_engine = identify_coriolis(exp.model, q, qd, &m_engine)?;
        let m_model = exp.analytic.mass_matrix(q);
        let m_scale = m_engine.amax();
        let g_scale = g_engine.amax();
        let c_scale = c_engine.amax();
        m_err = m_err.max((&m_model - &m_engine).amax() / m_scale.max(1e-12));
        g_err = g_err.max((exp.analytic.gravity(q) - &g_engine).amax() / g_scale.max(1e-12));
        c_err = c_err.max((exp.analytic.coriolis(q, qd) - &c_engine).amax() / c_scale.max(1e-12));
        for (k, p) in printed.iter().enumerate() {
            let v = (p.value)(q, qd);
            let e = match p.quantity {
                Quantity::Mass(i, j) => rel(
                    v,
                    m_engine[(i, j)],
                    m_engine[(i, j)].abs().max(1e-3 * m_scale),
                ),
                Quantity::Gravity(i) => rel(v, g_engine[i], g_engine[i].abs().max(1e-3 * g_scale)),
                Quantity::Coriolis(i) => rel(v, c_engine[i], c_engine[i].abs().max(1e-3 * c_scale)),
            };
            printed_err[k] = printed_err[k].max(e);
        }
    }
    Ok(Identification {
        mass_matrix_max_rel_error: m_err,
        gravity_max_rel_error: g_err,
        coriolis_max_rel_error: c_err,
        printed: printed
            .iter()
            .zip(printed_err)
            .map(|(p, e)| Mismatch {
                equation: p.equation.clone(),
                entry: p.entry.clone(),
                max_rel_error: e,
            })
            .collect(),
    })
}
