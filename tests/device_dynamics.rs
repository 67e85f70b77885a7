//! The generic analytic model of a URDF (CRBA, RNEA, the loop projection) against the robots'
//! hand-derived models where they overlap, against its own algebra, and against rapier.

use nalgebra::DVector;
use rehabsim::analytic::loops::Projection;
use rehabsim::analytic::tree::TreeModel;
use rehabsim::analytic::AnalyticModel;
use rehabsim::model::urdf::load_file;
use rehabsim::physics::{PhysicsSettings, World};
use std::path::Path;

fn urdf(name: &str) -> rehabsim::model::PlanarModel {
    load_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("urdf")
            .join(name),
    )
    .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-9)
}

#[test]
fn the_generic_model_of_the_cable_leg_urdf_is_the_cable_legs_lagrangian() {
    let model = urdf("cable_leg.urdf");
    let leg = rehabsim::robots::cable_leg::analytic_model(&model, &[], 9.81).unwrap();
    let tree = TreeModel::new(&model, [0.0, -9.81]);
    let states = [
        ([0.3, 0.2], [1.0, -2.0]),
        ([-1.2, 1.5], [-0.5, 3.0]),
        ([0.0, 0.0], [2.0, 2.0]),
    ];
    for (q, qd) in states {
        let (a, b) = (tree.mass_matrix(&q), AnalyticModel::mass_matrix(&leg, &q));
        assert!((&a - &b).amax() < 1e-12, "M {a} vs {b}");
        let (a, b) = (tree.gravity(&q), AnalyticModel::gravity(&leg, &q));
        assert!((&a - &b).amax() < 1e-12, "g {a} vs {b}");
        let (a, b) = (
            tree.coriolis(&q, &qd),
            AnalyticModel::coriolis(&leg, &q, &qd),
        );
        assert!((&a - &b).amax() < 1e-12, "C {a} vs {b}");
        let (a, b) = (tree.passive(&q, &qd), AnalyticModel::passive(&leg, &q, &qd));
        assert!((&a - &b).amax() < 1e-12, "passive {a} vs {b}");
        // The same energy up to the zero of the potential.
        let z = [0.0, 0.0];
        let a = tree.energy(&q, &qd) - tree.energy(&z, &z);
        let b = AnalyticModel::energy(&leg, &q, &qd) - AnalyticModel::energy(&leg, &z, &z);
        assert!(rel(a, b) < 1e-12, "energy {a} vs {b}");
    }
}

#[test]
fn rnea_is_the_crba_mass_matrix_times_the_acceleration_plus_the_bias() {
    // A tree with branches and prismatic joints: ROMRES's rig (limb and two elevators).
    let model = urdf("romres_rig.urdf");
    let tree = TreeModel::new(&model, [0.0, -9.81]);
    let n = tree.ndofs();
    assert!(n >= 2);
    let q: Vec<f64> = (0..n).map(|i| 0.1 + 0.07 * i as f64).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.5 - 0.3 * i as f64).collect();
    let qdd: Vec<f64> = (0..n).map(|i| -1.0 + 0.9 * i as f64).collect();
    let tau = tree.rnea(&q, &qd, &qdd, true);
    let expect = tree.crba(&q) * DVector::from_column_slice(&qdd)
        + tree.coriolis(&q, &qd)
        + tree.gravity(&q);
    assert!((&tau - &expect).amax() < 1e-10, "{tau} vs {expect}");
    // The mass matrix is symmetric positive definite.
    let h = tree.crba(&q);
    assert!((&h - h.transpose()).amax() < 1e-14);
    assert!(h.clone().cholesky().is_some());
    // Passivity: q̇ᵀ (Ḣ q̇ / 2 − C) = 0, Ḣ by central differences along q̇.
    let e = 1e-6;
    let shift = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * b).collect() };
    let hdot = (tree.crba(&shift(e)) - tree.crba(&shift(-e))) / (2.0 * e);
    let v = DVector::from_column_slice(&qd);
    let power = (v.transpose() * (0.5 * &hdot * &v - tree.coriolis(&q, &qd)))[0];
    assert!(power.abs() < 1e-6, "q̇ᵀ(½Ḣq̇ − C) = {power}");
}

#[test]
fn the_point_jacobian_and_its_bias_match_finite_differences() {
    let model = urdf("cable_leg.urdf");
    let tree = TreeModel::new(&model, [0.0, -9.81]);
    let ankle = model.frame_index("ankle").unwrap();
    let f = &model.frames[ankle];
    let (q, qd) = ([0.4, 0.9], [1.3, -0.7]);
    let jac = tree.point_jacobian(&q, f.link, f.point_in_link);
    let e = 1e-6;
    for j in 0..2 {
        let mut a = q;
        let mut b = q;
        a[j] += e;
        b[j] -= e;
        let (pa, pb) = (
            tree.point(&a, f.link, f.point_in_link),
            tree.point(&b, f.link, f.point_in_link),
        );
        for r in 0..2 {
            assert!(((pa[r] - pb[r]) / (2.0 * e) - jac[(r, j)]).abs() < 1e-8);
        }
    }
    // J̇q̇ = d/dt (J q̇) along the motion at fixed q̇.
    let at = |s: f64| {
        let qs = [q[0] + s * qd[0], q[1] + s * qd[1]];
        tree.point_jacobian(&qs, f.link, f.point_in_link) * DVector::from_column_slice(&qd)
    };
    let num = (at(e) - at(-e)) / (2.0 * e);
    let bias = tree.point_bias_acceleration(&q, &qd, f.link, f.point_in_link);
    assert!(
        (num[0] - bias[0]).abs() < 1e-6 && (num[1] - bias[1]).abs() < 1e-6,
        "{num} vs {bias:?}"
    );
}

