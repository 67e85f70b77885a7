//! Closed kinematic loops: a crank-rocker four-bar declared as a URDF tree plus one
//! `<rehabsim:loop>`, assembled at its initial pose, turned by a torque on the crank under
//! gravity: the engine holds the loop within 0.05 mm, conserves the energy of an unpowered
//! swing, and bad loops are clear errors.

use rehabsim::model::urdf::load_str;
use rehabsim::physics::{PhysicsSettings, World};

/// Ground A = (0, 0) and B = (0.35, 0); crank AD 0.1 m, coupler DC 0.4 m, rocker BC 0.3 m
/// (Grashof: 0.1 + 0.4 < 0.3 + 0.35, the crank turns fully). At q = 0 the crank points along
/// +x, D = (0.1, 0), and C = (0.365, 0.29962) closes the loop on the upper branch.
fn four_bar(loop_element: &str) -> String {
    let h = (0.4f64.powi(2) - 0.265f64.powi(2)).sqrt();
    format!(
        r#"<?xml version="1.0"?>
<robot name="four_bar" xmlns:rehabsim="urn:rehabsim">
  <link name="ground"/>
  <joint name="crank_joint" type="continuous">
    <parent link="ground"/><child link="crank"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="crank">
    <inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="coupler_joint" type="continuous">
    <parent link="crank"/><child link="coupler"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="coupler">
    <inertial><origin xyz="0.1325 0 {hc}" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.0133" ixy="0" ixz="0" iyy="0.0133" iyz="0" izz="0.0133"/></inertial>
  </link>
  <joint name="coupler_c" type="fixed">
    <parent link="coupler"/><child link="coupler_C"/>
    <origin xyz="0.265 0 {h}" rpy="0 0 0"/>
  </joint>
  <link name="coupler_C"/>
  <joint name="rocker_joint" type="continuous">
    <parent link="ground"/><child link="rocker"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="rocker">
    <inertial><origin xyz="0.0075 0 {hc}" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
  </link>
  <joint name="rocker_c" type="fixed">
    <parent link="rocker"/><child link="rocker_C"/>
    <origin xyz="0.015 0 {h}" rpy="0 0 0"/>
  </joint>
  <link name="rocker_C"/>
  {loop_element}
</robot>"#,
        hc = h / 2.0
    )
}

const LOOP: &str = r#"<rehabsim:loop name="close_C" frame1="coupler_C" frame2="rocker_C"/>"#;

/// Runs the four-bar for `seconds` with the crank torque `torque(crank rate)`; returns the
/// largest loop gap (m), the crank's final angle (rad) and the largest departure of the total
/// energy from its start (J) with the peak kinetic energy (J).
fn run(
    torque: impl Fn(f64) -> f64,
    seconds: f64,
    settings: PhysicsSettings,
) -> (f64, f64, f64, f64) {
    let model = load_str(&four_bar(LOOP), "four_bar.urdf").unwrap();
    let mut w = World::new(&model, &settings).unwrap();
    let (mut gap, mut drift, mut peak_ke) = (0.0f64, 0.0f64, 0.0f64);
    let e0 = w.kinetic_energy() + w.gravity_potential_energy();
    let mut q = vec![0.0; model.ndofs()];
    let mut qd = vec![0.0; model.ndofs()];
    for _ in 0..(seconds / settings.dt_s).round() as usize {
        w.joint_velocities(&mut qd);
        w.apply_joint_effort(0, torque(qd[0]));
        w.step();
        gap = gap.max(w.loop_gap_m(0));
        let ke = w.kinetic_energy();
        peak_ke = peak_ke.max(ke);
        drift = drift.max((ke + w.gravity_potential_energy() - e0).abs());
    }
    w.joint_positions(&mut q);
    (gap, q[0], drift, peak_ke)
}

#[test]
fn the_four_bar_assembles_and_the_loop_is_part_of_the_model() {
    let model = load_str(&four_bar(LOOP), "four_bar.urdf").unwrap();
    assert_eq!(model.loops.len(), 1);
    assert_eq!(model.loops[0].name, "close_C");
    let gaps = model.loop_gaps(&[0.0; 3]);
    assert!(gaps[0] < 1e-12, "{gaps:?}");
    model.check_loops(&[0.0; 3], 1e-6, "q = 0").unwrap();
    // Turning the crank alone breaks the loop: the error names the loop, the file and the gap.
    let e = model
        .check_loops(&[0.5, 0.0, 0.0], 1e-6, "the initial pose")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("four_bar.urdf") && e.contains("loop 'close_C'") && e.contains("mm apart"),
        "{e}"
    );
    // The engine starts closed too.
    let w = World::new(&model, &PhysicsSettings::default()).unwrap();
    assert!(w.loop_gap_m(0) < 1e-12);
}

