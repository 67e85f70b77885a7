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
