//! `rehabsim validate` for a device: the free swing of its URDF's generic model (CRBA and
//! RNEA, [`crate::analytic::tree`]) by RK4 against rapier, with the convergence order and the
//! engine's identified M, g and Coriolis forces; for a device with loops, the model projected
//! onto its actuated joints ([`crate::analytic::loops`]) against the engine joint by joint
//! (the engine's mass matrix of a constrained tree is not identified: the report says so).
//! Motors give no effort; springs, damping and limits are off unless `[validate] passive`.

use super::setup::Setup;
use crate::analytic::loops::Projection;
use crate::analytic::tree::TreeModel;
use crate::error::Result;
use crate::model::PlanarModel;
use crate::physics::World;
use crate::scenario::Scenario;
use crate::validate::{
    compare_reduced, validate, Drive, Experiment, Identification, ReducedExperiment, Report,
};
use nalgebra::DVector;

/// The validation of a device scenario with `[validate]`.
pub fn run(scenario: &Scenario) -> Result<(Report, PlanarModel)> {
    let setup = Setup::new(scenario)?;
    let v = setup.file.validate.clone().ok_or_else(|| {
        scenario.error("a device validation needs [validate] with initial.<joint>_deg")
    })?;
    let mut model = setup.device.clone();
    if !v.passive {
        for j in &mut model.joints {
            j.spring = None;
            j.damping = 0.0;
            j.limits = None;
            j.friction = 0.0;
        }
    }
    let g = [0.0, -setup.file.physics.gravity_mps2];
    let (q0, qd0) =
        crate::cosim::initial::joint_state(&model, &v.initial, scenario, "validate.initial", &[])?;
    let n = model.ndofs();
    let duration_s = match v.duration_s {
        Some(d) => {
            scenario.check_range("validate.duration_s", d, 1e-3..1e4, "a duration > 0, s")?;
            d
        }
        None => scenario.meta.duration_s,
    };
    let substeps = v.reference_substeps.unwrap_or(10);
    let tree = TreeModel::new(&model, g);
    if model.loops.is_empty() {
        let none = |_t: f64, _q: &[f64], _qd: &[f64]| DVector::zeros(n);
        let physics_input = |_t: f64, _w: &mut World| {};
        let states = vec![(q0.iter().map(|x| x + 0.1).collect(), vec![0.5; n])];
        let exp = Experiment {
            name: setup.file.scenario.name.clone(),
            robot: super::NAME.into(),
            model: &model,
            analytic: &tree,
            physics: setup.file.physics.settings(),
            q0: q0.clone(),
            qd0: qd0.clone(),
            duration_s,
            reference_substeps: substeps,
            conservative: !v.passive,
            analytic_input: &none,
            physics_input: &physics_input,
            identification_states: states,
        };
        let report = validate(&exp, true)?;
        return Ok((report, model));
    }
    let joints: Vec<usize> = setup.hardware.motors.iter().map(|m| m.joint).collect();
    let p = Projection::new(tree, joints.clone(), q0.clone())?;
    let full = |u: &[f64], ud: &[f64]| p.full_state(u, ud);
    let u0: Vec<f64> = joints.iter().map(|&j| p.reference()[j]).collect();
    let exp = ReducedExperiment {
        model: &model,
        analytic: &p,
        joints: joints.clone(),
        full: &full,
        physics: setup.file.physics.settings(),
        q0: u0,
        qd0: joints.iter().map(|&j| qd0[j]).collect(),
        duration_s,
        sample_period_s: setup.file.physics.dt_s,
        reference_substeps: substeps,
    };
    let k = joints.len();
    let c = compare_reduced(&exp, Drive::Open(&|_| vec![0.0; k]), true)?;
    let mut notes = vec![(
        "identification".into(),
        "not run: a constrained tree has no joint-space mass matrix to identify; the trajectories compare the projected model joint by joint".into(),
    )];
    notes.extend(loop_notes(&p, &c.physics, &c.analytic));
    let id = Identification {
        mass_matrix_max_rel_error: f64::NAN,
        gravity_max_rel_error: f64::NAN,
        coriolis_max_rel_error: f64::NAN,
        printed: Vec::new(),
    };
    Ok((
        Report::new(
            setup.file.scenario.name.clone(),
            super::NAME.into(),
            c,
            id,
            notes,
        ),
        model,
    ))
}

/// The engine's loop gaps over the swing, and where the reference left the projected model's
/// domain (a singular pose: the dependent joints' constraint Jacobian loses rank) if it did.
fn loop_notes(
    p: &Projection,
    engine: &crate::validate::Trajectory,
    reference: &crate::validate::Trajectory,
) -> Vec<(String, String)> {
    let gap_mm = engine
        .q
        .iter()
        .map(|q| {
            let phi = p.constraint(q);
            (0..phi.len() / 2)
                .map(|i| phi[2 * i].hypot(phi[2 * i + 1]))
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
        * 1e3;
    let mut notes = vec![(
        "loop gaps".into(),
        format!("engine's largest loop gap over the swing: {gap_mm:.5} mm"),
    )];
    let lost = reference
        .t
        .iter()
        .zip(&reference.q)
        .find(|(_, q)| q.iter().any(|x| !x.is_finite()));
    if let Some((t, _)) = lost {
        notes.push((
            "domain".into(),
            format!(
                "the projected model has no solution from t = {t:.3} s: the free linkage reached a singular pose (the loops' Jacobian in the dependent joints loses rank), where motor angles no longer determine the linkage; shorten [validate] duration_s"
            ),
        ));
    }
    notes
}