/// A crank-speed servo: τ = 5 N·m·s/rad × (ω_ref − ω).
fn servo(rate: f64) -> impl Fn(f64) -> f64 {
    move |w| 5.0 * (rate - w)
}

#[test]
fn a_crank_servo_turns_the_four_bar_with_the_loop_held_within_0_05_mm() {
    // One turn a second (the six-bar's gait is 0.47 Hz) from rest under gravity, 3 s.
    // Measured: 0.0134 mm at 4 iterations, 0.00084 mm at 16, 0.169 mm at 1.
    let tau = std::f64::consts::TAU;
    let (gap, crank, _, _) = run(servo(tau), 3.0, PhysicsSettings::default());
    assert!(crank > 2.5 * tau, "crank at {crank} rad");
    assert!(gap <= 5e-5, "loop gap {:.4} mm", 1000.0 * gap);
    // The gap is the solver's: it shrinks with more iterations.
    let more = PhysicsSettings {
        solver_iterations: 16,
        ..Default::default()
    };
    let (gap_more, _, _, _) = run(servo(tau), 3.0, more);
    assert!(gap_more < 0.5 * gap, "{gap_more} vs {gap}");
}

#[test]
fn an_unpowered_swing_keeps_its_energy() {
    // From rest at q = 0 the linkage falls and swings; with no damping the only loss is the
    // solver's: within 2 % of the swing's peak kinetic energy over 3 s (measured: 1.06 % at
    // 4 iterations).
    let (gap, _, drift, peak) = run(|_| 0.0, 3.0, PhysicsSettings::default());
    assert!(peak > 0.1, "peak kinetic energy {peak} J");
    assert!(drift < 0.02 * peak, "energy drift {drift} J of {peak} J");
    assert!(gap <= 5e-5, "loop gap {:.4} mm", 1000.0 * gap);
}

#[test]
fn bad_loops_are_errors_naming_the_file_and_the_loop() {
    for (element, expect) in [
        (
            r#"<rehabsim:loop name="close_C" frame1="coupler_C" frame2="nope"/>"#,
            "loop 'close_C': frame2 'nope' is neither a frame",
        ),
        (
            r#"<rehabsim:loop name="close_C" frame1="coupler_C" frame2="coupler"/>"#,
            "are both on link 'coupler'",
        ),
        (
            r#"<rehabsim:loop name="crank_joint" frame1="coupler_C" frame2="rocker_C"/>"#,
            "already a joint's",
        ),
        (
            r#"<rehabsim:loop frame1="coupler_C" frame2="rocker_C"/>"#,
            "missing attribute 'name'",
        ),
        (
            r#"<rehabsim:loop name="close_C" frame1="coupler_C"/>"#,
            "missing attribute 'frame2'",
        ),
    ] {
        let e = load_str(&four_bar(element), "bad.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.urdf") && e.contains(expect), "{e}");
    }
}

/// The four-bar's reduced model, I(θ) θ̈ + ½ I′(θ) θ̇² + V′(θ) = τ, from its position analysis
/// alone (rehabsim::linkage): body poses as functions of the crank angle θ, I(θ) and V(θ) from
/// the bodies' COM velocities and rotation rates per unit θ̇ (central differences).
struct Reduced;

impl Reduced {
    const A: [f64; 2] = [0.0, 0.0];
    const B: [f64; 2] = [0.35, 0.0];

    /// (crank, coupler, rocker) as (rotation from q = 0, pivot at q = 0, pivot now).
    fn poses(theta: f64) -> [(f64, [f64; 2], [f64; 2]); 3] {
        let d0 = [0.1, 0.0];
        let c0 = rehabsim::linkage::dyad(d0, 0.4, Self::B, 0.3, 1.0).unwrap();
        let d = [0.1 * theta.cos(), 0.1 * theta.sin()];
        let c = rehabsim::linkage::dyad(d, 0.4, Self::B, 0.3, 1.0).unwrap();
        let ang = |from: [f64; 2], to: [f64; 2]| (to[1] - from[1]).atan2(to[0] - from[0]);
        [
            (theta, Self::A, Self::A),
            (ang(d, c) - ang(d0, c0), d0, d),
            (ang(Self::B, c) - ang(Self::B, c0), Self::B, Self::B),
        ]
    }