#[test]
fn the_projected_six_bar_is_the_six_bars_one_dof_model() {
    use rehabsim::robots::sixbar::model::Linkage;
    let model = urdf("sixbar.urdf");
    let linkage = Linkage::from_model(&model, 9.81).unwrap();
    let crank = linkage.index.joints[0];
    let tree = TreeModel::new(&model, [0.0, -9.81]);
    let mut reference = vec![0.0; model.ndofs()];
    // Follow the crank round in small steps, each assembly starting from the last.
    for k in 0..36 {
        let u = k as f64 * 10f64.to_radians();
        let p = Projection::new(tree.clone(), vec![crank], {
            reference[crank] = u;
            reference.clone()
        })
        .unwrap();
        reference = p.reference().to_vec();
        let gaps = model.loop_gaps(&reference);
        assert!(gaps.iter().all(|g| *g < 1e-9), "{gaps:?}");
        let (i, di, dv) = linkage.reduced(u).unwrap();
        let m = p.mass_matrix(&[u])[(0, 0)];
        // The six-bar's position analysis is its own (the dyads), the generic one Newton's on
        // the URDF's pins: they agree to the URDF's printed digits.
        assert!(rel(m, i) < 1e-7, "I({u}) generic {m}, six-bar {i}");
        let g = p.gravity(&[u])[0];
        assert!(
            (g - dv).abs() < 1e-7 * (1.0 + dv.abs()),
            "V'({u}) {g} vs {dv}"
        );
        let c = p.coriolis(&[u], &[2.0])[0];
        assert!(
            (c - 0.5 * di * 4.0).abs() < 1e-6 * (1.0 + di.abs()),
            "½I'q̇² at {u}: {c} vs {}",
            0.5 * di * 4.0
        );
    }
}

#[test]
fn rk4_of_the_generic_model_swings_the_cable_leg_as_rapier_does_at_first_order() {
    let mut model = urdf("cable_leg.urdf");
    for j in &mut model.joints {
        j.spring = None;
        j.damping = 0.0;
        j.limits = None;
    }
    let tree = TreeModel::new(&model, [0.0, -9.81]);
    let leg = rehabsim::robots::cable_leg::analytic_model(&model, &[], 9.81).unwrap();
    let none = |_t: f64, _q: &[f64], _qd: &[f64]| DVector::zeros(2);
    let physics_input = |_t: f64, _w: &mut World| {};
    fn exp<'a>(
        model: &'a rehabsim::model::PlanarModel,
        analytic: &'a dyn AnalyticModel,
        none: rehabsim::analytic::InputFn<'a>,
        physics_input: &'a (dyn Fn(f64, &mut World) + Sync),
    ) -> rehabsim::validate::Experiment<'a> {
        rehabsim::validate::Experiment {
            name: "free swing".into(),
            robot: "device".into(),
            model,
            analytic,
            physics: PhysicsSettings::default(),
            q0: vec![30f64.to_radians(), 20f64.to_radians()],
            qd0: vec![0.0, 0.0],
            duration_s: 5.0,
            reference_substeps: 10,
            conservative: true,
            analytic_input: none,
            physics_input,
            identification_states: vec![(vec![0.2, 0.4], vec![1.0, -1.0])],
        }
    }
    let generic =
        rehabsim::validate::validate(&exp(&model, &tree, &none, &physics_input), true).unwrap();
    let own =
        rehabsim::validate::validate(&exp(&model, &leg, &none, &physics_input), false).unwrap();
    // The two RK4 references agree to rounding; rapier parts from them by < 0.06 deg.
    for (a, b) in generic.analytic.q.iter().zip(&own.analytic.q) {
        for k in 0..2 {
            assert!((a[k] - b[k]).abs().to_degrees() < 1e-6, "{a:?} vs {b:?}");
        }
    }
    assert!(
        generic.max_abs_diff.iter().all(|d| *d < 0.06),
        "{:?}",
        generic.max_abs_diff
    );
    let (errs, order) = generic.convergence.clone().unwrap();
    assert!((0.9..1.1).contains(&order), "order {order}: {errs:?}");
    assert!(generic.mass_matrix_max_rel_error < 1e-9);
    assert!(generic.gravity_max_rel_error < 1e-9);
}
