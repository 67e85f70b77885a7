//! ROMRES on the lower limbs (issue 21: "ROMRES for the lower limbs"): the knee, hip and ankle
//! written from `[limb]` and `[subject]`, their towers placed for the range, and the same
//! 10-state machine and metrics as the arm's. Each acceptance figure is asserted from the
//! scenarios' metrics, which measure what the engine did: the passive exercises cover their
//! ranges within 2° with no spurious transition, elevators within 5 mm, cables within 5° of
//! perpendicular, strain under 1 % and the cables taut; the knee's assisted and spasticity
//! exercises detect within 0.1 s and resume. The knee's runs and the ankle's go at five times the
//! bundled pace, the pushes moved into their second cycle (a test's budget; the elevators'
//! tracking is the harder for it); the hip's runs as bundled: at that pace its 13.9 kg leg's
//! accelerations are pushes to the force calculator (the paper's conclusion: "the load cells
//! have not been able to measure the force resulting from the acceleration terms").

mod common;

use rehabsim::metrics::Metrics;
use rehabsim::robots::{prepare, simulate, RunOutput};
use rehabsim::scenario::Scenario;

fn run(name: &str, overrides: &[String]) -> RunOutput {
    let path = common::repo(&format!("scenarios/{name}.toml"));
    let scenario = Scenario::load(&path, overrides).expect("scenario loads");
    let out = simulate(&scenario, false).expect("runs");
    assert!(out.incomplete.is_none(), "{name}: {:?}", out.incomplete);
    // Every key the run wrote is one the scenario's metric names list.
    let names = prepare(&scenario).expect("prepares").metric_names();
    for (key, _) in out.metrics.rows() {
        let base = key.split('.').next().unwrap_or("");
        assert!(
            base == "state_transitions" || names.contains(&key),
            "{name}: {key} not in {names:?}"
        );
    }
    out
}

/// The scenario at `speed` deg/s: one relaxed cycle of calibration and one of the exercise.
fn faster(range_deg: f64, speed: f64) -> Vec<String> {
    let cycle = 2.0 * range_deg / speed * 1.1;
    vec![
        format!("exercise.speed_deg_per_s={speed}"),
        format!("exercise.impulse_speed_deg_per_s={speed}"),
        format!("controller.calibration_s={}", cycle + 1.0),
        format!("scenario.duration_s={}", 2.0 * cycle + 3.0),
    ]
}

fn get(m: &Metrics, key: &str) -> f64 {
    m.get(key)
        .unwrap_or_else(|| panic!("no metric {key}: {:?}", m.0))
}

/// The passive exercise's acceptance: the range within 2°, both ends reached twice, no assist
/// imagined, the elevators and cables keeping the perpendicular, strain under 1 %, cables taut.
fn assert_passive(name: &str, m: &Metrics, range: [f64; 2]) {
    let (lo, hi) = (get(m, "range_min_deg"), get(m, "range_max_deg"));
    assert!((lo - range[0]).abs() <= 2.0, "{name}: range min {lo}");
    assert!((hi - range[1]).abs() <= 2.0, "{name}: range max {hi}");
    for (from, to) in [
        ("flexion_passive", "extension_passive"),
        ("extension_passive", "flexion_passive"),
    ] {
        let n = m
            .get_named("state_transitions", &format!("{from}->{to}"))
            .unwrap_or(0.0);
        assert_eq!(n, 2.0, "{name}: {from}->{to}");
    }
    assert_eq!(get(m, "spurious_assist_transitions"), 0.0, "{name}");
    assert!(get(m, "elevator_tracking_rms_mm") <= 5.0, "{name}");
    assert!(get(m, "max_cable_angle_to_normal_deg") <= 5.0, "{name}");
    assert!(get(m, "max_cable_strain_pct") < 1.0, "{name}");
    assert!(get(m, "min_cable_tension_n") > 1.0, "{name}");
    assert!(get(m, "force_estimate_rms_err_n") <= 1.0, "{name}");
    assert!(get(m, "energy_book_residual_pct").abs() < 0.1, "{name}");
}