    /// Each body's COM (world) and rotation at θ; COMs as in the URDF (link frames at q = 0
    /// are unrotated, their origins at the joints).
    fn bodies(theta: f64) -> [([f64; 2], f64); 3] {
        let h = (0.4f64.powi(2) - 0.265f64.powi(2)).sqrt();
        let com_local = [[0.05, 0.0], [0.1325, h / 2.0], [0.0075, h / 2.0]];
        let poses = Self::poses(theta);
        std::array::from_fn(|i| {
            let (rot, _, pivot) = poses[i];
            let (s, c) = rot.sin_cos();
            let p = com_local[i];
            (
                [
                    pivot[0] + c * p[0] - s * p[1],
                    pivot[1] + s * p[0] + c * p[1],
                ],
                rot,
            )
        })
    }

    const MASS: [f64; 3] = [0.5, 1.0, 0.8];
    const INERTIA: [f64; 3] = [0.0004, 0.0133, 0.006];

    fn inertia(theta: f64) -> f64 {
        let e = 1e-6;
        let (a, b) = (Self::bodies(theta + e), Self::bodies(theta - e));
        (0..3)
            .map(|i| {
                let v = [
                    (a[i].0[0] - b[i].0[0]) / (2.0 * e),
                    (a[i].0[1] - b[i].0[1]) / (2.0 * e),
                ];
                let w = (a[i].1 - b[i].1) / (2.0 * e);
                Self::MASS[i] * (v[0] * v[0] + v[1] * v[1]) + Self::INERTIA[i] * w * w
            })
            .sum()
    }

    fn potential(theta: f64) -> f64 {
        let b = Self::bodies(theta);
        (0..3).map(|i| Self::MASS[i] * 9.81 * b[i].0[1]).sum()
    }

    fn acceleration(theta: f64, rate: f64, tau: f64) -> f64 {
        let e = 1e-5;
        let di = (Self::inertia(theta + e) - Self::inertia(theta - e)) / (2.0 * e);
        let dv = (Self::potential(theta + e) - Self::potential(theta - e)) / (2.0 * e);
        (tau - 0.5 * di * rate * rate - dv) / Self::inertia(theta)
    }
}

#[test]
fn the_engine_turns_the_crank_as_the_reduced_model_of_the_position_analysis_says() {
    // From rest at q = 0 with 0.3 N m on the crank under gravity, 1.5 s at 1 ms: the engine's
    // crank angle (the loop held by the solver) against RK4 of the reduced 1-DOF model at
    // 0.1 ms. First order in the step: the error halves, or better, at dt/2.
    let crank = |dt: f64| -> Vec<f64> {
        let model = load_str(&four_bar(LOOP), "four_bar.urdf").unwrap();
        let settings = PhysicsSettings {
            dt_s: dt,
            ..Default::default()
        };
        let mut w = World::new(&model, &settings).unwrap();
        let mut q = vec![0.0; 3];
        let every = (1e-3 / dt).round() as usize;
        let mut out = Vec::new();
        for s in 0..(1.5 / dt).round() as usize {
            w.apply_joint_effort(0, 0.3);
            w.step();
            if (s + 1) % every == 0 {
                w.joint_positions(&mut q);
                out.push(q[0]);
            }
        }
        out
    };
    let mut x = [0.0f64, 0.0];
    let h = 1e-4;
    let mut reference = Vec::new();
    for s in 0..15_000 {
        let f = |x: &[f64]| vec![x[1], Reduced::acceleration(x[0], x[1], 0.3)];
        let k = rehabsim::analytic::rk4_step(&|_t, y: &[f64]| f(y), s as f64 * h, &x, h);
        x = [k[0], k[1]];
        if (s + 1) % 10 == 0 {
            reference.push(x[0]);
        }
    }
    let max_err = |run: &[f64]| {
        run.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            .to_degrees()
    };
    let (coarse, fine, finer) = (
        max_err(&crank(1e-3)),
        max_err(&crank(5e-4)),
        max_err(&crank(2.5e-4)),
    );
    let travelled = reference.last().unwrap().abs().to_degrees();
    assert!(travelled > 30.0, "the crank moved only {travelled} deg");
    // Measured: 0.908, 0.455, 0.227 deg over 67 deg of travel: the engine converges to the
    // reduced model at first order, so the model is right and the rest is the step's.
    assert!(coarse < 1.2, "crank angle off by {coarse} deg at 1 ms");
    for (a, b) in [(coarse, fine), (fine, finer)] {
        let order = (a / b).log2();
        assert!(
            (0.8..1.3).contains(&order),
            "order {order}: {coarse} {fine} {finer}"
        );
    }
}
