//! ROMRES's active-resisted exercise (issue 21; the abstract: "passive, active-assisted and
//! active-resisted exercises were designed and implemented using impedance control"): the
//! paper's impedance law (10), a spring and a damper about the passive reference, with the
//! resistance's gains in the active state, on the dummy arm and on the seated knee, with a
//! patient who drives the limb through the range against it.
//!
//! The resistance delivered is measured from the physics (the cables' torque about the joint as
//! the engine received them, less what the limb's motion needed); by the limb's equation of
//! motion it is the patient's torque, which the test checks against the force the plant
//! applied, so that the metric's "delivered" is not the controller's command in disguise.

mod common;

use rehabsim::metrics::Metrics;
use rehabsim::robots::{simulate, RunOutput};
use rehabsim::scenario::Scenario;

fn run(name: &str) -> RunOutput {
    let path = common::repo(&format!("scenarios/{name}.toml"));
    let scenario = Scenario::load(&path, &[]).expect("scenario loads");
    let out = simulate(&scenario, true).expect("runs");
    assert!(out.incomplete.is_none(), "{name}: {:?}", out.incomplete);
    out
}

fn get(m: &Metrics, key: &str) -> f64 {
    m.get(key)
        .unwrap_or_else(|| panic!("no metric {key}: {:?}", m.0))
}

/// The resisted exercise's acceptance: the resistance within 10 % RMS of the commanded, the
/// patient's work per cycle what the push does over the range, the range reached, the cables
/// taut and under 1 % strain.
fn assert_resisted(name: &str, o: &RunOutput, range: [f64; 2], push_nm: f64, tension_ref_n: f64) {
    let m = &o.metrics;
    let err = get(m, "resistance_torque_rms_err_pct");
    assert!(err <= 10.0, "{name}: resistance error {err} %");
    // The commanded resistance is what the patient pushes with: the spring balances it.
    let cmd = get(m, "resistance_commanded_rms_nm");
    assert!((cmd - push_nm).abs() < 0.1 * push_nm, "{name}: {cmd} N m");
    // Whole cycles, each worth the push's torque over both ways of the range (less the turns).
    assert!(get(m, "patient_cycles") >= 4.0, "{name}");
    let ideal = push_nm * 2.0 * (range[1] - range[0]).to_radians();
    let work = get(m, "patient_work_j");
    assert!(
        work > 0.8 * ideal && work <= 1.02 * ideal,
        "{name}: {work} J of {ideal}"
    );
    assert!((get(m, "range_min_deg") - range[0]).abs() <= 2.0, "{name}");
    assert!((get(m, "range_max_deg") - range[1]).abs() <= 2.0, "{name}");
    assert!(
        get(m, "min_cable_tension_n") > 0.1 * tension_ref_n,
        "{name}: slack"
    );
    assert!(get(m, "max_cable_strain_pct") < 1.0, "{name}");
    assert_eq!(get(m, "spurious_assist_transitions"), 0.0, "{name}");
}

#[test]
fn the_dummy_arm_and_the_knee_resist_the_driving_patient_as_commanded() {
    let arm = run("romres_resisted");
    assert_resisted("arm", &arm, [60.0, 120.0], 8.0 * 0.46, 39.2);
    let knee = run("romres_knee_resisted");
    assert_resisted("knee", &knee, [70.0, 110.0], 15.0 * 0.30, 39.2);
    // The resistance holds through the turns at the range's ends.
    let turns = knee
        .metrics
        .get_named(
            "state_transitions",
            "flexion_active_resisted->extension_active_resisted",
        )
        .unwrap_or(0.0);
    assert!(turns >= 4.0, "{:?}", knee.metrics);
    // Delivered, from the physics, is the patient's torque (Newton about the joint): in the
    // resisted state the recorded delivered resistance is the applied push times the lever,
    // against the direction of the exercise.
    let (cmd, del) = (
        common::series(&knee, "resistance_commanded_nm"),
        common::series(&knee, "resistance_delivered_nm"),
    );
    let applied = common::series(&knee, "patient_applied_n");
    let (mut checked, mut steady) = (0, 0);
    for k in 0..del.len() {
        // Half a second (25 samples) into a whole push: past the 50 ms low-pass's transient.
        let whole = del[k].is_finite() && cmd[k].is_finite() && applied[k].abs() > 14.9;
        steady = if whole { steady + 1 } else { 0 };
        if steady > 25 {
            assert!(
                (del[k] - 0.30 * applied[k].abs()).abs() < 0.05,
                "{k}: {}",
                del[k]
            );
            checked += 1;
        }
    }
    assert!(checked > 1000, "{checked}");
}

#[test]
fn an_assisted_exercise_has_no_resistance_figures_and_a_bundled_urdf_no_placement() {
    let path = common::repo("scenarios/romres_passive.toml");
    let scenario = Scenario::load(&path, &["scenario.duration_s=2".into()]).unwrap();
    let m = simulate(&scenario, false).unwrap().metrics;
    for key in [
        "resistance_torque_rms_err_pct",
        "patient_work_j",
        "min_cable_tension_n",
        "rig_pulley_x_m",
    ] {
        assert!(m.get(key).is_none() && !m.is_absent(key), "{key}: {m:?}");
    }
}
