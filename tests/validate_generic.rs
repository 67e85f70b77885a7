//! The validation machinery is robot-generic: a 1-DOF pendulum described only by a URDF string
//! and its own analytic model I θ̈ + m g c sin θ = τ (the shape of the ROMRES limb and of the
//! six-bar's reduced model) goes through the same `validate()`; its mass matrix is identified
//! from the engine as I + m c², and rapier converges to it at first order.

use nalgebra::{DMatrix, DVector};
use rehabsim::analytic::{AnalyticModel, PrintedEntry, Quantity};
use rehabsim::model::urdf::load_str;
use rehabsim::physics::{PhysicsSettings, World};
use rehabsim::validate::{validate, Experiment};

const URDF: &str = r#"<?xml version="1.0"?>
<robot name="pendulum">
  <link name="world"/>
  <joint name="pivot" type="continuous">
    <parent link="world"/><child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0 0 -0.4" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="arm_to_tip" type="fixed">
    <parent link="arm"/><child link="tip"/>
    <origin xyz="0 0 -0.8" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>"#;

struct Pendulum {
    m: f64,
    c: f64,
    i: f64,
    g: f64,
}

impl AnalyticModel for Pendulum {
    fn coordinates(&self) -> Vec<String> {
        vec!["pivot".into()]
    }
    fn mass_matrix(&self, _q: &[f64]) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, self.i + self.m * self.c * self.c)
    }
    fn coriolis(&self, _q: &[f64], _qd: &[f64]) -> DVector<f64> {
        DVector::zeros(1)
    }
    fn gravity(&self, q: &[f64]) -> DVector<f64> {
        // Axis 0 -1 0: the coordinate turns counter-clockwise in the x-z plane, hanging at 0.
        DVector::from_element(1, self.m * self.g * self.c * q[0].sin())
    }
    fn passive(&self, _q: &[f64], _qd: &[f64]) -> DVector<f64> {
        DVector::zeros(1)
    }
    fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        0.5 * (self.i + self.m * self.c * self.c) * qd[0] * qd[0]
            + self.m * self.g * self.c * (1.0 - q[0].cos())
    }
    fn printed(&self) -> Vec<PrintedEntry> {
        // A deliberately wrong "printed" inertia (the point-mass formula without I).
        let (m, c) = (self.m, self.c);
        vec![PrintedEntry {
            equation: "(test)".into(),
            entry: "I".into(),
            quantity: Quantity::Mass(0, 0),
            value: Box::new(move |_, _| m * c * c),
        }]
    }
}

#[test]
fn a_one_dof_pendulum_validates_through_the_same_machinery() {
    let model = load_str(URDF, "pendulum.urdf").unwrap();
    let analytic = Pendulum {
        m: 2.0,
        c: 0.4,
        i: 0.05,
        g: 9.81,
    };
    let none = |_t: f64, _q: &[f64], _qd: &[f64]| DVector::zeros(1);
    let nothing = |_t: f64, _w: &mut World| {};
    let exp = Experiment {
        name: "pendulum".into(),
        robot: "test".into(),
        model: &model,
        analytic: &analytic,
        physics: PhysicsSettings::default(),
        q0: vec![1.0],
        qd0: vec![0.0],
        duration_s: 3.0,
        reference_substeps: 10,
        conservative: true,
        analytic_input: &none,
        physics_input: &nothing,
        identification_states: vec![(vec![0.3], vec![1.0]), (vec![-1.0], vec![0.0])],
    };
    let r = validate(&exp, true).unwrap();
    assert!(r.max_abs_diff[0] < 0.1, "{:?}", r.max_abs_diff);
    let order = r.convergence.as_ref().unwrap().1;
    assert!((0.8..=1.2).contains(&order), "{order}");
    assert!(r.mass_matrix_max_rel_error < 1e-6);
    assert!(r.gravity_max_rel_error < 1e-6);
    let bad = r.mismatches();
    assert_eq!(bad.len(), 1);
    // I / (I + m c^2) = 0.05 / 0.37.
    assert!(
        (bad[0].max_rel_error - 0.05 / 0.37).abs() < 1e-6,
        "{}",
        bad[0].max_rel_error
    );
}