#[test]
fn the_seated_knee_sweeps_its_range_with_the_cables_perpendicular() {
    let knee = run("romres_knee_passive", &faster(40.0, 4.0));
    assert_passive("knee", &knee.metrics, [70.0, 110.0]);
    // The towers were placed for it: clear of the shank and foot on both sides.
    let m = &knee.metrics;
    let x1 = m.get_named("rig_pulley_x_m", "pulley1").unwrap();
    let x2 = m.get_named("rig_pulley_x_m", "pulley2").unwrap();
    assert!(x1 < -0.3 && x2 > 0.3, "{x1} {x2}");
}

#[test]
fn the_supine_ankle_sweeps_its_range_with_the_cables_perpendicular() {
    let ankle = run("romres_ankle_passive", &faster(50.0, 4.0));
    assert_passive("ankle", &ankle.metrics, [60.0, 110.0]);
}

#[test]
fn the_supine_hip_with_the_knee_held_carries_the_legs_weight_on_its_cables() {
    let hip = run("romres_hip_passive", &[]);
    assert_passive("hip", &hip.metrics, [85.0, 115.0]);
    // The leg's weight at the splint loads one cable well past the pre-tension (39.2 N).
    let strain = get(&hip.metrics, "max_cable_strain_pct");
    assert!(strain > 0.6, "{strain}");
}

/// The knee's force exercises at five times the pace, their pushes in the second cycle.
fn faster_pushes(pushes: &str) -> Vec<String> {
    let mut o = faster(40.0, 4.0);
    o.push(format!("scripted.push=[{pushes}]"));
    o
}

#[test]
fn the_knees_assisted_exercise_detects_each_push_within_a_tenth_and_resumes() {
    let push =
        |t: f64| format!("{{start_s = {t}, duration_s = 2.0, force_n = 2.5, along_motion = true}}");
    let pushes = [26.0, 31.0, 37.0, 41.0].map(push).join(", ");
    let a = run("romres_knee_assisted", &faster_pushes(&pushes)).metrics;
    assert_eq!(get(&a, "undetected_assist_pushes"), 0.0, "{a:?}");
    assert!(get(&a, "assist_detection_latency_s") <= 0.1, "{a:?}");
    assert_eq!(get(&a, "spurious_assist_transitions"), 0.0);
    // The shank runs ahead of the passive reference, and every push ends back in passive.
    assert!(get(&a, "max_assist_lead_deg") > 3.0);
    let back = ["flexion", "extension"]
        .iter()
        .map(|d| {
            a.get_named(
                "state_transitions",
                &format!("{d}_active_assisted->{d}_passive"),
            )
            .unwrap_or(0.0)
        })
        .sum::<f64>();
    assert!(back >= 4.0, "{a:?}");
}

#[test]
fn the_knees_spasticity_exercise_detects_within_a_tenth_reverses_and_resumes() {
    let push = |t: f64| {
        format!("{{start_s = {t}, duration_s = 2.0, force_n = -22.0, along_motion = true, fall_s = 0.3}}")
    };
    // Flexing at about 103°, extending at about 96°: the reversals stay inside the range.
    let pushes = [27.0, 39.0].map(push).join(", ");
    let s = run("romres_knee_spasticity", &faster_pushes(&pushes)).metrics;
    assert_eq!(get(&s, "undetected_spasticity_pushes"), 0.0, "{s:?}");
    assert!(get(&s, "spasticity_detection_latency_s") <= 0.1, "{s:?}");
    assert!(get(&s, "max_spasticity_reversal_deg") > 2.0);
    assert!(get(&s, "exercise_resumed_after_spasticity") >= 2.0);
    assert!((get(&s, "range_max_deg") - 110.0).abs() <= 2.0);
}
