//! The shared patient layer in the six-bar's legs (issue 22): a patient who asks nothing of
//! the voluntary torque leaves the run as it was, bit for bit; a hemiparetic leg (weak, its knee
//! extensors spastic) on one side of the bilateral trainer raises the stiffness controller's
//! assistance and the crank torque, and loads that side's braces, not the other's; a weak
//! walker who tires over a 5-minute session (Xia & Frey Law's fatigue) makes the assistance
//! follow the capacity it loses; `[patient]` keys the leg cannot take are errors naming them.

mod common;

use rehabsim::robots::RunOutput;
use rehabsim::scenario::Scenario;

use common::run_bundled as run;

fn get(o: &RunOutput, key: &str) -> f64 {
    o.metrics
        .get(key)
        .unwrap_or_else(|| panic!("{}: no metric {key}", o.scenario))
}

/// The hemiparetic scenario with its patient healthy: no spasticity, full strength.
const HEALTHY: [&str; 3] = [
    "patient.knee.mas=0",
    "patient.knee.strength=1",
    "patient.hip.strength=1",
];

#[test]
fn a_patient_who_limits_nothing_leaves_the_walker_as_it_was() {
    // Grade 0 (no reflex in the range) and full strength: the voluntary torque the walker asks
    // is delivered as asked, so every figure the bilateral active run has is the same, bit for bit.
    let healthy = run("sixbar_hemiparetic", &HEALTHY);
    let active = run("sixbar_bilateral_active", &[]);
    for (k, v) in &active.metrics.0 {
        assert_eq!(
            healthy
                .metrics
                .0
                .iter()
                .find(|(n, _)| n == k)
                .map(|(_, x)| x),
            Some(v),
            "{k}"
        );
    }
    assert_eq!(get(&healthy, "voluntary_deficit_rms_nm"), 0.0);
    assert_eq!(get(&healthy, "peak_reflex_nm"), 0.0);
}

#[test]
fn a_hemiparetic_leg_raises_the_assistance_and_loads_its_own_side() {
    let hemi = run("sixbar_hemiparetic", &[]);
    let healthy = run("sixbar_hemiparetic", &HEALTHY);
    // The weak leg cannot give what it asks; its knee extensors resist the swing's flexion.
    assert!(get(&hemi, "voluntary_deficit_rms_nm") > 1.0);
    assert!(get(&hemi, "peak_reflex_nm") > 2.0);
    // The estimator reads the leg leaning on the robot: the assistance rises, the crank
    // torque with it (measured 0.27 -> 0.57, RMS 0.56 -> 2.0 N·m).
    let (a0, a1) = (
        get(&healthy, "assistance_mean"),
        get(&hemi, "assistance_mean"),
    );
    assert!(a1 > a0 + 0.2, "assistance {a0} -> {a1}");
    let (t0, t1) = (
        get(&healthy, "t_rob_rms_last_nm"),
        get(&hemi, "t_rob_rms_last_nm"),
    );
    assert!(t1 > 2.0 * t0, "crank torque RMS {t0} -> {t1}");
    // side = "left": the left leg's braces carry it, the right's stay as the healthy run's.
    for cell in ["f_sh", "f_th"] {
        let left = get(&hemi, &format!("peak_abs_{cell}_left_n"));
        let right = get(&hemi, &format!("peak_abs_{cell}_right_n"));
        assert!(left > 2.0 * right, "{cell}: left {left}, right {right}");
    }
    assert!(get(&hemi, "human_torque_rms_left_nm") > 3.0 * get(&hemi, "human_torque_rms_right_nm"));
    // The other side: the same patient in the right leg loads the right braces.
    let right = run("sixbar_hemiparetic", &["patient.side=\"right\""]);
    assert!(get(&right, "peak_abs_f_sh_right_n") > 2.0 * get(&right, "peak_abs_f_sh_left_n"));
}

#[test]
fn the_assistance_follows_the_capacity_a_tiring_walker_loses() {
    let o = run("sixbar_fatigue", &[]);
    // Over 5 minutes the hip's and knee's residual capacity falls (measured to 0.22) ...
    assert!(get(&o, "residual_capacity_min") < 0.5);
    assert!(get(&o, "lost_capacity_end") > 0.5);
    // ... and, cycle by cycle, the assistance follows it (measured r = 0.90), rising by
    // 0.33, the crank torque's RMS by 136 %.
    let r = get(&o, "assistance_lost_capacity_r");
    assert!(r > 0.8, "correlation {r}");
    assert!(get(&o, "assistance_rise") > 0.2);
    assert!(get(&o, "t_rob_rms_rise_pct") > 50.0);
    // Without fatigue nothing is lost: the capacity stays whole, the correlation is absent.
    let fresh = run(
        "sixbar_fatigue",
        &["patient.fatigue=false", "scenario.duration_s=20"],
    );
    assert_eq!(get(&fresh, "residual_capacity_min"), 1.0);
    assert!(fresh.metrics.is_absent("assistance_lost_capacity_r"));
}

#[test]
fn the_leg_takes_a_hip_and_a_knee_and_nothing_else() {
    let path = common::repo("scenarios/sixbar_active.toml");
    for (set, key, says) in [
        ("patient.ankle.mas=2", "patient.ankle", "hip, knee"),
        ("patient.elbow.strength=0.5", "patient.elbow", "hip, knee"),
        (
            "patient.knee.passive=true",
            "patient.knee.passive",
            "human.resistive_scale = 0",
        ),
    ] {
        let s = Scenario::load(&path, &[set.to_string()]).unwrap();
        let e = rehabsim::robots::prepare(&s).err().map(|e| e.to_string());
        let e = e.unwrap_or_else(|| panic!("{set}: accepted"));
        assert!(
            e.contains(key) && e.contains(says) && e.contains("sixbar_active.toml"),
            "{set}: {e}"
        );
    }
    // The leg's own tissue model off, the patient layer's passive knee is taken.
    let s = Scenario::load(
        &path,
        &[
            "patient.knee.passive=true".into(),
            "human.resistive_scale=0".into(),
        ],
    )
    .unwrap();
    assert!(rehabsim::robots::prepare(&s).is_ok());
    // A patient needs a leg: the empty trainer has none.
    let empty = common::repo("scenarios/sixbar_empty.toml");
    let s = Scenario::load(&empty, &["patient.knee.strength=0.5".into()]).unwrap();
    let e = rehabsim::robots::prepare(&s).err().map(|e| e.to_string());
    assert!(e.is_some_and(|e| e.contains("[subject]")));
}
